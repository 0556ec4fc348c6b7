"""ST-GANet: shapes, any crowd size, order of the humans, one GANet per time slice."""

from __future__ import annotations

import pytest
import torch

from sgnav.models import STGANet


def net(history=3):
    torch.manual_seed(0)
    return STGANet(robot_dim=6, human_dim=7, history=history)


@pytest.mark.parametrize("num_humans", [0, 1, 5, 12])
def test_shapes_for_any_crowd_size(num_humans):
    h, w = net()(torch.randn(4, 6), torch.randn(4, 4, num_humans, 7))
    assert h.shape == (4, 50)
    assert w.shape == (4, 4, num_humans + 1)
    torch.testing.assert_close(w.sum(-1), torch.ones(4, 4))


def test_extra_leading_dims():
    h, _ = net()(torch.randn(2, 3, 6), torch.randn(2, 3, 4, 5, 7))
    assert h.shape == (2, 3, 50)


def test_output_does_not_depend_on_the_order_of_the_humans():
    model = net()
    robot, humans = torch.randn(8, 6), torch.randn(8, 4, 5, 7)
    perm = torch.randperm(5)
    h, w = model(robot, humans)
    h_perm, w_perm = model(robot, humans[..., perm, :])
    torch.testing.assert_close(h, h_perm, atol=1e-6, rtol=1e-5)
    torch.testing.assert_close(w[..., 1:][..., perm], w_perm[..., 1:])


def test_each_time_slice_has_its_own_weights_and_time_order_matters():
    model = net()
    ids = {id(g.query.weight) for g in model.ganets}
    assert len(ids) == 4
    robot, humans = torch.randn(8, 6), torch.randn(8, 4, 5, 7)
    h, _ = model(robot, humans)
    h_rev, _ = model(robot, humans.flip(-3))
    assert not torch.allclose(h, h_rev)


def test_wrong_history_length_is_named():
    with pytest.raises(ValueError, match=r"expects 4 frames of human history \(T=3\), got 3"):
        net()(torch.randn(2, 6), torch.randn(2, 3, 5, 7))
