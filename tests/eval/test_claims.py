"""The claims list: each claim decided by the 95% interval of the difference, on hand-made episodes."""

from __future__ import annotations

import pytest

from sgnav.eval.claims import METRICS, claims_markdown, verdict

SUCCESS, TIME, RETURN = METRICS


def episodes(successes: int, total: int, time: float, ret: float = 10.0) -> list[dict]:
    ok = {"outcome": "success", "time": str(time), "return_undiscounted": str(ret)}
    bad = {"outcome": "collision", "time": "5.0", "return_undiscounted": "-2.5"}
    return [ok] * successes + [bad] * (total - successes)


def test_a_clear_gap_is_held_and_its_interval_brackets_the_difference():
    v = verdict("A", "B", [episodes(99, 100, 10.0)] * 3, [episodes(60, 100, 12.0)] * 3, SUCCESS)
    assert v.difference == pytest.approx(39.0)
    assert v.held and 0 < v.low <= 39.0 <= v.high
    t = verdict("A", "B", [episodes(99, 100, 10.0)] * 3, [episodes(60, 100, 12.0)] * 3, TIME)
    # Lower is better for time to goal: A is 2 s faster, a negative difference, held.
    assert t.difference == pytest.approx(-2.0) and t.high < 0 and t.held


def test_equal_methods_or_the_reverse_are_not_held():
    same = verdict("A", "B", [episodes(90, 100, 10.0)], [episodes(90, 100, 10.0)], SUCCESS)
    assert same.low <= 0 <= same.high and not same.held
    reverse = verdict("A", "B", [episodes(50, 100, 10.0)], [episodes(95, 100, 10.0)], SUCCESS)
    assert reverse.high < 0 and not reverse.held


def test_the_spread_between_seeds_widens_the_interval():
    # The same pooled success (80%) from three equal seeds, or from seeds at 60, 80 and 100%.
    steady = verdict("A", "B", [episodes(80, 100, 10.0)] * 3, [episodes(75, 100, 10.0)] * 3, SUCCESS)
    spread = [episodes(60, 100, 10.0), episodes(80, 100, 10.0), episodes(100, 100, 10.0)]
    varied = verdict("A", "B", spread, [episodes(75, 100, 10.0)] * 3, SUCCESS)
    assert varied.difference == pytest.approx(steady.difference)
    assert varied.high - varied.low > steady.high - steady.low


def test_time_to_goal_needs_a_success():
    with pytest.raises(ValueError, match="time to goal"):
        verdict("A", "B", [episodes(0, 10, 10.0)], [episodes(5, 10, 10.0)], TIME)


def test_the_markdown_says_held_or_not_with_the_interval():
    text = claims_markdown([verdict("A", "B", [episodes(99, 100, 10.0)], [episodes(50, 100, 10.0)], RETURN)])
    assert text.startswith("- A beats B in return (higher is better): **held**")
    assert "95% interval [+" in text
