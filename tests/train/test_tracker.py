"""best.pt and candidates/ as validations come in and when a run resumes (sgnav.train.tracker), with
checkpoint files standing for checkpoints."""

from __future__ import annotations

from sgnav.selection import Validation
from sgnav.train.tracker import candidate_path, restore_candidates, update_candidates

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
