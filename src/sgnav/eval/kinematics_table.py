"""The kinematics table: each method driving each kind of robot (``env.robot.kinematics``) on circle crossing.

A method runs on every kinematics it can drive: the ORCA robot follows its velocity with the
kinematics' heading controller, LM-SARL and SARL look one step ahead with the env's kinematics (a value
network trained on a holonomic robot reads no heading); SG-HDRL and SG-HDRL-L choose command indices,
so each of their checkpoints runs on the kinematics it was trained on only. Each cell is one evaluation
(``sgnav.eval.evaluate``) under ``out/kinematics/<kinematics>/<method>/``.
"""

from __future__ import annotations

import csv
from collections.abc import Collection
from pathlib import Path

from omegaconf import DictConfig

from sgnav.eval.evaluate import evaluate
from sgnav.eval.results import stored_metrics
from sgnav.eval.tables import BOOTSTRAP_SAMPLES, TABLE1_METHODS, outcome_intervals
from sgnav.sim.drive import KINEMATICS

CSV_KEYS = (
    "success_rate",
    "collision_rate",
    "timeout_rate",
    "time_to_goal_mean",
    "path_length_mean",
    "spl_mean",
    "path_irregularity_mean",
    "jerk_mean",
)
INDEX_POLICIES = ("sg_hdrl", "sg_hdrl_l")
"""Policies whose actions are indices into the 81 commands of the robot they were trained on."""
LABELS = {"holonomic": "holonomic", "unicycle": "unicycle", "diff_drive": "differential drive"}


def _fmt(x: float | None, digits: int, scale: float = 1.0) -> str:
    return "n/a" if x is None else f"{scale * x:.{digits}f}"


def _row(label: str, trained: str, m: dict, ci: dict) -> str:
    lo, hi = ci["success"]
    return (
        f"| {label} | {trained} | {_fmt(m['success_rate'], 1, 100)} [{100 * lo:.1f}, {100 * hi:.1f}] "
        f"| {_fmt(m['collision_rate'], 1, 100)} | {_fmt(m['timeout_rate'], 1, 100)} "
        f"| {_fmt(m['time_to_goal_mean'], 2)} "
        f"| {_fmt(m.get('spl_mean'), 3)} | {_fmt(m.get('path_irregularity_mean'), 3)} | {_fmt(m.get('jerk_mean'), 2)} |"
    )


def kinematics_markdown(cells: dict[str, dict[str, tuple[dict, dict, str]]], skipped: dict[str, list[str]]) -> str:
    """The markdown for ``{kinematics: {method: (metrics.json dict, outcome_intervals, trained on)}}``;
    ``skipped``: the methods each kinematics could not run (their checkpoints' command indices mean
    another robot's commands)."""
    names = dict(TABLE1_METHODS)
    blocks = []
    for kind, methods in cells.items():
        head = (
            f"## {LABELS[kind]} (`env.robot.kinematics={kind}`)\n\n"
            "| method | trained on | success % | collision % | time-out % | time to goal (s) | SPL "
            "| path irregularity (rad/m) | jerk (m/s³) |\n|---|---|---|---|---|---|---|---|---|"
        )
        rows = [_row(names.get(m, m), t, metrics, ci) for m, (metrics, ci, t) in methods.items()]
        if skipped.get(kind):
            rows.append("\nNot run here (trained for another robot): " + ", ".join(skipped[kind]) + ".")
        blocks.append("\n".join([head, *rows]))
    first = next(iter(next(iter(cells.values())).values()))[0]
    notes = (
        f"\nCircle crossing with {first['num_humans']} of CrowdNav's ORCA humans, an invisible robot; "
        f"{first['episodes']} test episodes per cell (scenario seeds {first['first_seed']}..). ORCA follows "
        "its velocity with the kinematics' heading controller; LM-SARL and SARL look one step ahead with "
        "the env's kinematics. Brackets: 95% percentile bootstrap over episodes "
        f"({BOOTSTRAP_SAMPLES} resamples). Time to goal: mean over successful episodes; SPL over every "
        "episode, path irregularity and jerk over the successful ones ([the metrics](../metrics.md)).\n"
    )
    return "# Robot kinematics\n\n" + "\n\n".join(blocks) + "\n" + notes


def kinematics_table(
    cfgs: dict[str, dict[str, tuple[DictConfig, str]]],
    skipped: dict[str, list[str]],
    out: str | Path,
    only: Collection[str] | None = None,
) -> Path:
    """Evaluate ``{kinematics: {method: (eval cfg, the kinematics it was trained on or "-")}}`` (results
    under ``out/kinematics/<kinematics>/<method>/``); write ``out/kinematics.md`` and
    ``out/kinematics.csv``; returns the markdown path. ``only``: evaluate these methods, take the others'
    stored evaluations of the same configs (``sgnav.eval.results.stored_metrics``)."""
    unknown = set(cfgs) - set(KINEMATICS)
    if unknown:
        raise ValueError(f"unknown kinematics {sorted(unknown)}; expected some of {', '.join(KINEMATICS)}")
    out = Path(out)
    cells: dict[str, dict[str, tuple[dict, dict, str]]] = {}
    for kind, methods in cfgs.items():
        cells[kind] = {}
        for method, (cfg, trained) in methods.items():
            cfg.eval.out = str(out / "kinematics" / kind / method)
            metrics = evaluate(cfg) if only is None or method in only else stored_metrics(cfg)
            ci = outcome_intervals(Path(cfg.eval.out) / "episodes.csv")
            cells[kind][method] = (metrics, ci, trained)
    md = out / "kinematics.md"
    md.write_text(kinematics_markdown(cells, skipped))
    with (out / "kinematics.csv").open("w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["kinematics", "method", "trained_on", *CSV_KEYS, "success_ci_lo", "success_ci_hi"])
        for kind, methods in cells.items():
            for method, (m, ci, t) in methods.items():
                w.writerow([kind, method, t, *[m.get(k) for k in CSV_KEYS], *ci["success"]])
    return md
