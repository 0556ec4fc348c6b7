"""SARL / LM-SARL value network: CrowdNav's rotated pairs, local maps on a hand-made scene, pooling."""

from __future__ import annotations

import math

import pytest
import torch

from sgnav.models.sarl import JOINT_FEATURES, SARLValue, joint_state, local_maps


def humans(rows):
    """[(px, py, vx, vy)] -> human_states [1, N, 5] with radius 0.3."""
    return torch.tensor([[(*r, 0.3) for r in rows]], dtype=torch.float64)


def test_joint_state_is_crowdnavs_goal_frame_by_hand():
    robot = torch.tensor([[0.0, 4.0, 1.0, 0.0, -4.0, 0.0, 1.0, 0.3]], dtype=torch.float64)
    pair = joint_state(robot, humans([(1.0, -4.0, 0.0, -1.0)]))[0, 0]
    # Goal straight up: +x of the frame is world +y, +y is world -x.
    expected = [8.0, 1.0, 0.0, 0.3, 1.0, 0.0, 0.0, -1.0, -1.0, 0.0, 0.3, 1.0, 0.6]
    assert pair.shape == (JOINT_FEATURES,)
    torch.testing.assert_close(pair, torch.tensor(expected, dtype=torch.float64), atol=1e-12, rtol=0)


def test_local_map_cells_and_channels_by_hand():
    scene = humans(
        [
            (0.0, 0.0, 1.0, 0.0),  # 0: heading +x, its map is in world axes
            (0.5, 0.5, 0.0, 1.0),  # 1: cell (x 2, y 2) of human 0 -> index 10
            (-1.5, 1.2, 1.0, 0.0),  # 2: cell (x 0, y 3) -> index 12
            (3.0, 0.0, 0.0, 0.0),  # 3: 3 m ahead, outside the 4 m grid
            (0.7, 0.2, 0.5, 0.5),  # 4: cell 10 again -> velocities averaged
        ]
    )
    maps = local_maps(scene, cells=4, cell_size=1.0, channels=3)
    assert maps.shape == (1, 5, 48)
    own = maps[0, 0].reshape(16, 3)
    expected = torch.zeros(16, 3, dtype=torch.float64)
    expected[10] = torch.tensor([1.0, 0.25, 0.75])
    expected[12] = torch.tensor([1.0, 1.0, 0.0])
    torch.testing.assert_close(own, expected, atol=1e-12, rtol=0)
    # Human 1 heads +y: human 0, 0.5 m behind-right of it, is at (-0.5, 0.5) in its frame -> cell (1, 2),
    # and human 0's velocity (1, 0) becomes (0, -1).
    cell = maps[0, 1].reshape(16, 3)[4 * 2 + 1]
    torch.testing.assert_close(cell, torch.tensor([1.0, 0.0, -1.0], dtype=torch.float64), atol=1e-12, rtol=0)
    # A human never appears in its own map, and one alone has an empty map.
    assert local_maps(humans([(0.0, 0.0, 0.0, 0.0)])).abs().sum() == 0
    occupancy = local_maps(scene, channels=1)
    torch.testing.assert_close(occupancy, maps[..., 0::3])
    torch.testing.assert_close(
        local_maps(scene, channels=2), torch.stack((maps[..., 1::3], maps[..., 2::3]), -1).flatten(-2)
    )


def test_local_map_rejects_unknown_channel_count():
    with pytest.raises(ValueError, match="channels"):
        local_maps(humans([(0.0, 0.0, 0.0, 0.0)]), channels=4)


@pytest.mark.parametrize("map_dim", [0, 48])
def test_value_is_invariant_to_the_order_of_the_humans(map_dim):
    torch.manual_seed(0)
    net = SARLValue(map_dim=map_dim)
    robot, crowd = torch.randn(3, 8), torch.randn(3, 6, 5)
    maps = torch.randn(3, 6, 48) if map_dim else None
    value, weights = net.value_and_attention(robot, crowd, maps)
    perm = torch.randperm(6)
    again, w2 = net.value_and_attention(robot, crowd[:, perm], None if maps is None else maps[:, perm])
    assert value.shape == (3, 1)
    torch.testing.assert_close(value, again)
    torch.testing.assert_close(weights[:, perm], w2)
    torch.testing.assert_close(weights.sum(-1), torch.ones(3))


def test_value_checks_the_local_map_size():
    with pytest.raises(ValueError, match="48 features per human, got 0"):
        SARLValue(map_dim=48)(torch.randn(1, 8), torch.randn(1, 2, 5))
    assert math.isfinite(SARLValue()(torch.randn(1, 8), torch.randn(1, 2, 5)).item())
