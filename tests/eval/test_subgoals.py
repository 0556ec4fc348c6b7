"""sgnav.eval.subgoals: the high level's choices counted at its decisions only, and the report command."""

from __future__ import annotations

import csv

import numpy as np
import pytest

from sgnav.eval.subgoals import subgoal_counts
from sgnav.eval.trace import EpisodeTrace
from sgnav.report import main

from .conftest import SG_HDRL


def trace(subgoal=None, decision=None, policy="sg_hdrl") -> EpisodeTrace:
    steps = 4 if decision is None else len(decision)
    z = np.zeros((steps + 1, 2))
    high = {} if decision is None else {"subgoal": np.asarray(subgoal), "decision": np.asarray(decision)}
    return EpisodeTrace(
        policy, 1000, 0.25, 1, np.zeros(2), 0.3, np.zeros(1), z, z, z[:, None], z[:, None],
        np.zeros(steps), np.zeros(steps), **high,
    )  # fmt: skip


def test_only_decisions_count():
    # decisions at steps 0, 2, 4 chose 2, 2, 5; the held steps (1, 3) repeat them and do not count
    a = trace([2, 2, 2, 2, 5], [True, False, True, False, True])
    b = trace([0, 0, 3], [True, False, True])
    assert subgoal_counts([a, b]).tolist() == [1, 0, 2, 1, 0, 1]


def test_a_flat_policy_has_no_subgoals():
    with pytest.raises(ValueError, match="no high level"):
        subgoal_counts([trace(policy="sg_hdrl_l")])


def test_the_report_counts_the_shipped_policys_decisions(tmp_path, sg_traces):
    main(
        ["subgoals", "--policy", f"sg_hdrl={SG_HDRL}", "--label", "shipped", "--episodes", "2", "--out", str(tmp_path)]
    )
    with (tmp_path / "subgoals.csv").open() as f:
        (row,) = list(csv.DictReader(f))
    decisions = sum(int(t.decision.sum()) for t in sg_traces)  # the same episodes, 1000 and 1001
    assert (row["policy"], row["episodes"], int(row["decisions"])) == ("shipped", "2", decisions)
    assert sum(int(row[k]) for k in ("0°", "45°", "90° (goal)", "135°", "180°", "stay")) == decisions
    assert (tmp_path / "subgoals.png").stat().st_size > 5_000
