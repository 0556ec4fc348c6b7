"""``make demo``: the shipped SG-HDRL on test episodes, with a metrics table, a trajectory figure beside
the baselines, an action-value figure and an animation, under ``experiments/results/demo/``."""

from __future__ import annotations

import logging
import time
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
from omegaconf import DictConfig

from sgnav.eval.animate import save_animation
from sgnav.eval.evaluate import evaluate
from sgnav.eval.plots import action_value_figure, trajectory_figure
from sgnav.eval.trace import EpisodeTrace, trace_policy

log = logging.getLogger("sgnav.report")

TABLE_ROWS = (
    ("episodes", "episodes", "{:d}"),
    ("success rate", "success_rate", "{:.3f}"),
    ("collision rate", "collision_rate", "{:.3f}"),
    ("timeout rate", "timeout_rate", "{:.3f}"),
    ("time to goal, mean (s)", "time_to_goal_mean", "{:.2f}"),
    ("time to goal, 90th percentile (s)", "time_to_goal_p90", "{:.2f}"),
    ("return (discounted, x10 scale)", "return_mean", "{:.3f}"),
    ("danger frequency", "danger_frequency", "{:.3f}"),
    ("min distance in danger, mean (m)", "min_dist_mean", "{:.3f}"),
    ("path length, mean (m)", "path_length_mean", "{:.2f}"),
)


def metrics_table(metrics: dict) -> str:
    """A two-column markdown table of an evaluation's metrics."""
    lines = ["| metric | value |", "|---|---|"]
    for label, key, fmt in TABLE_ROWS:
        value = metrics.get(key)
        lines.append(f"| {label} | {'n/a' if value is None else fmt.format(value)} |")
    return "\n".join(lines) + "\n"


def interesting_step(trace: EpisodeTrace) -> int:
    """The high-level decision step (any step without a high level) closest to a human: where the
    values matter most."""
    steps = np.arange(trace.steps)
    if trace.decision is not None:
        steps = steps[trace.decision]
    return int(steps[np.argmin(trace.d_min[steps])])


def run_demo(cfgs: dict[str, DictConfig], checkpoints: dict[str, str | None], out: str | Path, seed: int) -> dict:
    """Evaluate ``sg_hdrl`` (``cfgs['sg_hdrl']`` is a full eval config), then trace every policy in ``cfgs``
    on test seed ``seed`` and draw the figures. Returns the paths written and the metrics."""
    out = Path(out)
    start = time.perf_counter()
    main = cfgs["sg_hdrl"]
    metrics = evaluate(main)
    table = out / "metrics.md"
    table.write_text(
        f"SG-HDRL ({checkpoints['sg_hdrl']}) on {metrics['episodes']} test episodes "
        f"(seeds {metrics['first_seed']}..), {metrics['num_humans']} humans, {metrics['scenario']}\n\n"
        + metrics_table(metrics)
    )
    traces = {name: trace_policy(cfg.env, cfg.policy, checkpoints[name], seed)[0] for name, cfg in cfgs.items()}
    paths = {"metrics": out / "metrics.json", "table": table}
    fig = trajectory_figure(list(traces.values()))
    paths["trajectories"] = out / "trajectories.png"
    fig.savefig(paths["trajectories"], dpi=110)
    plt.close(fig)
    sg = traces["sg_hdrl"]
    fig = action_value_figure(sg, interesting_step(sg))
    paths["action_values"] = out / "action_values.png"
    fig.savefig(paths["action_values"], dpi=110)
    plt.close(fig)
    paths["animation"] = save_animation(sg, out / "episode.gif")
    log.info("demo written in %.1f s", time.perf_counter() - start)
    return {"paths": paths, "metrics": metrics}
