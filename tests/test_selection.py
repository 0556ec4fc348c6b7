"""The best.pt selection rule (sgnav.selection): success first, then time to goal, by hand."""

from __future__ import annotations

import math
import random

import pytest

from sgnav.selection import Validation, candidates, eligible, pick

NAN = math.nan


def vals(*rows: tuple[float, float]) -> list[Validation]:
    return [Validation(100_000 * (i + 1), s, t) for i, (s, t) in enumerate(rows)]


def test_the_quickest_within_the_margin_of_the_best_success():
    v = vals((0.990, 11.9), (0.996, 11.6), (0.992, 11.0), (0.989, 10.2))
    # best 0.996, margin 0.005: 0.991 and up are eligible; 0.990 and 0.989 are not, however quick
    assert eligible(v, 0.005) == [1, 2]
    assert pick(v, 0.005) == 2
    assert pick(v, 0.0) == 1  # no margin: success alone
    assert pick(v, 0.01) == 3


def test_ties_in_time_go_to_the_more_successful_then_the_latest():
    assert pick(vals((0.99, 11.0), (0.995, 11.0)), 0.01) == 1
    assert pick(vals((0.995, 11.0), (0.99, 11.0)), 0.01) == 0
    assert pick(vals((0.99, 11.0), (0.99, 11.0)), 0.0) == 1
    # nobody reached the goal: the times are NaN, so the most successful (0 each), then the latest
    assert pick(vals((0.0, NAN), (0.0, NAN)), 0.005) == 1
    assert pick(vals((0.0, NAN), (0.004, 12.0)), 0.005) == 1  # any time beats none


def test_a_checkpoint_beaten_on_both_counts_is_no_candidate():
    v = vals((0.990, 11.9), (0.996, 11.6), (0.992, 11.0))
    # 0 is out of the margin; 1 is slower than 2 but more successful: a higher best later drops 2 first
    assert candidates(v, 0.005) == [1, 2]
    assert candidates(vals((0.995, 11.0), (0.995, 11.2)), 0.005) == [0]
    assert candidates(vals((0.995, 11.0), (0.995, 11.0)), 0.005) == [1]


def test_the_pick_of_any_later_history_is_among_the_candidates_kept_now():
    # What training relies on when it deletes the other checkpoints.
    rng = random.Random(0)
    for _ in range(300):
        v = vals(*((rng.choice([0.98, 0.985, 0.99, 0.995, 1.0]), rng.choice([10.5, 11.0, NAN])) for _ in range(12)))
        kept: set[int] = set()
        for n in range(1, len(v) + 1):
            kept = (kept & set(candidates(v[:n], 0.01))) | ({n - 1} & set(candidates(v[:n], 0.01)))
            assert pick(v[:n], 0.01) in kept


def test_bad_input_is_refused():
    with pytest.raises(ValueError, match="no validations"):
        pick([], 0.005)
    with pytest.raises(ValueError, match="margin"):
        pick(vals((0.9, 11.0)), -0.1)
