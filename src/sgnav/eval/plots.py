"""Figures people check a crowd-navigation policy with: trajectories (paper Fig. 6), action values
(Fig. 7) and training curves. Functions return matplotlib Figures; callers save or show them."""

from __future__ import annotations

import csv
import math
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
import torch
from matplotlib.figure import Figure
from matplotlib.patches import Circle, Polygon

from sgnav.eval.trace import EpisodeTrace, outcome_name
from sgnav.policies.lm_sarl import VALUE_POLICIES
from sgnav.runlog import find_log, read_rows
from sgnav.sim.kinematics import action_velocities
from sgnav.sim.rewards import Outcome

ROBOT_COLOR = "gold"
SUBGOAL_LABELS = ("0°", "45°", "90° (goal)", "135°", "180°", "stay")


def human_colors(n: int) -> list:
    cmap = plt.get_cmap("tab10")
    return [cmap(j % 10) for j in range(n)]


OBSTACLE_COLOR = "dimgray"


def draw_obstacles(ax, obstacles) -> None:
    """The scene's static polygons, filled (gid ``obstacle_i``); a two-vertex one is a thick segment."""
    for i, polygon in enumerate(obstacles):
        pts = np.asarray(polygon, dtype=np.float64)
        if len(pts) == 2:
            ax.plot(
                pts[:, 0], pts[:, 1], color=OBSTACLE_COLOR, lw=3, solid_capstyle="butt", zorder=2, gid=f"obstacle_{i}"
            )
        else:
            ax.add_patch(Polygon(pts, closed=True, color=OBSTACLE_COLOR, alpha=0.7, zorder=2, gid=f"obstacle_{i}"))


def obstacle_vertices(obstacles) -> np.ndarray:
    """All the polygons' vertices [V, 2] (m), for axes limits; [0, 2] without obstacles."""
    return np.array([v for polygon in obstacles for v in polygon], dtype=np.float64).reshape(-1, 2)


def episode_title(trace: EpisodeTrace) -> str:
    return f"{trace.policy}, seed {trace.seed}: {outcome_name(trace.outcome)} at {trace.steps * trace.time_step:.2f} s"


def draw_trajectories(ax, trace: EpisodeTrace, *, every: int = 8) -> None:
    """Paths of the robot (gid ``robot_path``) and humans (``human_path_j``), discs every ``every`` steps
    labelled with their time (s), start and goal markers, SG-HDRL's subgoals as stars, a collision as a cross,
    the scene's obstacles in grey."""
    draw_obstacles(ax, trace.obstacles)
    colors = human_colors(trace.human_pos.shape[1])
    marks = list(range(0, trace.steps + 1, every))
    if marks[-1] != trace.steps:
        marks.append(trace.steps)
    for j, color in enumerate(colors):
        path = trace.human_pos[:, j]
        ax.plot(path[:, 0], path[:, 1], color=color, lw=1, gid=f"human_path_{j}")
        for k in marks:
            ax.add_patch(Circle(path[k], trace.human_radius[j], fill=False, color=color, lw=1))
    robot = trace.robot_pos
    ax.plot(robot[:, 0], robot[:, 1], color=ROBOT_COLOR, lw=2, gid="robot_path")
    for k in marks:
        ax.add_patch(Circle(robot[k], trace.robot_radius, color=ROBOT_COLOR, alpha=0.8, zorder=3))
        ax.text(*robot[k], f"{k * trace.time_step:.1f}", fontsize=7, ha="center", va="center", zorder=4)
    if trace.subgoal_pos is not None and trace.decision is not None:
        sg = trace.subgoal_pos[trace.decision]
        ax.scatter(sg[:, 0], sg[:, 1], marker="*", s=60, color="tab:purple", zorder=5, label="subgoals", gid="subgoals")
    ax.scatter(*robot[0], marker="^", s=80, color="black", zorder=5, label="start")
    ax.scatter(*trace.goal, marker="*", s=160, color="red", zorder=5, label="goal")
    if trace.outcome == Outcome.COLLISION:
        label = "collision (obstacle)" if trace.collision_obstacle else "collision"
        ax.scatter(*robot[-1], marker="X", s=140, color="red", edgecolor="black", zorder=6, label=label)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title(episode_title(trace), fontsize=9)
    ax.legend(loc="lower right", fontsize=7)


def trajectory_figure(traces: list[EpisodeTrace], *, every: int = 8) -> Figure:
    """One panel per trace (e.g. one per method on the same test episode), same axes limits."""
    if not traces:
        raise ValueError("trajectory_figure needs at least one trace")
    fig, axes = plt.subplots(1, len(traces), figsize=(5 * len(traces), 5), squeeze=False)
    pts = np.concatenate(
        [np.concatenate((t.robot_pos, t.human_pos.reshape(-1, 2), obstacle_vertices(t.obstacles))) for t in traces]
    )
    lo, hi = pts.min(0) - 0.6, pts.max(0) + 0.6
    for ax, trace in zip(axes[0], traces, strict=True):
        draw_trajectories(ax, trace, every=every)
        ax.set_xlim(lo[0], hi[0])
        ax.set_ylim(lo[1], hi[1])
    fig.tight_layout()
    return fig


def _speeds_and_headings(trace: EpisodeTrace) -> tuple[np.ndarray, np.ndarray]:
    """The action set's speeds [S] (m/s) and headings [R] (rad), in its index order."""
    vel = action_velocities(trace.v_pref, trace.speed_samples, trace.rotation_samples, dtype=torch.float64).numpy()
    speed = np.linalg.norm(vel[1 : 1 + trace.speed_samples], axis=-1)
    headings = np.arange(trace.rotation_samples) * (2 * math.pi / trace.rotation_samples)
    return speed, headings


def draw_action_values(ax, trace: EpisodeTrace, step: int) -> None:
    """Polar heat map of the low-level values at ``step`` (headings x speed rings, stop in the centre);
    the greedy action (white dot, gid ``greedy``) and the subgoal direction (arrow) marked."""
    if trace.action_value is None:
        raise ValueError(f"policy {trace.policy!r} records no action values")
    q = trace.action_value[step]
    speed, headings = _speeds_and_headings(trace)
    grid = q[1:].reshape(headings.size, speed.size)
    half = math.pi / headings.size
    theta_edges = np.append(headings - half, headings[-1] + half)
    mids = (speed[:-1] + speed[1:]) / 2
    r_edges = np.concatenate(([speed[0] / 2], mids, [speed[-1] + (speed[-1] - speed[-2]) / 2]))
    vmin, vmax = float(q.min()), float(q.max())
    mesh = ax.pcolormesh(theta_edges, r_edges, grid.T, cmap="viridis", vmin=vmin, vmax=vmax, shading="flat")
    stop = np.full((1, headings.size), q[0])
    ax.pcolormesh(theta_edges, [0, r_edges[0]], stop, cmap="viridis", vmin=vmin, vmax=vmax, shading="flat")
    best = int(np.argmax(q))
    if best == 0:
        ax.scatter([0], [0], s=50, color="white", edgecolor="black", zorder=5, gid="greedy")
    else:
        h, s = divmod(best - 1, speed.size)
        ax.scatter([headings[h]], [speed[s]], s=50, color="white", edgecolor="black", zorder=5, gid="greedy")
    pos = trace.robot_pos[step]
    to_goal = trace.goal - pos
    ax.plot([math.atan2(to_goal[1], to_goal[0])] * 2, [0, r_edges[-1]], "r--", lw=1, label="goal")
    if trace.subgoal_pos is not None:
        off = trace.subgoal_pos[step] - pos
        if np.linalg.norm(off) > 1e-6:
            angle = math.atan2(off[1], off[0])
            ax.annotate(
                "",
                xy=(angle, r_edges[-1]),
                xytext=(0, 0),
                arrowprops={"arrowstyle": "->", "color": "tab:purple", "lw": 2},
            )
            ax.plot([], [], color="tab:purple", lw=2, label="subgoal")
    ax.set_ylim(0, r_edges[-1])
    ax.set_yticks(speed.round(2))
    ax.tick_params(labelsize=6)
    lookahead = trace.policy in VALUE_POLICIES
    label = "r + gamma_bar V(s')" if lookahead else "Q_L"
    ax.figure.colorbar(mesh, ax=ax, fraction=0.046, pad=0.1, label=label)
    ax.legend(loc="lower left", bbox_to_anchor=(-0.15, -0.15), fontsize=7)
    what = "one-step lookahead values" if lookahead else "low-level Q"
    ax.set_title(f"{what} at t = {step * trace.time_step:.2f} s", fontsize=9)


def draw_subgoal_values(ax, trace: EpisodeTrace, step: int) -> None:
    """Bars of the high-level Q over the 6 subgoals at the last decision at or before ``step``."""
    if trace.subgoal_value is None or trace.decision is None:
        raise ValueError(f"policy {trace.policy!r} has no high level")
    k = int(np.nonzero(trace.decision[: step + 1])[0][-1])
    q = trace.subgoal_value[k]
    colors = ["tab:purple" if i == int(np.argmax(q)) else "tab:gray" for i in range(q.size)]
    ax.bar(range(q.size), q, color=colors, gid="subgoal_values")
    pad = max(float(q.max() - q.min()), 1e-3) * 0.5
    ax.set_ylim(float(q.min()) - pad, float(q.max()) + pad)
    ax.set_xticks(range(q.size), SUBGOAL_LABELS[: q.size], rotation=30, fontsize=7)
    ax.set_ylabel("Q_H")
    ax.set_title(f"high-level Q at the decision at t = {k * trace.time_step:.2f} s", fontsize=9)


def write_action_values(trace: EpisodeTrace, step: int, path: str | Path) -> Path:
    """The low level's value of each action at ``step`` as CSV: action, vx, vy (m/s, world frame), value."""
    if trace.action_value is None:
        raise ValueError(f"{trace.policy} gives no action values")
    sets = (trace.v_pref, trace.speed_samples, trace.rotation_samples)
    velocities = action_velocities(*sets, dtype=torch.float64).numpy()
    path = Path(path)
    with path.open("w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["action", "vx", "vy", "value"])
        for a, ((vx, vy), q) in enumerate(zip(velocities, trace.action_value[step], strict=True)):
            w.writerow([a, f"{vx:.4f}", f"{vy:.4f}", f"{q:.6g}"])
    return path


def action_value_figure(trace: EpisodeTrace, step: int) -> Figure:
    """The low level's values at ``step`` (polar) and, for SG-HDRL, the high level's beside them."""
    if not 0 <= step < trace.steps:
        raise ValueError(f"step must be in [0, {trace.steps}), got {step}")
    high = trace.subgoal_value is not None
    fig = plt.figure(figsize=(11.5 if high else 5.5, 4.8))
    ax = fig.add_subplot(1, 2 if high else 1, 1, projection="polar")
    draw_action_values(ax, trace, step)
    if high:
        draw_subgoal_values(fig.add_subplot(1, 2, 2), trace, step)
    fig.suptitle(episode_title(trace), fontsize=9)
    fig.tight_layout(w_pad=4)
    return fig


CURVE_PANELS = (
    ("success", ("train_success", "val_success")),
    ("collision", ("train_collision",)),
    ("return", ("train_return",)),
    ("epsilon", ("epsilon",)),
    ("low-level loss", ("loss_low",)),
    ("high-level loss", ("loss_high",)),
)


def read_log(path: str | Path) -> dict[str, np.ndarray]:
    """A training log (a run folder, its ``log.csv.gz`` or an older ``log.csv``) as columns of floats
    (NaN where a row has no value)."""
    rows = read_rows(find_log(path))
    if not rows:
        raise ValueError(f"{path}: no rows")
    return {k: np.array([float(r[k]) if r.get(k) not in ("", None) else np.nan for r in rows]) for k in rows[0]}


def write_validations(logs: dict[str, str | Path], path: str | Path) -> Path:
    """The validation rows of several runs' logs in one CSV: run, frames, wall_min, train_success,
    train_collision, val_success (success on the validation seeds); empty where a log lacks the column."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    columns = ("frames", "wall_min", "train_success", "train_collision", "val_success")
    with path.open("w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["run", *columns])
        for label, log in logs.items():
            cols = read_log(log)
            for i in np.flatnonzero(~np.isnan(cols["val_success"])):
                values = (f"{cols[c][i]:.4g}" if c in cols else "" for c in columns[1:])  # older logs lack some
                w.writerow([label, int(cols["frames"][i]), *values])
    return path


def training_curves(logs: dict[str, str | Path], x: str = "frames") -> Figure:
    """Success, collision, return, epsilon and losses of several runs overlaid, against ``x``
    (``frames`` or ``wall_min``). Columns a log lacks are skipped; an empty panel says so."""
    if x not in ("frames", "wall_min"):
        raise ValueError(f"x must be 'frames' or 'wall_min', got {x!r}")
    data = {label: read_log(path) for label, path in logs.items()}
    fig, axes = plt.subplots(2, 3, figsize=(14, 7))
    for ax, (title, columns) in zip(axes.flat, CURVE_PANELS, strict=True):
        drawn = False
        for i, (label, cols) in enumerate(data.items()):
            color = f"C{i}"
            for col in columns:
                if col not in cols or np.isnan(cols[col]).all():
                    continue
                keep = ~np.isnan(cols[col])
                style = "o-" if col.startswith("val_") else "-"
                ax.plot(cols[x][keep], cols[col][keep], style, color=color, ms=3, lw=1, label=f"{label} {col}")
                drawn = True
        if drawn:
            ax.legend(fontsize=6)
        else:
            ax.text(0.5, 0.5, "not logged", ha="center", va="center", transform=ax.transAxes)
        ax.set_title(title, fontsize=9)
        ax.set_xlabel("env frames" if x == "frames" else "wall-clock (min)")
    fig.tight_layout()
    return fig
