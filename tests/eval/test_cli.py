"""The eval CLI on a few episodes: result files, batch-size invariance and clear errors."""

from __future__ import annotations

import csv
import json
import subprocess
import sys

import pytest


def run_eval(tmp_path, *overrides, check=True):
    out = tmp_path / "out"
    cmd = [sys.executable, "-m", "sgnav.eval", f"eval.out={out}", "eval.progress=false", *overrides]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    if check:
        assert proc.returncode == 0, proc.stderr
    return out, proc


def test_eval_writes_metrics_and_episodes(tmp_path):
    out, _ = run_eval(
        tmp_path, "policy=orca", "env.num_humans=5", "eval.episodes=8", "eval.num_envs=3", "eval.seed=1000"
    )
    metrics = json.loads((out / "metrics.json").read_text())
    for key in (
        "episodes",
        "success_rate",
        "collision_rate",
        "collision_human_rate",
        "collision_obstacle_rate",
        "timeout_rate",
        "time_to_goal_mean",
        "time_to_goal_p75",
        "time_to_goal_p90",
        "return_mean",
        "return_undiscounted_mean",
        "danger_frequency",
        "min_dist_mean",
        "path_length_mean",
    ):
        assert key in metrics
    assert metrics["episodes"] == 8
    assert metrics["success_rate"] + metrics["collision_rate"] + metrics["timeout_rate"] == pytest.approx(1.0)
    rows = list(csv.DictReader((out / "episodes.csv").open()))
    assert [int(r["seed"]) for r in rows] == list(range(1000, 1008))
    assert all(r["collided_with"] == ("human" if r["outcome"] == "collision" else "") for r in rows)
    assert (out / "config.yaml").exists()

    other, _ = run_eval(tmp_path / "b", "policy=orca", "eval.episodes=8", "eval.num_envs=8", "eval.seed=1000")
    assert (other / "episodes.csv").read_text() == (out / "episodes.csv").read_text()


def test_eval_names_an_unknown_policy(tmp_path):
    _, proc = run_eval(tmp_path, "policy=orca", "policy.name=nope", "eval.episodes=2", check=False)
    assert proc.returncode == 2 and not any(tmp_path.iterdir())
    assert "policy.name = 'nope': must be one of linear, lm_sarl, orca, sarl, sg_hdrl, sg_hdrl_l" in proc.stderr


def test_eval_names_the_obstacle_a_robot_ran_into(tmp_path):
    wall = "env.obstacles=[[[-1.0,-2.0],[1.0,-2.0]]]"
    out, proc = run_eval(tmp_path, "policy=linear", "env.num_humans=0", wall, "eval.episodes=3", "eval.seed=1000")
    assert "linear does not observe the scene's 1 obstacles" in proc.stdout + proc.stderr
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["collision_obstacle_rate"] == metrics["collision_rate"] == 1.0
    rows = list(csv.DictReader((out / "episodes.csv").open()))
    assert [(r["outcome"], r["time"], r["collided_with"]) for r in rows] == [("collision", "1.75", "obstacle")] * 3
