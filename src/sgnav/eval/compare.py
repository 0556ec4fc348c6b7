"""Recipes side by side: each training seed's test evaluation as a row, each recipe's mean and spread over
its seeds, and each recipe against the first by the hierarchical bootstrap of :mod:`sgnav.eval.claims`.

    python -m sgnav.report compare --group "seeds 0-2 (shipped)" RUN_EVAL ... --group "seeds 3-5" ... --out DIR

An evaluation is a folder that ``python -m sgnav.eval`` wrote (``metrics.json``, ``episodes.csv``,
``config.yaml``). Its training log is ``train_log.csv.gz`` in that folder, else the log shipped beside the
evaluated checkpoint (``<checkpoint stem>.log.csv.gz``); without one the training columns stay empty.
"""

from __future__ import annotations

import csv
import json
import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from omegaconf import OmegaConf

from sgnav.eval.claims import METRICS, Metric, Verdict, read_episodes, verdict
from sgnav.runlog import read_rows

PATH_LENGTH = Metric(
    "path length", "m", lambda r: float(r["path_length"]) if r["outcome"] == "success" else None, False
)
"""Path length of the successful episodes (as ``metrics.json``'s ``path_length_mean``)."""
COMPARED = (*METRICS, PATH_LENGTH)
"""The metrics each recipe is compared in."""
TRAIN_LOG = "train_log.csv.gz"


@dataclass(frozen=True)
class Evaluation:
    """One training seed's test evaluation: its folder's name, ``metrics.json``, episode rows and, when a
    training log is found, the frames it trained for and its wall-clock minutes."""

    name: str
    metrics: dict
    episodes: list[dict]
    frames: int | None
    wall_min: float | None


def training_log(folder: Path) -> Path | None:
    """The training log of the run an evaluation folder tested: its own ``train_log.csv.gz``, else the log
    beside the evaluated checkpoint, else None."""
    if (folder / TRAIN_LOG).is_file():
        return folder / TRAIN_LOG
    checkpoint = OmegaConf.load(folder / "config.yaml").get("checkpoint")
    if checkpoint:
        beside = Path(checkpoint).with_suffix(".log.csv.gz")
        if beside.is_file():
            return beside
    return None


def read_evaluation(folder: str | Path) -> Evaluation:
    """An evaluation folder written by ``python -m sgnav.eval``."""
    folder = Path(folder)
    for name in ("metrics.json", "episodes.csv", "config.yaml"):
        if not (folder / name).is_file():
            raise FileNotFoundError(f"{folder}: no {name} (not a folder written by python -m sgnav.eval)")
    metrics = json.loads((folder / "metrics.json").read_text())
    frames = wall = None
    log = training_log(folder)
    if log is not None:
        rows = read_rows(log)
        if rows:
            frames, wall = int(float(rows[-1]["frames"])), float(rows[-1]["wall_min"])
    return Evaluation(folder.name, metrics, read_episodes(folder / "episodes.csv"), frames, wall)


def _check_same_episodes(groups: dict[str, list[Evaluation]]) -> None:
    """Refuse evaluations on different test episodes: their numbers would not compare."""
    seen = {
        (e.metrics["first_seed"], e.metrics["episodes"], e.metrics["scenario"], e.metrics["num_humans"])
        for es in groups.values()
        for e in es
    }
    if len(seen) > 1:
        raise ValueError(f"evaluations were on different episodes (first seed, count, scene, humans): {seen}")


def _mean_std(values: Sequence[float]) -> tuple[float, float]:
    """Mean and sample standard deviation (0 for a single value)."""
    a = np.asarray(values, dtype=np.float64)
    return float(a.mean()), float(a.std(ddof=1)) if a.size > 1 else 0.0


ROW_KEYS = (
    ("success %", "success_rate", 100.0, 1),
    ("collision %", "collision_rate", 100.0, 1),
    ("time-out %", "timeout_rate", 100.0, 1),
    ("time to goal (s)", "time_to_goal_mean", 1.0, 2),
    ("path length (m)", "path_length_mean", 1.0, 2),
)


def _value(e: Evaluation, key: str) -> float:
    v = e.metrics.get(key)
    return math.nan if v is None else float(v)


@dataclass(frozen=True)
class Unmeasured:
    """A comparison that cannot be made: evaluation ``run`` has no episode that the metric counts (a time
    to goal without a successful episode)."""

    a: str
    b: str
    metric: Metric
    run: str


def _empty_run(evals: Sequence[Evaluation], metric: Metric) -> str | None:
    for e in evals:
        if all(metric.value(row) is None for row in e.episodes):
            return e.name
    return None


def verdicts(groups: dict[str, list[Evaluation]], samples: int | None = None) -> list[Verdict | Unmeasured]:
    """Every group after the first against the first, in every metric of :data:`COMPARED` (the
    difference is later group minus first); ``Unmeasured`` where an evaluation has nothing to measure."""
    names = list(groups)
    extra = {} if samples is None else {"samples": samples}
    base = [e.episodes for e in groups[names[0]]]
    out: list[Verdict | Unmeasured] = []
    for other in names[1:]:
        for m in COMPARED:
            empty = _empty_run([*groups[other], *groups[names[0]]], m)
            if empty is not None:
                out.append(Unmeasured(other, names[0], m, empty))
                continue
            out.append(verdict(other, names[0], [e.episodes for e in groups[other]], base, m, **extra))
    return out


def _number(x: float, digits: int) -> str:
    return "n/a" if math.isnan(x) else f"{x:.{digits}f}"


def compare_markdown(groups: dict[str, list[Evaluation]], verdict_list: list[Verdict | Unmeasured]) -> str:
    """The table (one row per evaluation, then each group's mean +- sample std over its seeds) and the
    verdicts."""
    header = ["recipe", "run", "frames trained", "minutes", *(label for label, *_ in ROW_KEYS)]
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    for group, evals in groups.items():
        for e in evals:
            frames = f"{e.frames / 1e6:.2f}M" if e.frames is not None else "-"
            wall = f"{e.wall_min:.0f}" if e.wall_min is not None else "-"
            cells = [_number(scale * _value(e, key), d) for _, key, scale, d in ROW_KEYS]
            lines.append(f"| {group} | {e.name} | {frames} | {wall} | " + " | ".join(cells) + " |")
        cells = []
        for _, key, scale, d in ROW_KEYS:
            m, s = _mean_std([scale * _value(e, key) for e in evals])
            cells.append(f"**{_number(m, d)} +- {_number(s, d)}**")
        lines.append(f"| {group} | mean +- std of {len(evals)} | | | " + " | ".join(cells) + " |")
    lines.append("")
    for v in verdict_list:
        if isinstance(v, Unmeasured):
            lines.append(f"- {v.a} against {v.b}, {v.metric.label}: {v.run} has no episode to measure it in: "
                         "**not measurable**")  # fmt: skip
            continue
        better, interval = v.interval_text()
        verdict = "better" if v.held else _worse_or_open(v)
        lines.append(f"- {v.a} against {v.b}, {v.metric.label} {better}: {interval}: **{verdict}**")
    return "\n".join(lines) + "\n"


def _worse_or_open(v: Verdict) -> str:
    """A verdict that is not held: worse when the whole interval is on the other side, else undecided."""
    worse = v.high < 0 if v.metric.higher_is_better else v.low > 0
    return "worse" if worse else "not decided"


def compare(groups: dict[str, Sequence[str | Path]], out: str | Path, command: str = "") -> Path:
    """Read each group's evaluation folders, write ``compare.md`` and ``compare.csv`` (one row per
    evaluation) under ``out``; returns the markdown's path."""
    if not groups or any(not folders for folders in groups.values()):
        raise ValueError("compare needs at least one group, each with at least one evaluation folder")
    evals = {g: [read_evaluation(f) for f in folders] for g, folders in groups.items()}
    _check_same_episodes(evals)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    with (out / "compare.csv").open("w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["recipe", "run", "frames", "wall_min", *(key for _, key, *_ in ROW_KEYS)])
        for g, es in evals.items():
            for e in es:
                w.writerow([g, e.name, e.frames, e.wall_min, *(e.metrics.get(key) for _, key, *_ in ROW_KEYS)])
    e0 = next(iter(evals.values()))[0].metrics
    text = (
        f"Test episodes: seeds {e0['first_seed']} .. {e0['first_seed'] + e0['episodes'] - 1}, {e0['scenario']},"
        f" {e0['num_humans']} humans. Verdicts: hierarchical bootstrap over seeds, then episodes"
        " (sgnav.eval.claims).\n\n" + compare_markdown(evals, verdicts(evals))
    )
    if command:
        text += f"\nWritten by `{command}`.\n"
    (out / "compare.md").write_text(text)
    return out / "compare.md"
