"""The low level's replay keeps its demonstrations apart and mixes a fixed share of them into every batch."""

from __future__ import annotations

import pytest
import torch
from tensordict import TensorDict

from sgnav.train.mixed_replay import MixedReplay


def transitions(start: int, count: int, demo: bool) -> TensorDict:
    return TensorDict(
        x=torch.arange(start, start + count, dtype=torch.float32).unsqueeze(-1),
        demo=torch.full((count,), demo),
        batch_size=[count],
    )


def test_demonstrations_are_never_overwritten_and_fill_their_share_of_a_batch():
    torch.manual_seed(0)
    rb = MixedReplay(size=10, demo_size=8, batch_size=8, ratio=0.25)
    rb.extend(transitions(0, 8, demo=True))
    assert rb.sample()["demo"].all()  # the agent's buffer is empty: demonstrations only
    rb.extend(torch.cat([transitions(100, 3, demo=False), transitions(8, 2, demo=True)]))  # a mixed batch
    assert (rb.num_demos, len(rb.agent)) == (8, 3)  # the demonstration buffer is full: the 2 extra wrap
    for _ in range(5):
        rb.extend(transitions(200, 10, demo=False))  # far more than the agent's 10 rows
    assert rb.num_demos == 8
    for _ in range(20):
        batch = rb.sample()
        assert batch.shape == (8,) and int(batch["demo"].sum()) == 2
        assert (batch["x"][~batch["demo"]] >= 200).all()


def test_without_demonstrations_it_is_the_agents_buffer():
    rb = MixedReplay(size=10, demo_size=0, batch_size=4, ratio=0.25)
    rb.extend(transitions(0, 6, demo=False))
    assert rb.sample().shape == (4,) and rb.num_demos == 0
    with pytest.raises(ValueError, match="demo_frames"):
        rb.load_demos("nowhere")


def test_dumps_and_loads_both_parts(tmp_path):
    rb = MixedReplay(size=10, demo_size=4, batch_size=4, ratio=0.5)
    rb.extend(torch.cat([transitions(0, 4, demo=True), transitions(10, 5, demo=False)]))
    rb.dumps(tmp_path / "low")
    again = MixedReplay(size=10, demo_size=4, batch_size=4, ratio=0.5)
    again.loads(tmp_path / "low")
    assert (again.num_demos, len(again.agent)) == (4, 5)
    assert int(again.sample()["demo"].sum()) == 2


def test_the_ratio_is_a_share():
    with pytest.raises(ValueError, match="ratio"):
        MixedReplay(size=10, demo_size=4, batch_size=4, ratio=1.5)
