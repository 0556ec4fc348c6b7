"""make sil's entry point: the whole fleet as processes on 127.0.0.1 for one test episode."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def test_sil_episode_reaches_the_goal_close_to_the_simulator(tmp_path):
    checkpoint = ROOT / "experiments" / "checkpoints" / "sg_hdrl_circle5.pt"
    proc = subprocess.run(
        [sys.executable, "-m", "sgnav.bridge", "role=sil", f"checkpoint={checkpoint}", f"out={tmp_path}", "seed=1000"],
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
    # Asynchronous processes, a 0.025 s physics tick and the acceleration limit: close, not equal.
    assert dev["robot_position_error_mean"] < 1.0
    assert (tmp_path / "recorder.png").stat().st_size > 5_000
    lines = (tmp_path / "recorder.jsonl").read_text().splitlines()
    assert any(json.loads(line)["kind"] == "cmd_vel" for line in lines[:2000])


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
    assert result["deviation"]["robot_position_error_mean"] < 1.0
