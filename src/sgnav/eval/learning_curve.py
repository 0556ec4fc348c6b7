"""Test-set learning curve of a training run: every snapshot (``train.snapshots=true``) evaluated on the
test episodes, against env frames and wall-clock minutes."""

from __future__ import annotations

import csv
import logging
from pathlib import Path

import matplotlib.pyplot as plt
from matplotlib.figure import Figure
from omegaconf import DictConfig

from sgnav.checkpoint import load_checkpoint
from sgnav.envs.factory import base_env, make_env
from sgnav.eval.evaluate import run_episodes
from sgnav.eval.metrics import compute_metrics
from sgnav.policies import get_policy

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


def write_curve(rows: list[dict], out: str | Path) -> Path:
    """``out/learning_curve.csv`` and ``out/learning_curve.png``; returns ``out``."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    with (out / "learning_curve.csv").open("w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=CURVE_COLUMNS)
        w.writeheader()
        w.writerows({k: ("" if r[k] is None else r[k]) for k in CURVE_COLUMNS} for r in rows)
    fig = curve_figure(rows)
    fig.savefig(out / "learning_curve.png", dpi=110)
    plt.close(fig)
    return out


def curve_figure(rows: list[dict]) -> Figure:
    """Test success and collision rates against env frames and against wall-clock minutes."""
    fig, axes = plt.subplots(1, 2, figsize=(10, 3.8), sharey=True)
    for ax, x, label in ((axes[0], "frames", "env frames"), (axes[1], "wall_min", "wall-clock (min)")):
        xs = [r[x] for r in rows]
        ax.plot(xs, [r["success_rate"] for r in rows], "o-", label="success")
        ax.plot(xs, [r["collision_rate"] for r in rows], "s-", label="collision")
        ax.set_xlabel(label)
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("rate on the test episodes")
    axes[0].legend()
    fig.tight_layout()
    return fig
