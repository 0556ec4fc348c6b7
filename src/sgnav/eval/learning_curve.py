"""Test-set learning curve of a training run: every snapshot (``train.snapshots=true``) evaluated on the
test episodes, against env frames and wall-clock minutes; and best.pt chosen again among the snapshots on
a larger validation set, by training's own rule (``sgnav.selection``); and what that rule and the older
one (success alone) pick among the validations a run already recorded."""

from __future__ import annotations

import csv
import json
import logging
import math
import shutil
from pathlib import Path

import matplotlib.pyplot as plt
from matplotlib.figure import Figure
from omegaconf import DictConfig

from sgnav.checkpoint import load_checkpoint
from sgnav.config.schema import VAL_SEEDS
from sgnav.envs.factory import base_env, make_env
from sgnav.eval.evaluate import run_episodes
from sgnav.eval.metrics import compute_metrics
from sgnav.policies import get_policy
from sgnav.runlog import find_log, read_rows
from sgnav.selection import Validation, pick

log = logging.getLogger("sgnav.report")

CURVE_COLUMNS = ("frames", "wall_min", "success_rate", "collision_rate", "timeout_rate", "time_to_goal_mean")


def snapshot_paths(run: str | Path, every: int = 1) -> list[Path]:
    """The run's snapshots in training order, every ``every``-th from the first and always the last (a
    6M-frame run validated every 100k frames has 60); a clear error when there are none."""
    if every < 1:
        raise ValueError(f"every must be >= 1, got {every}")
    snapshots = sorted((Path(run) / "snapshots").glob("frames_*.pt"))
    if not snapshots:
        raise FileNotFoundError(f"{run}/snapshots/ has no frames_*.pt; train with train.snapshots=true")
    picked = snapshots[::every]
    return picked if picked[-1] == snapshots[-1] else [*picked, snapshots[-1]]


def learning_curve(
    run: str | Path, env_cfg: DictConfig, episodes: int = 500, seed: int = 1000, every: int = 1
) -> list[dict]:
    """Evaluate every ``every``-th snapshot of ``run`` (and the last) greedily on scenario seeds
    ``seed .. seed + episodes - 1``."""
    paths = snapshot_paths(run, every)
    first = load_checkpoint(paths[0])
    entry = get_policy(first.policy)
    policy_cfg = first.config.policy
    env = make_env(env_cfg, episodes, seed, transforms=entry.transforms(policy_cfg) if entry.transforms else None)
    cfg = base_env(env).cfg
    rows = []
    for path in paths:
        ckpt = load_checkpoint(path, expected_policy=entry.name)
        policy = entry.build(policy_cfg, cfg, str(path))
        env.set_seed(seed)
        metrics = compute_metrics(run_episodes(env, policy, episodes), cfg.time_step, cfg.time_limit)
        counters = ckpt.state["counters"]
        rows.append(
            {"frames": counters["frames"], "wall_min": counters["wall_s"] / 60}
            | {k: metrics[k] for k in CURVE_COLUMNS[2:]}
        )
        log.info("%s: %d frames, success %.3f", path.name, counters["frames"], metrics["success_rate"])
    return rows


def select_best(run: str | Path, episodes: int, out: str | Path, margin: float | None = None) -> dict:
    """Validate every snapshot of ``run`` on scenario seeds 0 .. episodes - 1 of its own training env
    (as ``train.val_episodes=episodes`` would have) and pick best.pt by training's rule
    (:func:`sgnav.selection.pick`, ``margin`` or else the run's ``train.select_margin``). Writes
    ``out/learning_curve.{csv,png}`` (the validation curve), ``out/best.pt`` (a copy of the chosen
    snapshot) and ``out/selection.json``; returns the selection."""
    if not 1 <= episodes <= VAL_SEEDS:
        raise ValueError(f"episodes must be 1 .. {VAL_SEEDS}: validation seeds end where test starts at 1000")
    paths = snapshot_paths(run)
    config = load_checkpoint(paths[0]).config
    if margin is None:
        margin = config.train.get("select_margin")
        if margin is None:
            raise ValueError(f"{run} was trained before train.select_margin existed: give the margin")
    rows = learning_curve(run, config.env, episodes, seed=0)
    out = write_curve(rows, out, episodes="validation")
    times = [math.nan if r["time_to_goal_mean"] is None else r["time_to_goal_mean"] for r in rows]
    i = pick([Validation(r["frames"], r["success_rate"], t) for r, t in zip(rows, times, strict=True)], float(margin))
    shutil.copyfile(paths[i], out / "best.pt")
    selection = {"run": str(run), "val_episodes": episodes, "select_margin": margin, "snapshot": paths[i].name}
    selection |= rows[i]
    (out / "selection.json").write_text(json.dumps(selection, indent=2) + "\n")
    log.info("best of %d snapshots on %d validation episodes: %s", len(rows), episodes, paths[i].name)
    return selection


def write_curve(rows: list[dict], out: str | Path, episodes: str = "test") -> Path:
    """``out/learning_curve.csv`` and ``out/learning_curve.png`` (``episodes`` names the set on its
    y axis); returns ``out``."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    with (out / "learning_curve.csv").open("w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=CURVE_COLUMNS)
        w.writeheader()
        w.writerows({k: ("" if r[k] is None else r[k]) for k in CURVE_COLUMNS} for r in rows)
    fig = curve_figure(rows, episodes)
    fig.savefig(out / "learning_curve.png", dpi=110)
    plt.close(fig)
    return out


def curve_figure(rows: list[dict], episodes: str = "test") -> Figure:
    """Success and collision rates on the ``episodes`` set against env frames and wall-clock minutes."""
    fig, axes = plt.subplots(1, 2, figsize=(10, 3.8), sharey=True)
    for ax, x, label in ((axes[0], "frames", "env frames"), (axes[1], "wall_min", "wall-clock (min)")):
        xs = [r[x] for r in rows]
        ax.plot(xs, [r["success_rate"] for r in rows], "o-", label="success")
        ax.plot(xs, [r["collision_rate"] for r in rows], "s-", label="collision")
        ax.set_xlabel(label)
        ax.grid(alpha=0.3)
    axes[0].set_ylabel(f"rate on the {episodes} episodes")
    axes[0].legend()
    fig.tight_layout()
    return fig


def recorded_validations(path: str | Path, minutes: float | None = None) -> list[Validation]:
    """The validations a file records: a validation curve (``select-best``'s ``learning_curve.csv``) or a
    training log (its rows with ``val_success``; time to goal NaN where the log predates it). With
    ``minutes``, only those recorded within the run's first ``minutes`` of wall-clock time (``wall_min``
    at most ``minutes``): what a shorter budget would have had to choose from."""
    path = Path(path)
    if minutes is not None and not minutes > 0:
        raise ValueError(f"minutes must be positive, got {minutes}")
    if path.suffix == ".csv" and not path.name.startswith("log"):
        with path.open() as f:
            rows = list(csv.DictReader(f))
        if not rows or "success_rate" not in rows[0]:
            raise ValueError(f"{path}: not a validation curve (no success_rate column)")
        success, time_to_goal = "success_rate", "time_to_goal_mean"
    else:
        rows = [r for r in read_rows(find_log(path)) if r.get("val_success")]
        success, time_to_goal = "val_success", "val_time_to_goal"
    if minutes is not None:
        rows = [r for r in rows if _wall_min(r, path) <= minutes]
    return [Validation(int(r["frames"]), float(r[success]), _time(r.get(time_to_goal))) for r in rows]


def _wall_min(row: dict, path: Path) -> float:
    if not row.get("wall_min"):
        raise ValueError(f"{path}: a row at {row.get('frames')} frames records no wall_min, so no cutoff in minutes")
    return float(row["wall_min"])


def _time(cell: str | None) -> float:
    return float(cell) if cell else math.nan


def picks(path: str | Path, margin: float, minutes: float | None = None) -> dict:
    """What the rule (:func:`sgnav.selection.pick`, ``margin``) and success alone (the rule before it:
    the highest success, the latest of ties) pick among the validations ``path`` records (with
    ``minutes``, among those of the run's first ``minutes``)."""
    vals = recorded_validations(path, minutes)
    if not vals:
        within = "" if minutes is None else f" within its first {minutes:g} minutes"
        raise ValueError(f"{path}: no validations recorded{within}")
    rule = vals[pick(vals, margin)]
    top = max(v.success for v in vals)
    older = [v for v in vals if v.success == top][-1]
    return {
        "source": str(path),
        "validations": len(vals),
        "margin": margin,
        "minutes": minutes,
        "rule": rule._asdict(),
        "success_alone": older._asdict(),
    }


def picks_markdown(results: list[dict]) -> str:
    """One row per file: the rule's pick and the success-alone pick (frames, success, time to goal)."""
    lines = [
        "| validations of | count | the rule's pick: frames, success, time to goal (s) | success alone's |",
        "|---|---|---|---|",
    ]
    for r in results:
        source = f"`{r['source']}`" + ("" if r.get("minutes") is None else f", first {r['minutes']:g} min")
        cells = [
            f"{v['frames'] / 1e6:.1f}M, {v['success']:.3f}, {v['time_to_goal']:.2f}"
            for v in (r["rule"], r["success_alone"])
        ]
        lines.append(f"| {source} | {r['validations']} | {cells[0]} | {cells[1]} |")
    return "\n".join(lines) + "\n"
