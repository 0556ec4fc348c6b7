"""Animations: one frame per time step (the start included) in both formats."""

from __future__ import annotations

import imageio_ffmpeg
import numpy as np
import pytest
from PIL import Image

from sgnav.eval.animate import episode_frames, save_animation


def test_gif_and_mp4_have_one_frame_per_step(orca_trace, tmp_path):
    gif = save_animation(orca_trace, tmp_path / "e.gif", dpi=40)
    with Image.open(gif) as im:
        assert im.n_frames == orca_trace.steps + 1
        assert im.size == (240, 240)
    mp4 = save_animation(orca_trace, tmp_path / "e.mp4", dpi=40)
    frames, _ = imageio_ffmpeg.count_frames_and_secs(str(mp4))
    assert frames == orca_trace.steps + 1
    with pytest.raises(ValueError, match="must end in"):
        save_animation(orca_trace, tmp_path / "e.avi")


def test_frames_show_the_recorded_state(sg_traces):
    sg = sg_traces[0]
    fig, draw = episode_frames(sg)
    k = 10
    draw(k)
    ax = fig.axes[0]
    robot = ax.patches[0]
    np.testing.assert_array_equal(robot.center, sg.robot_pos[k])
    np.testing.assert_array_equal([p.center for p in ax.patches[1:]], sg.human_pos[k])
    labels = [t.get_text() for t in ax.texts if t.get_text() and not t.get_text().startswith("t =")]
    assert labels == [f"{w:.2f}" for w in sg.attention[k]]


def test_frames_label_the_obstacle_points_a_policy_reads():
    from sgnav.eval.trace import trace_policy

    from .conftest import SG_HDRL, eval_cfg

    cfg = eval_cfg("policy=sg_hdrl", "env=circle_pillars", "env.obstacle_points=4", "policy.obstacle_nodes=true")
    t = trace_policy(cfg.env, cfg.policy, str(SG_HDRL.with_name("sg_hdrl_pillars5_obstacles.pt")), 1000, 1)[0]
    fig, draw = episode_frames(t)
    k = 5
    draw(k)
    ax = fig.axes[0]
    crosses = [c for c in ax.collections if c.get_label() == "obstacle points"][0]
    seen = t.obstacle_points[k][~np.isnan(t.obstacle_points[k, :, 0])]
    np.testing.assert_array_equal(crosses.get_offsets(), seen)
    # The texts: the 5 humans' labels, then the 4 points' (empty for a row beyond the scene's edges), the clock.
    texts = ax.texts[5:9]
    for j, text in enumerate(texts):
        if np.isnan(t.obstacle_points[k, j, 0]):
            assert text.get_text() == ""
        else:
            assert text.get_text() == f"{t.attention[k, 5 + j]:.2f}"
            np.testing.assert_allclose(text.get_position(), t.obstacle_points[k, j])
    assert any(text.get_text() for text in texts)
