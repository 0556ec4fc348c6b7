"""Figures are drawn from the recorded episodes: check the artists' data, not pixels."""

from __future__ import annotations

import csv

import matplotlib.pyplot as plt
import numpy as np
import pytest
from PIL import Image

from sgnav.eval.plots import action_value_figure, read_log, training_curves, trajectory_figure
from sgnav.eval.trace import trace_policy
from sgnav.sim.kinematics import action_velocities

from .conftest import eval_cfg


def by_gid(ax, gid):
    return [a for a in ax.get_children() if a.get_gid() == gid]


def test_trajectory_figure_plots_the_recorded_positions(sg_traces, orca_trace, tmp_path):
    sg = sg_traces[0]
    fig = trajectory_figure([orca_trace, sg])
    ax_orca, ax_sg = fig.axes
    np.testing.assert_array_equal(by_gid(ax_sg, "robot_path")[0].get_xydata(), sg.robot_pos)
    np.testing.assert_array_equal(by_gid(ax_orca, "robot_path")[0].get_xydata(), orca_trace.robot_pos)
    for j in range(5):
        np.testing.assert_array_equal(by_gid(ax_sg, f"human_path_{j}")[0].get_xydata(), sg.human_pos[:, j])
    np.testing.assert_array_equal(by_gid(ax_sg, "subgoals")[0].get_offsets(), sg.subgoal_pos[sg.decision])
    assert not by_gid(ax_orca, "subgoals")
    labels = {t.get_text() for t in ax_orca.get_legend().get_texts()}
    assert "collision" in labels
    assert "collision" not in {t.get_text() for t in ax_sg.get_legend().get_texts()}
    fig.savefig(tmp_path / "t.png", dpi=50)
    plt.close(fig)
    assert Image.open(tmp_path / "t.png").size == (500, 250)


def test_action_value_figure_marks_the_greedy_action(sg_traces):
    sg = sg_traces[0]
    step = 6
    fig = action_value_figure(sg, step)
    polar, bars = fig.axes[0], fig.axes[2]
    q = sg.action_value[step]
    mesh = polar.collections[0]
    np.testing.assert_array_equal(np.asarray(mesh.get_array()).reshape(5, 16), q[1:].reshape(16, 5).T)
    theta, r = by_gid(polar, "greedy")[0].get_offsets()[0]
    v = action_velocities().double().numpy()[int(np.argmax(q))]
    assert r == pytest.approx(np.linalg.norm(v), abs=1e-6)
    assert np.cos(theta) * r == pytest.approx(v[0], abs=1e-6)
    heights = [p.get_height() for p in bars.patches]
    np.testing.assert_allclose(heights, sg.subgoal_value[step], rtol=1e-6)
    with pytest.raises(ValueError, match="step must be in"):
        action_value_figure(sg, sg.steps)
    plt.close(fig)


def test_training_curves_overlay_runs_and_say_what_is_missing(tmp_path):
    cols = ["frames", "wall_min", "train_success", "epsilon", "loss_low", "val_success"]
    rows = [[128 * i, 0.1 * i, 0.1 * i, 0.5 - 0.01 * i, 1.0 / i, 0.5 if i == 3 else ""] for i in range(1, 5)]
    path = tmp_path / "log.csv"
    with path.open("w", newline="") as f:
        csv.writer(f).writerows([cols, *rows])
    assert read_log(path)["frames"].tolist() == [128, 256, 384, 512]
    fig = training_curves({"a": path, "b": path}, x="wall_min")
    success = fig.axes[0]
    lines = success.get_lines()
    assert len(lines) == 4  # train and val for both runs
    np.testing.assert_allclose(lines[0].get_xydata(), [[0.1 * i, 0.1 * i] for i in range(1, 5)])
    np.testing.assert_allclose(lines[1].get_xydata(), [[0.3, 0.5]])
    assert [t.get_text() for t in fig.axes[1].texts] == ["not logged"]  # no train_collision column
    with pytest.raises(ValueError, match="x must be"):
        training_curves({"a": path}, x="episodes")
    plt.close(fig)


def test_trajectories_draw_the_obstacles_and_name_an_obstacle_collision():
    pillar, wall = [[-0.5, -0.5], [0.5, -0.5], [0.5, 0.5], [-0.5, 0.5]], [[-1.0, -2.0], [1.0, -2.0]]
    cfg = eval_cfg("policy=linear", "env.num_humans=0", f"env.obstacles=[{pillar},{wall}]")
    trace = trace_policy(cfg.env, cfg.policy, None, 1000, 1)[0]
    assert trace.collision_obstacle and trace.steps == 7  # the straight line runs into the wall
    fig = trajectory_figure([trace])
    ax = fig.axes[0]
    np.testing.assert_array_equal(by_gid(ax, "obstacle_0")[0].get_xy()[:4], pillar)
    np.testing.assert_array_equal(by_gid(ax, "obstacle_1")[0].get_xydata(), wall)
    assert "collision (obstacle)" in {t.get_text() for t in ax.get_legend().get_texts()}
    plt.close(fig)
