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
