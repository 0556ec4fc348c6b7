"""Smoke runs of the real training CLI: a checkpoint that sgnav.eval loads, and exact-counter resumption."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest
import torch

from sgnav.checkpoint import load_checkpoint
from sgnav.runlog import SIGNIFICANT_DIGITS, read_rows
from sgnav.train.loop import goal_shaping, linear_schedule
from sgnav.train.tracker import finished_returns

TINY = [
    "train.num_envs=4",
    "train.steps_per_batch=4",
    "train.warmup_frames=32",
    "train.batch_size=16",
    "train.val_interval_frames=128",
    "train.val_episodes=2",
    "train.progress=false",
    "train.updates_per_batch=1",
    "train.total_frames=2000",
    "train.threads=1",
]

LOG_RESOLUTION = 10.0 ** (1 - SIGNIFICANT_DIGITS)  # the log keeps 6 significant digits


def run(module, *args):
    proc = subprocess.run([sys.executable, "-m", module, *args], capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr[-3000:]
    return proc


@pytest.mark.parametrize("policy", ["sg_hdrl", "sg_hdrl_l"])
def test_train_writes_a_checkpoint_that_eval_loads(tmp_path, policy):
    out = tmp_path / policy
    run("sgnav.train", f"policy={policy}", f"train.out={out}", "train.time_budget_min=0.05", *TINY)
    rows = read_rows(out / "log.csv.gz")
    assert rows and int(rows[-1]["frames"]) >= 32
    assert any(r["val_success"] != "" for r in rows) or int(rows[-1]["frames"]) < 128
    ended = [r for r in rows if int(r["episodes"]) > 0]
    # An episode's R_E is one terminal reward (+10 or -2.5; 0 at a time-out) plus discomfort penalties.
    assert all(-2.5 - 25 <= float(r["train_return"]) <= 10 for r in ended)
    assert all(float(r["train_success"]) + float(r["train_collision"]) <= 1 for r in ended)
    ckpt = load_checkpoint(out / "last.pt", expected_policy=policy)
    assert ckpt.state["counters"]["frames"] == int(rows[-1]["frames"])
    run(
        "sgnav.eval",
        f"policy={policy}",
        f"checkpoint={out / 'last.pt'}",
        "eval.episodes=3",
        f"eval.out={tmp_path / 'eval'}",
        "eval.progress=false",
    )
    assert json.loads((tmp_path / "eval" / "metrics.json").read_text())["episodes"] == 3


def test_a_network_trained_on_the_obstacle_points_acts_only_with_them(tmp_path):
    out, nodes = tmp_path / "run", ["env.obstacle_points=4", "policy.obstacle_nodes=true"]
    run("sgnav.train", "policy=sg_hdrl_l", "env=corridor", *nodes, f"train.out={out}", "train.time_budget_min=0.05",
        *TINY)  # fmt: skip
    ev = ["sgnav.eval", "policy=sg_hdrl_l", f"checkpoint={out / 'last.pt'}", "env=corridor", "eval.episodes=2",
          f"eval.out={tmp_path / 'eval'}", "eval.progress=false"]  # fmt: skip
    proc = subprocess.run([sys.executable, "-m", *ev], capture_output=True, text=True, timeout=600)
    assert proc.returncode != 0 and "set policy.obstacle_nodes=true" in proc.stderr
    assert not (tmp_path / "eval").exists()
    run(*ev, *nodes)
    metrics = json.loads((tmp_path / "eval" / "metrics.json").read_text())
    assert metrics["sees_obstacles"] is True and metrics["episodes"] == 2


def test_resume_continues_counters_epsilon_and_log(tmp_path):
    out = tmp_path / "run"
    run(
        "sgnav.train",
        "policy=sg_hdrl",
        f"train.out={out}",
        "train.total_frames=192",
        "train.eps_fraction=1.0",
        *TINY[:-2],
        "train.threads=1",
        "train.save_buffers=true",
        "train.snapshots=true",
    )
    first = load_checkpoint(out / "last.pt")
    frames = first.state["counters"]["frames"]
    assert frames == 192 and (out / "last.buffers").is_dir()
    best = load_checkpoint(out / "best.pt")  # validated at 128 frames
    assert best.state["counters"]["frames"] == 128
    assert best.state["counters"]["best_val_success"] >= 0
    assert [p.name for p in (out / "snapshots").iterdir()] == ["frames_000000128.pt"]
    run(
        "sgnav.train",
        "policy=sg_hdrl",
        f"train.out={out}",
        "train.total_frames=384",
        "train.eps_fraction=1.0",
        f"train.resume={out / 'last.pt'}",
        *TINY[:-2],
        "train.threads=1",
    )
    rows = read_rows(out / "log.csv.gz")
    assert [int(r["frames"]) for r in rows] == list(range(16, 385, 16))  # 4 envs x 4 steps a batch
    # The epsilon schedule goes on from the resumed frame count (schedule over total_frames=384 now).
    at_256 = next(r for r in rows if int(r["frames"]) == 256)
    assert float(at_256["epsilon"]) == pytest.approx(linear_schedule(0.5, 0.1, 384, 256), rel=LOG_RESOLUTION)
    assert float(at_256["lr"]) == pytest.approx(linear_schedule(2e-4, 2e-5, 384, 256), rel=LOG_RESOLUTION)
    second = load_checkpoint(out / "last.pt")
    assert second.state["counters"]["next_train_seed"] > first.state["counters"]["next_train_seed"]
    assert second.state["counters"]["updates"] > first.state["counters"]["updates"]
    assert second.state["low_opt"]["param_groups"][0]["lr"] == pytest.approx(linear_schedule(2e-4, 2e-5, 384, 384))


def test_finished_returns_carries_partial_episodes_across_batches():
    partial = torch.zeros(2, dtype=torch.float64)
    reward = torch.tensor([[1.0, 2.0, 3.0], [0.5, 0.5, 0.5]])
    done = torch.tensor([[False, True, False], [False, False, False]])
    assert finished_returns(partial, reward, done) == [3.0]
    assert partial.tolist() == [3.0, 1.5]
    done = torch.tensor([[True, False, False], [False, True, False]])
    assert finished_returns(partial, torch.ones(2, 3), done) == [4.0, 3.5]
    assert partial.tolist() == [2.0, 1.0]


def test_the_sg_hdrl_l_recipe_reaches_the_goal_with_no_humans(tmp_path):
    # The default recipe (ORCA demonstrations kept in replay, DQfD's margin loss and pre-training) at a
    # CI budget: 4k demonstration frames, 1000 pre-training updates, 20k frames of its own. Without the
    # margin loss the greedy agent picked actions the demonstrator never took and timed out on every
    # validation episode of this task.
    out = tmp_path / "run"
    small = ["env.num_humans=0", "train.num_envs=16", "train.warmup_frames=512", "train.eps_fraction=0.3"]
    run(
        "sgnav.train",
        "policy=sg_hdrl_l",
        "policy.demo_frames=4096",
        "train.demo_updates=1000",
        "train.total_frames=24576",
        "train.val_interval_frames=4096",
        "train.val_episodes=10",
        "train.progress=false",
        f"train.out={out}",
        *small,
    )
    rows = read_rows(out / "log.csv.gz")
    assert float(rows[-1]["train_success"]) >= 0.7  # epsilon 0.1 of its own after the demonstrations
    run(
        "sgnav.eval",
        "policy=sg_hdrl_l",
        "env.num_humans=0",
        f"checkpoint={out / 'best.pt'}",
        "eval.episodes=20",
        f"eval.out={tmp_path / 'eval'}",
        "eval.progress=false",
    )
    metrics = json.loads((tmp_path / "eval" / "metrics.json").read_text())
    assert metrics["success_rate"] >= 0.95


def test_goal_shaping_by_hand():
    state = torch.tensor([[0.0, 4.0, 1.0, 0.0, -4.0, 0.0, 0.0, 0.3]])  # goal (0, 4), at (0, -4): 8 m
    after = state.clone()
    after[0, 4] = -3.75  # 0.25 m closer
    running, ended = torch.tensor([[False]]), torch.tensor([[True]])
    assert goal_shaping(state, after, running, 0.9, 1.0).item() == pytest.approx(0.9 * -7.75 + 8.0)
    assert goal_shaping(state, after, running, 0.9, 2.0).item() == pytest.approx(2 * (0.9 * -7.75 + 8.0))
    # After a terminal step the potential is 0: the shaped return telescopes to -Phi(s_0) whatever the end.
    assert goal_shaping(state, after, ended, 0.9, 1.0).item() == pytest.approx(8.0)


def test_the_two_process_loop_trains_resumes_and_takes_a_sync_checkpoint(tmp_path):
    out = tmp_path / "run"
    common = [*TINY[:-2], "train.threads=1", "train.eps_fraction=1.0", f"train.out={out}"]
    run("sgnav.train", "policy=sg_hdrl_l", "train.collector=sync", "train.total_frames=128", *common)
    first = load_checkpoint(out / "last.pt").state["counters"]
    # Resume the sync run's checkpoint with the collector in a second process, then resume that one.
    for frames in (256, 384):
        run(
            "sgnav.train",
            "policy=sg_hdrl_l",
            "train.collector=async",
            f"train.total_frames={frames}",
            f"train.resume={out / 'last.pt'}",
            *common,
        )
        counters = load_checkpoint(out / "last.pt").state["counters"]
        assert counters["frames"] == frames and counters["updates"] > first["updates"]
        # The worker began no training scenario before the ones the learner received.
        assert counters["next_train_seed"] > first["next_train_seed"]
        first = counters
    rows = read_rows(out / "log.csv.gz")
    assert [int(r["frames"]) for r in rows] == list(range(16, 385, 16))
    assert [int(r["frames"]) for r in rows if r["val_success"]] == [128, 256, 384]


def test_a_resumed_run_replays_the_demonstrations_kept_beside_it(tmp_path):
    out = tmp_path / "run"
    common = [*TINY[:-2], "train.threads=1", "policy.demo_frames=64", "train.demo_updates=4", f"train.out={out}"]
    run("sgnav.train", "policy=sg_hdrl_l", "train.total_frames=128", *common)
    assert (out / "demos").is_dir()
    proc = run("sgnav.train", "policy=sg_hdrl_l", "train.total_frames=192", f"train.resume={out / 'last.pt'}", *common)
    assert "without" not in proc.stdout  # no warning that the demonstrations are missing (logs go to stdout)
    (out / "demos").rename(tmp_path / "elsewhere")
    proc = run("sgnav.train", "policy=sg_hdrl_l", "train.total_frames=256", f"train.resume={out / 'last.pt'}", *common)
    assert "resumed past the demonstrations without" in proc.stdout


def test_the_levels_updated_in_two_threads_give_the_same_run_bit_for_bit(tmp_path):
    runs = {}
    for parallel in (False, True):
        out = tmp_path / f"parallel_{parallel}"
        tiny = [*TINY[:-2], "train.total_frames=256", "train.updates_per_batch=2", "train.threads=1"]
        run("sgnav.train", "policy=sg_hdrl", f"train.out={out}", f"train.parallel_levels={parallel}", *tiny)
        runs[parallel] = load_checkpoint(out / "last.pt")
    serial, parallel = runs[False], runs[True]
    assert serial.state["counters"]["updates"] == parallel.state["counters"]["updates"] > 0
    for net in serial.state["nets"]:
        a, b = serial.state["nets"][net], parallel.state["nets"][net]
        assert a.keys() == b.keys() and all(torch.equal(a[k], b[k]) for k in a), net
    for opt in ("low_opt", "high_opt"):  # the high level's optimiser took its steps too
        assert serial.state[opt]["state"][0]["step"] == parallel.state[opt]["state"][0]["step"] > 0
