"""Hand-computed high-level transitions: full options, episode ends mid-option, batch boundaries."""

from __future__ import annotations

import torch
from tensordict import TensorDict

from sgnav.train.option_buffer import OptionTransitions


def batch(x, reward, option_step, done=None, subgoal=None, truncated=None):
    """A [B, T] collector-like batch; observation ``x`` is the step's label, next x = label + 0.5."""
    x = torch.tensor(x, dtype=torch.float32)
    b, t = x.shape
    done = torch.zeros(b, t, dtype=torch.bool) if done is None else torch.tensor(done)
    truncated = torch.zeros(b, t, dtype=torch.bool) if truncated is None else torch.tensor(truncated)
    subgoal = torch.zeros(b, t, dtype=torch.long) if subgoal is None else torch.tensor(subgoal)
    return TensorDict(
        {
            "x": x,
            "subgoal": subgoal,
            "option_step": torch.tensor(option_step).unsqueeze(-1),
            "next": {
                "x": x + 0.5,
                "reward": torch.tensor(reward, dtype=torch.float32).unsqueeze(-1),
                "done": done.unsqueeze(-1),
                "terminated": (done & ~truncated).unsqueeze(-1),
                "truncated": truncated.unsqueeze(-1),
            },
        },
        batch_size=[b, t],
    )


def test_full_options_sum_the_extrinsic_reward():
    out = OptionTransitions(2, ["x"])(
        batch([[0, 1, 2, 3, 4, 5]], [[1, 2, 3, 4, 5, 6]], [[0, 1, 0, 1, 0, 1]], subgoal=[[3, 3, 1, 1, 5, 5]])
    )
    assert out["x"].tolist() == [0, 2, 4]
    assert out["subgoal"].tolist() == [3, 1, 5]
    assert out["next", "reward"].squeeze(-1).tolist() == [3, 7, 11]
    assert out["next", "x"].tolist() == [1.5, 3.5, 5.5]
    assert out["steps"].squeeze(-1).tolist() == [2, 2, 2]
    assert not out["next", "done"].any()


def test_inner_discount_is_optional():
    out = OptionTransitions(2, ["x"], inner_gamma=0.5)(batch([[0, 1]], [[1, 2]], [[0, 1]]))
    assert out["next", "reward"].squeeze(-1).tolist() == [2.0]


def test_episode_ending_mid_option_cuts_the_option():
    # Decision at 2, collision at 2: a one-step option; the next episode starts a decision at 3.
    data = batch(
        [[0, 1, 2, 3, 4, 5]],
        [[0, 0, -2.5, 1, 1, 1]],
        [[0, 1, 0, 0, 1, 0]],
        done=[[False, False, True, False, False, False]],
    )
    out = OptionTransitions(2, ["x"])(data)
    assert out["x"].tolist() == [0, 2, 3]
    assert out["next", "reward"].squeeze(-1).tolist() == [0, -2.5, 2]
    assert out["steps"].squeeze(-1).tolist() == [2, 1, 2]
    assert out["next", "x"].tolist() == [1.5, 2.5, 4.5]
    assert out["next", "terminated"].squeeze(-1).tolist() == [False, True, False]


def test_time_out_on_the_options_first_step_is_truncated_not_terminated():
    data = batch([[0, 1]], [[0, 0]], [[0, 1]], done=[[True, False]], truncated=[[True, False]])
    out = OptionTransitions(2, ["x"])(data)
    assert out["steps"].item() == 1 and out["next", "truncated"].item() and not out["next", "terminated"].item()


def test_option_crossing_a_batch_boundary_is_finished_with_the_next_batch():
    builder = OptionTransitions(2, ["x"])
    first = builder(batch([[0, 1, 2]], [[1, 2, 3]], [[0, 1, 0]]))
    assert first["x"].tolist() == [0]
    second = builder(batch([[3, 4, 5]], [[4, 5, 6]], [[1, 0, 1]]))
    assert second["x"].tolist() == [2, 4]
    assert second["next", "reward"].squeeze(-1).tolist() == [7, 11]
    assert second["next", "x"].tolist() == [3.5, 5.5]


def test_rows_with_partial_resets_are_independent():
    data = batch(
        [[0, 1, 2, 3], [10, 11, 12, 13]],
        [[1, 1, 1, 1], [5, -2.5, 7, 7]],
        [[0, 1, 0, 1], [0, 1, 0, 1]],
        done=[[False, False, False, False], [False, True, False, False]],
    )
    out = OptionTransitions(2, ["x"])(data)
    by_x = {
        x: (r, k)
        for x, r, k in zip(
            out["x"].tolist(),
            out["next", "reward"].squeeze(-1).tolist(),
            out["steps"].squeeze(-1).tolist(),
            strict=True,
        )
    }
    assert by_x == {0.0: (2.0, 2), 2.0: (2.0, 2), 10.0: (2.5, 2), 12.0: (14.0, 2)}


def test_state_round_trip_resumes_exactly():
    a, b = OptionTransitions(2, ["x"]), OptionTransitions(2, ["x"])
    a(batch([[0, 1, 2]], [[1, 2, 3]], [[0, 1, 0]]))
    b.load_state_dict(a.state_dict())
    nxt = batch([[3, 4]], [[4, 5]], [[1, 0]])
    out_a, out_b = a(nxt.clone()), b(nxt.clone())
    assert out_a["x"].tolist() == [2] and (out_a == out_b).all()
