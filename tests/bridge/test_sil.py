"""make sil's entry point: the whole fleet as processes on 127.0.0.1 for one test episode."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from sgnav.bridge.recording import read_trajectories, recording_trace
from sgnav.bridge.sil import path_deviation
from sgnav.sim.rewards import Outcome

ROOT = Path(__file__).resolve().parents[2]


@pytest.mark.realtime
@pytest.mark.parametrize("tls", [False, True], ids=["tcp", "mutual_tls"])
def test_sil_episode_reaches_the_goal_close_to_the_simulator(tmp_path, tls):
    """make sil, and make sil-tls: every link mutual TLS, every node its own identity, the router's
    access-control list in force (the commander drives, the world publishes the states)."""
    checkpoint = ROOT / "experiments" / "checkpoints" / "sg_hdrl_circle5.pt"
    secure = ["zenoh.tls.enabled=true", f"zenoh.tls.certs={tmp_path / 'certs'}", "zenoh.endpoint=tls/127.0.0.1:7447"]
    proc = subprocess.run(
        [sys.executable, "-m", "sgnav.bridge", "role=sil", f"checkpoint={checkpoint}", f"out={tmp_path}", "seed=1000"]
        + (secure if tls else []),
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert proc.returncode == 0, proc.stderr[-3000:]
    result = json.loads((tmp_path / "outcome.json").read_text())
    assert result["outcome"] == "success", result
    assert all(code == 0 for code in result["exit_codes"].values()), result["exit_codes"]
    assert result["messages_rejected"] == 0 and result["commands_sent"] > 40
    assert result["min_separation"] > 0
    dev = result["deviation"]
    assert dev["in_process_outcome"] == "success"
    # Asynchronous processes, a 0.025 s physics tick and the acceleration limit: close, not equal. The
    # routes around the humans may branch from the third decision on (seed 1002 at 0.75 s, seed 1000 at
    # 2.75-11.25 s; the whole-path mean error was 0.2-1.6 m), so only the start is held to the simulator.
    assert dev["tracked_until"] >= 0.5
    assert (tmp_path / "recorder.png").stat().st_size > 5_000
    lines = (tmp_path / "recorder.jsonl").read_text().splitlines()
    assert any(json.loads(line)["kind"] == "cmd_vel" for line in lines[:2000])
    # The MCAP recording holds the whole fleet and the robot's arrival: the world judges the goal on its
    # 40 Hz physics and stops, so the last recorded state (20 Hz) is one state period short of the goal
    # radius at most (1.5 m/s x 0.05 s), two where a loaded machine drops one (states go with DROP).
    trace = recording_trace(tmp_path / "recording")
    assert trace.human_pos.shape[1] == 5 and trace.outcome != Outcome.COLLISION
    last = read_trajectories(tmp_path / "recording")["robot"][-1]
    assert np.linalg.norm(last[1:3] - trace.goal) < trace.robot_radius + 1.5 * 2 * 0.05


@pytest.mark.realtime
def test_sil_through_the_real_car_path(tmp_path):
    """make sil-driver: robot -> cmd_vel -> role=driver (CarSafety) -> MAVLink -> the world's autopilot end,
    which moves the robot by the setpoints it receives."""
    checkpoint = ROOT / "experiments" / "checkpoints" / "sg_hdrl_circle5.pt"
    proc = subprocess.run(
        [
            sys.executable, "-m", "sgnav.bridge", "role=sil", "sil.driver=mavlink", "sil.recorder=false",
            f"checkpoint={checkpoint}", f"out={tmp_path}", "seed=1000",
        ],
        capture_output=True, text=True, timeout=300,
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr[-3000:]
    result = json.loads((tmp_path / "outcome.json").read_text())
    assert result["outcome"] == "success", result
    assert result["driver"] == "mavlink" and all(code == 0 for code in result["exit_codes"].values())
    # The driver streamed its 20 Hz through the episode and the world's autopilot end received them.
    assert result["driver_setpoints"] >= 20 * result["time"] and result["autopilot_setpoints"] >= 15 * result["time"]
    assert result["messages_rejected"] == 0
    assert result["deviation"]["tracked_until"] >= 0.5


@pytest.mark.realtime
def test_sil_in_a_corridor_the_cars_keep_off_its_walls(tmp_path):
    """A walled scene on the bridge: the ORCA cars avoid the corridor's walls as the simulator's humans do,
    the ORCA robot (which the cars see) has them on its map, and the world judges contact with them."""
    proc = subprocess.run(
        [
            sys.executable, "-m", "sgnav.bridge", "role=sil", "policy=orca", "env=corridor", "env.robot_visible=true",
            "sil.recorder=false", f"out={tmp_path}", "seed=1000",
        ],
        capture_output=True, text=True, timeout=300,
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr[-3000:]
    result = json.loads((tmp_path / "outcome.json").read_text())
    assert result["outcome"] == "success" and result["collided_with"] is None, result
    assert result["deviation"]["in_process_outcome"] == "success"
    world = json.loads((tmp_path / "status_world.json").read_text())
    walls = world["obstacles"]
    assert [w[0][0] for w in walls] == [-1.5, 1.5]
    pos = np.asarray(world["trajectory"]["pos"])  # [ticks, cars, 2]: the robot, then the cars
    assert pos.shape[1] == 6 and np.abs(pos[..., 0]).max() < 1.5 - 0.3  # every disc (0.3 m) inside, all along


def test_path_deviation_tracks_until_the_paths_part():
    steps = np.array([0.0, 0.25, 0.5, 0.75])
    reference = np.array([[0.0, 0.0], [0.0, 0.25], [0.0, 0.5], [0.0, 0.75]])
    # Recorded every 0.125 s: on the reference to 0.25 s, then drifting sideways at 2 m/s.
    t = np.arange(7) * 0.125
    pos = np.stack([np.r_[0.0, 0.0, 0.0, 0.25, 0.5, 0.75, 1.0], t], -1)
    dev = path_deviation(steps, reference, t, pos, tolerance=0.6)
    assert dev["tracked_until"] == 0.5  # 0.5 m apart at 0.5 s, 1.0 m at 0.75 s
    assert dev["compared_until"] == 0.75
    assert np.isclose(dev["robot_position_error_mean"], 1.5 / 4) and dev["robot_position_error_max"] == 1.0
    assert path_deviation(steps, reference, t, pos, tolerance=2.0)["tracked_until"] == 0.75
