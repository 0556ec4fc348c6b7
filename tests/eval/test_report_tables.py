"""Table builders on fixture metrics; bootstrap intervals on hand-checkable data."""

from __future__ import annotations

import numpy as np
import pytest

from sgnav.eval.report import bootstrap_interval, outcome_intervals, table2_markdown


def metrics(success, collision, timeout, **kw):
    base = {
        "policy": "sg_hdrl",
        "episodes": 4,
        "first_seed": 1000,
        "success_rate": success,
        "collision_rate": collision,
        "timeout_rate": timeout,
        "time_to_goal_mean": 10.5,
        "time_to_goal_p75": 11.0,
        "time_to_goal_p90": 11.75,
        "return_mean": 2.5,
        "danger_frequency": 0.031,
        "min_dist_mean": 0.1234,
        "path_length_mean": 9.87,
    }
    return base | kw


def test_bootstrap_interval():
    assert bootstrap_interval(np.ones(50)) == (1.0, 1.0)
    lo, hi = bootstrap_interval(np.r_[np.ones(90), np.zeros(10)])
    assert lo < 0.9 < hi and hi - lo == pytest.approx(0.12, abs=0.03)  # ~ 2 * 1.96 * sqrt(.09 / 100)
    with pytest.raises(ValueError):
        bootstrap_interval(np.array([]))


def test_outcome_intervals_read_episodes_csv(tmp_path):
    path = tmp_path / "episodes.csv"
    path.write_text("seed,outcome\n1000,success\n1001,success\n1002,success\n1003,success\n")
    ci = outcome_intervals(path)
    assert ci["success"] == (1.0, 1.0) and ci["collision"] == (0.0, 0.0)


def test_table2_markdown_from_fixture_metrics():
    cols = {
        "circle 2": (metrics(1.0, 0.0, 0.0), {"success": (1.0, 1.0)}),
        "circle 8": (metrics(0.75, 0.25, 0.0, time_to_goal_p90=None), {"success": (0.5, 1.0)}),
    }
    md = table2_markdown(cols)
    assert "| metric | circle 2 | circle 8 |" in md
    assert "| failures % (collision / time-out) | 0.0 [0.0, 0.0] (0.0 / 0.0) | 25.0 [0.0, 50.0] (25.0 / 0.0) |" in md
    assert "| success % | 100.0 [100.0, 100.0] | 75.0 [50.0, 100.0] |" in md
    assert "| time to goal avg / p75 / p90 (s) | 10.50 / 11.00 / 11.75 | 10.50 / 11.00 / n/a |" in md
    assert "| danger frequency % | 3.1 | 3.1 |" in md and "| avg. min distance in danger (m) | 0.123 |" in md
    assert "4 test episodes per column (scenario seeds 1000..)" in md
