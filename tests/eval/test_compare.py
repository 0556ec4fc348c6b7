"""sgnav.eval.compare: recipes side by side from evaluation folders, with hand-computed means and verdicts."""

from __future__ import annotations

import csv
import json

import pytest

from sgnav.eval.compare import compare, read_evaluation
from sgnav.report import main as report_main
from sgnav.runlog import write_log


def write_eval(folder, outcomes, times, paths, *, first_seed=1000, checkpoint=None, humans=5):
    """An evaluation folder as python -m sgnav.eval writes one, from per-episode outcomes, times (s) and paths (m)."""
    folder.mkdir(parents=True)
    with (folder / "episodes.csv").open("w", newline="") as f:
        w = csv.writer(f)
        w.writerow(
            ["seed", "outcome", "time", "return", "return_undiscounted", "danger_steps", "min_dmin", "path_length"]
        )
        for i, (o, t, p) in enumerate(zip(outcomes, times, paths, strict=True)):
            w.writerow([first_seed + i, o, t, 0.0, 10.0 if o == "success" else -2.5, 0, 0.5, p])
    n, ok = len(outcomes), [i for i, o in enumerate(outcomes) if o == "success"]
    metrics = {
        "episodes": n,
        "first_seed": first_seed,
        "scenario": "circle_crossing",
        "num_humans": humans,
        "success_rate": len(ok) / n,
        "collision_rate": outcomes.count("collision") / n,
        "timeout_rate": outcomes.count("timeout") / n,
        "time_to_goal_mean": sum(times[i] for i in ok) / len(ok) if ok else None,
        "path_length_mean": sum(paths[i] for i in ok) / len(ok) if ok else None,
    }
    (folder / "metrics.json").write_text(json.dumps(metrics))
    (folder / "config.yaml").write_text(f"checkpoint: {checkpoint}\n" if checkpoint else "checkpoint: null\n")
    return folder


def test_each_seed_is_a_row_and_each_recipe_has_its_mean_and_sample_std(tmp_path):
    slow = [
        write_eval(tmp_path / "slow_a", ["success"] * 20, [12.0] * 20, [11.0] * 20),
        write_eval(tmp_path / "slow_b", ["success"] * 18 + ["collision"] * 2, [13.0] * 20, [12.0] * 20),
    ]
    quick = [write_eval(tmp_path / f"quick_{k}", ["success"] * 20, [10.0 + k] * 20, [10.0] * 20) for k in range(3)]
    md = compare({"slow": slow, "quick": quick}, tmp_path / "out").read_text()
    assert "| slow | slow_b | - | - | 90.0 | 10.0 | 0.0 | 13.00 | 12.00 |" in md
    # success 100 and 90: mean 95, sample std 7.07; time 12 and 13: 12.5 +- 0.71
    assert "| slow | mean +- std of 2 | | | **95.0 +- 7.1** | **5.0 +- 7.1** | **0.0 +- 0.0** | **12.50 +- 0.71**" in md
    # quick: 10, 11, 12 s -> 11.00 +- 1.00
    assert "**11.00 +- 1.00**" in md
    lines = {line.split(",")[1]: line for line in (tmp_path / "out" / "compare.csv").read_text().splitlines()[1:]}
    assert set(lines) == {"slow_a", "slow_b", "quick_0", "quick_1", "quick_2"}


def test_a_clearly_quicker_recipe_is_better_in_time_and_undecided_in_equal_success(tmp_path):
    base = [
        write_eval(tmp_path / f"b{k}", ["success"] * 40, [12.0 + 0.1 * (i % 3) for i in range(40)], [11.0] * 40)
        for k in range(2)
    ]
    new = [
        write_eval(tmp_path / f"n{k}", ["success"] * 40, [10.0 + 0.1 * (i % 3) for i in range(40)], [10.0] * 40)
        for k in range(2)
    ]
    md = compare({"base": base, "new": new}, tmp_path / "out").read_text()
    assert "new against base, time to goal (lower is better): difference -2.00 s" in md
    time_line = next(line for line in md.splitlines() if line.startswith("- new against base, time to goal"))
    assert time_line.endswith("s: **better**")
    assert "success rate (higher is better): difference +0.00 %, 95% interval [+0.00, +0.00] %: **not decided**" in md
    assert "path length (lower is better): difference -1.00 m" in md


def test_a_slower_recipe_is_worse(tmp_path):
    base = [write_eval(tmp_path / "b", ["success"] * 30, [10.0 + (i % 2) for i in range(30)], [10.0] * 30)]
    new = [write_eval(tmp_path / "n", ["success"] * 30, [13.0 + (i % 2) for i in range(30)], [10.0] * 30)]
    md = compare({"b": base, "n": new}, tmp_path / "o").read_text()
    assert "time to goal (lower is better): difference +3.00 s" in md
    assert md.count("**worse**") == 1


def test_a_recipe_that_never_reaches_the_goal_has_no_time_to_compare(tmp_path):
    base = [write_eval(tmp_path / "b", ["success"] * 30, [10.0] * 30, [10.0] * 30)]
    stuck = [write_eval(tmp_path / "stuck", ["timeout"] * 30, [25.0] * 30, [3.0] * 30)]
    md = compare({"b": base, "stuck": stuck}, tmp_path / "o").read_text()
    assert "| stuck | stuck | - | - | 0.0 | 0.0 | 100.0 | n/a | n/a |" in md
    assert "- stuck against b, time to goal: stuck has no episode to measure it in: **not measurable**" in md
    assert "- stuck against b, success rate (higher is better): difference -100.00 %" in md


def test_evaluations_on_other_episodes_are_refused(tmp_path):
    a = write_eval(tmp_path / "a", ["success"] * 4, [10.0] * 4, [10.0] * 4)
    b = write_eval(tmp_path / "b", ["success"] * 4, [10.0] * 4, [10.0] * 4, first_seed=0)
    with pytest.raises(ValueError, match="different episodes"):
        compare({"a": [a], "b": [b]}, tmp_path / "out")
    with pytest.raises(FileNotFoundError, match="no metrics.json"):
        read_evaluation(tmp_path)


def test_the_training_log_is_read_from_the_folder_or_beside_the_checkpoint(tmp_path):
    rows = [{"frames": 128, "wall_min": 0.01}, {"frames": 4_800_000, "wall_min": 58.5}]
    ckpt = tmp_path / "ckpts" / "run.pt"
    ckpt.parent.mkdir()
    write_log(tmp_path / "ckpts" / "run.log.csv.gz", rows)
    beside = read_evaluation(write_eval(tmp_path / "e1", ["success"], [10.0], [10.0], checkpoint=ckpt))
    assert (beside.frames, beside.wall_min) == (4_800_000, 58.5)
    own = write_eval(tmp_path / "e2", ["success"], [10.0], [10.0])
    write_log(own / "train_log.csv.gz", rows[:1])
    assert read_evaluation(own).frames == 128


def test_the_report_cli_writes_the_table_and_cites_its_command(tmp_path):
    a = write_eval(tmp_path / "a", ["success"] * 4, [10.0] * 4, [10.0] * 4)
    b = write_eval(tmp_path / "b", ["success"] * 4, [11.0] * 4, [10.0] * 4)
    out = tmp_path / "out"
    report_main(["compare", "--group", "one", str(a), "--group", "two", str(b), "--out", str(out)])
    md = (out / "compare.md").read_text()
    assert f"Written by `python -m sgnav.report compare --group one {a} --group two {b} --out {out}`." in md
    with pytest.raises(SystemExit, match="new label"):
        report_main(["compare", "--group", "one", str(a), "--group", "one", str(b), "--out", str(out)])
    with pytest.raises(SystemExit, match="at least one evaluation"):
        report_main(["compare", "--group", "one", "--out", str(out)])
