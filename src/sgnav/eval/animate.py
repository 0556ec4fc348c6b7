"""An episode as an animation (GIF through pillow, MP4 through imageio-ffmpeg's bundled ffmpeg), in the
spirit of CrowdNav's video mode: heading arrows, the current subgoal, per-human attention weights."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.animation import FFMpegWriter, FuncAnimation, PillowWriter
from matplotlib.figure import Figure
from matplotlib.patches import Circle

from sgnav.eval.plots import ROBOT_COLOR, draw_obstacles, episode_title, human_colors, obstacle_vertices
from sgnav.eval.trace import EpisodeTrace

WRITERS = (".gif", ".mp4")


def episode_frames(trace: EpisodeTrace, *, arrow_scale: float = 1.0) -> tuple[Figure, Callable[[int], list]]:
    """A figure and ``draw(k)``, which shows the state at t = k dt (k = 0 .. S).

    Velocities are arrows (m/s x ``arrow_scale`` -> m), the subgoal held during step k a star and, where
    the policy has attention, each human's weight in the robot's current-slice attention a label and
    the disc's shading (relative to the largest). The robot's nearest obstacle points, where the env gives
    them, are grey crosses, labelled with their weights for a policy that reads them. ``draw`` returns the
    artists it changed.
    """
    n = trace.human_pos.shape[1]
    k_points = 0 if trace.obstacle_points is None else trace.obstacle_points.shape[1]
    read_points = trace.attention is not None and trace.attention.shape[1] == n + k_points
    colors = human_colors(n)
    fig, ax = plt.subplots(figsize=(6, 6))
    pts = np.concatenate(
        (trace.robot_pos, trace.human_pos.reshape(-1, 2), trace.goal[None], obstacle_vertices(trace.obstacles))
    )
    lo, hi = pts.min(0) - 0.8, pts.max(0) + 0.8
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title(episode_title(trace), fontsize=9)
    draw_obstacles(ax, trace.obstacles)
    ax.scatter(*trace.goal, marker="*", s=160, color="red", zorder=5, label="goal")
    (path,) = ax.plot([], [], color=ROBOT_COLOR, lw=1.5)
    robot = ax.add_patch(Circle(trace.robot_pos[0], trace.robot_radius, color=ROBOT_COLOR, zorder=3))
    humans = [
        ax.add_patch(Circle(trace.human_pos[0, j], trace.human_radius[j], color=colors[j], zorder=3)) for j in range(n)
    ]
    labels = [ax.text(0, 0, "", fontsize=7, ha="center", va="bottom", zorder=6) for _ in range(n)]
    positions = np.concatenate((trace.robot_pos[:, None], trace.human_pos), axis=1)
    velocities = np.concatenate((trace.robot_vel[:, None], trace.human_vel), axis=1)
    arrows = ax.quiver(
        positions[0, :, 0], positions[0, :, 1], velocities[0, :, 0], velocities[0, :, 1],
        angles="xy", scale_units="xy", scale=1.0 / arrow_scale, width=0.004, zorder=4,
    )  # fmt: skip
    subgoal = ax.scatter([], [], marker="*", s=120, color="tab:purple", zorder=5, label="subgoal")
    legend = "obstacle points" if k_points else "_nolegend_"
    points = ax.scatter([], [], marker="x", s=30, color="tab:gray", zorder=5, label=legend)
    point_labels = [ax.text(0, 0, "", fontsize=7, ha="left", va="bottom", zorder=6) for _ in range(k_points)]
    clock = ax.text(0.02, 0.97, "", transform=ax.transAxes, va="top")
    ax.legend(loc="lower right", fontsize=7)

    def draw(k: int):
        robot.center = tuple(trace.robot_pos[k])
        path.set_data(trace.robot_pos[: k + 1, 0], trace.robot_pos[: k + 1, 1])
        arrows.set_offsets(positions[k])
        arrows.set_UVC(velocities[k, :, 0], velocities[k, :, 1])
        step = min(k, trace.steps - 1)
        for j, disc in enumerate(humans):
            disc.center = tuple(trace.human_pos[k, j])
            if trace.attention is not None:
                w = trace.attention[step, j]
                disc.set_alpha(0.25 + 0.75 * w / max(float(trace.attention[step].max()), 1e-9))
                labels[j].set_position(trace.human_pos[k, j] + [0, trace.human_radius[j]])
                labels[j].set_text(f"{w:.2f}")
        if trace.subgoal_pos is not None:
            subgoal.set_offsets(trace.subgoal_pos[step][None])
        if k_points:
            seen = trace.obstacle_points[step]
            points.set_offsets(seen[~np.isnan(seen[:, 0])])
            for j, label in enumerate(point_labels):
                shown = read_points and not np.isnan(seen[j, 0])
                label.set_position(seen[j] if shown else (0.0, 0.0))
                label.set_text(f"{trace.attention[step, n + j]:.2f}" if shown else "")
        note = "   (labels: attention weights)" if trace.attention is not None else ""
        clock.set_text(f"t = {k * trace.time_step:.2f} s{note}")
        return [robot, path, arrows, subgoal, points, clock, *humans, *labels, *point_labels]

    return fig, draw


def episode_animation(trace: EpisodeTrace, **kwargs) -> tuple[Figure, FuncAnimation]:
    """The figure and its animation: one frame per time step, the start included (S + 1 frames, 1/dt per s)."""
    fig, draw = episode_frames(trace, **kwargs)
    return fig, FuncAnimation(fig, draw, frames=trace.steps + 1, interval=1000 * trace.time_step, blit=False)


def save_animation(trace: EpisodeTrace, path: str | Path, *, dpi: int = 80) -> Path:
    """Write ``trace`` as ``path`` (.gif or .mp4) in real time (1/dt frames per second)."""
    path = Path(path)
    if path.suffix not in WRITERS:
        raise ValueError(f"animation file must end in {' or '.join(WRITERS)}, got {path.name!r}")
    fig, anim = episode_animation(trace)
    fps = round(1.0 / trace.time_step)
    if path.suffix == ".gif":
        writer = PillowWriter(fps=fps)
    else:
        import imageio_ffmpeg

        plt.rcParams["animation.ffmpeg_path"] = imageio_ffmpeg.get_ffmpeg_exe()
        writer = FFMpegWriter(fps=fps, codec="libx264", extra_args=["-pix_fmt", "yuv420p"])
    path.parent.mkdir(parents=True, exist_ok=True)
    anim.save(path, writer=writer, dpi=dpi)
    plt.close(fig)
    return path
