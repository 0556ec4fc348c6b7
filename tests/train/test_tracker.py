"""best.pt and candidates/ as validations come in and when a run resumes (sgnav.train.tracker), with
checkpoint files standing for checkpoints."""

from __future__ import annotations

import os

import numpy as np
import torch

from sgnav.envs.factory import make_env
from sgnav.eval.evaluate import run_episodes
from sgnav.policies.sg_hdrl import build_modules, env_transforms
from sgnav.selection import Validation
from sgnav.sim.threads import torch_threads
from sgnav.train import tracker
from sgnav.train.tracker import candidate_path, restore_candidates, update_candidates

from .agents import config

MARGIN = 0.005
HISTORY = [(0.990, 11.9), (0.996, 11.6), (0.992, 11.0), (0.999, 12.0)]


def validate(out, vals: list[Validation], frames: int, success: float, time_to_goal: float) -> None:
    """What the tracker does after a validation: write last.pt, then update the candidates."""
    vals.append(Validation(frames, success, time_to_goal))
    (out / "last.pt").write_text(f"checkpoint {frames}")
    update_candidates(vals, MARGIN, out, {frames: out / "last.pt"})


def kept(out) -> list[int]:
    return sorted(int(p.stem[7:]) for p in (out / "candidates").glob("frames_*.pt"))


def test_best_pt_follows_the_rule_and_only_candidates_are_kept(tmp_path):
    vals: list[Validation] = []
    seen = []
    for i, (s, t) in enumerate(HISTORY):
        validate(tmp_path, vals, i + 1, s, t)
        seen.append(((tmp_path / "best.pt").read_text(), kept(tmp_path)))
    assert seen == [
        ("checkpoint 1", [1]),
        ("checkpoint 2", [2]),  # 0.996 puts 0.990 out of the margin
        ("checkpoint 3", [2, 3]),  # quicker within the margin; 2 stays (more successful)
        ("checkpoint 2", [2, 4]),  # 0.999 puts 0.992 out: the pick goes back to a kept checkpoint
    ]


def test_a_resumed_run_in_a_new_folder_takes_the_candidates_and_the_pick_along(tmp_path):
    first, second = tmp_path / "first", tmp_path / "second"
    first.mkdir()
    vals: list[Validation] = []
    for i, (s, t) in enumerate(HISTORY[:3]):
        validate(first, vals, i + 1, s, t)
    counters = {"frames": 3, "best_frames": 3, "validations": [list(v) for v in vals]}
    restore_candidates(first / "last.pt", counters, second, MARGIN)
    assert kept(second) == [2, 3] and (second / "best.pt").read_text() == "checkpoint 3"
    validate(second, vals, 4, *HISTORY[3])
    assert (second / "best.pt").read_text() == "checkpoint 2"


def test_killed_between_last_pt_and_its_copy_the_resume_makes_the_copy(tmp_path):
    vals: list[Validation] = []
    validate(tmp_path, vals, 1, *HISTORY[0])
    (tmp_path / "last.pt").write_text("checkpoint 2")  # saved; killed before update_candidates
    counters = {"frames": 2, "best_frames": 2, "validations": [list(v) for v in (*vals, Validation(2, *HISTORY[1]))]}
    restore_candidates(tmp_path / "last.pt", counters, tmp_path, MARGIN)
    assert kept(tmp_path) == [2] and (tmp_path / "best.pt").read_text() == "checkpoint 2"
    assert candidate_path(tmp_path, 2).read_text() == "checkpoint 2"


def test_a_validation_runs_on_its_own_thread_count_and_gives_the_same_metrics(monkeypatch):
    cfg = config()
    torch.manual_seed(0)
    modules = build_modules(cfg.policy)
    env = make_env(cfg.env, 8, 0, transforms=env_transforms(cfg.policy))
    greedy = modules.policy(explore=False)
    counts = []

    def counting(*args):
        counts.append(torch.get_num_threads())
        return run_episodes(*args)

    monkeypatch.setattr(tracker, "run_episodes", counting)
    with torch_threads(1):
        metrics = [tracker.validation_metrics(env, greedy, 8, threads) for threads in (2, 1, None)]
        assert torch.get_num_threads() == 1
    assert counts == [2, 1, 1]
    np.testing.assert_array_equal(metrics[0], metrics[1])  # NaN time to goal: none succeeded in either
    np.testing.assert_array_equal(metrics[1], metrics[2])


def test_validations_take_every_usable_core_unless_told(tmp_path):
    assert tracker.validation_threads(config().train) == len(os.sched_getaffinity(0))
    assert tracker.validation_threads(config("train.val_threads=1").train) == 1
