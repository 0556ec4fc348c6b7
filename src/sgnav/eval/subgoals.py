"""What the high level chooses: how often each of the 6 subgoals is picked at the high level's decisions
over test episodes, per policy (for example SG-HDRL trained with and without the intrinsic reward).

    python -m sgnav.report subgoals --policy sg_hdrl=CKPT [--policy sg_hdrl=CKPT2 --label A --label B]
        [--episodes 500 --seed 1000] --out DIR
"""

from __future__ import annotations

import csv
from collections.abc import Sequence
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from sgnav.eval.plots import SUBGOAL_LABELS
from sgnav.eval.trace import EpisodeTrace, outcome_name


def subgoal_counts(traces: Sequence[EpisodeTrace]) -> np.ndarray:
    """How many of the high level's decisions in ``traces`` chose each subgoal [6] (counts)."""
    counts = np.zeros(len(SUBGOAL_LABELS), dtype=np.int64)
    for t in traces:
        if t.subgoal is None or t.decision is None:
            raise ValueError(f"policy {t.policy!r} has no high level: no subgoals to count")
        chosen = t.subgoal.reshape(-1)[t.decision.reshape(-1)].astype(np.int64)
        counts += np.bincount(chosen, minlength=counts.size)
    return counts


def write_counts(traces: dict[str, Sequence[EpisodeTrace]], path: str | Path) -> Path:
    """One CSV row per policy: its episodes, successes, decisions and each subgoal's count and share."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with path.open("w", newline="") as f:
        w = csv.writer(f)
        w.writerow(
            ["policy", "episodes", "successes", "decisions", *SUBGOAL_LABELS, *(f"share {s}" for s in SUBGOAL_LABELS)]
        )
        for label, ts in traces.items():
            c = subgoal_counts(ts)
            ok = sum(outcome_name(t.outcome) == "success" for t in ts)
            w.writerow([label, len(ts), ok, int(c.sum()), *c.tolist(), *(f"{x:.4f}" for x in c / max(c.sum(), 1))])
    return path


def subgoal_figure(traces: dict[str, Sequence[EpisodeTrace]]) -> Figure:
    """Grouped bars: the share of the decisions that chose each subgoal, one colour per policy."""
    fig = Figure(figsize=(7, 3.2))
    ax = fig.subplots()
    width = 0.8 / max(len(traces), 1)
    for j, (label, ts) in enumerate(traces.items()):
        c = subgoal_counts(ts)
        x = np.arange(c.size) + (j - (len(traces) - 1) / 2) * width
        ax.bar(x, c / max(c.sum(), 1), width, label=f"{label} ({int(c.sum())} decisions)")
    ax.set_xticks(range(len(SUBGOAL_LABELS)), SUBGOAL_LABELS)
    ax.set_xlabel("subgoal (angle from the robot's right, in the goal-aligned frame)")
    ax.set_ylabel("share of decisions")
    ax.legend(fontsize=7)
    fig.tight_layout()
    return fig
