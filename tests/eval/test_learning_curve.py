"""sgnav.eval.learning_curve: what the rule and success alone pick among the validations a run recorded."""

from __future__ import annotations

import math

import pytest

from sgnav.eval.learning_curve import picks, recorded_validations
from sgnav.report import main
from sgnav.runlog import write_log
from sgnav.selection import Validation

CURVE = """frames,wall_min,success_rate,collision_rate,timeout_rate,time_to_goal_mean
100000,1.0,0.500,0.5,0.0,15.0
200000,2.0,0.996,0.004,0.0,12.0
300000,3.0,0.993,0.007,0.0,11.0
400000,4.0,0.996,0.004,0.0,11.5
500000,5.0,0.990,0.01,0.0,10.0
"""


def test_the_rule_takes_the_quickest_within_the_margin_and_success_alone_the_latest_best(tmp_path):
    (tmp_path / "learning_curve.csv").write_text(CURVE)
    got = picks(tmp_path / "learning_curve.csv", 0.005)
    # within 0.005 of 0.996: 200k (12.0 s), 300k (11.0 s), 400k (11.5 s); 500k (0.990) is out
    assert got["rule"] == {"frames": 300000, "success": 0.993, "time_to_goal": 11.0}
    assert got["success_alone"]["frames"] == 400000  # 0.996 twice: the latest
    assert picks(tmp_path / "learning_curve.csv", 0.01)["rule"]["frames"] == 500000


def test_a_training_logs_validation_rows_are_read(tmp_path):
    rows = [
        {"frames": 128, "wall_min": 0.1},
        {"frames": 256, "wall_min": 0.2, "val_success": 0.9, "val_time_to_goal": 12.5},
        {"frames": 384, "wall_min": 0.3},
        {"frames": 512, "wall_min": 0.4, "val_success": 0.95},  # a log from before val_time_to_goal
    ]
    write_log(tmp_path / "log.csv.gz", rows)
    vals = recorded_validations(tmp_path)
    assert vals[0] == Validation(256, 0.9, 12.5) and vals[1].frames == 512 and math.isnan(vals[1].time_to_goal)
    (tmp_path / "empty").mkdir()
    write_log(tmp_path / "empty" / "log.csv.gz", rows[:1])
    with pytest.raises(ValueError, match="no validations"):
        picks(tmp_path / "empty", 0.005)


def test_the_report_writes_both_picks_and_its_command(tmp_path):
    (tmp_path / "learning_curve.csv").write_text(CURVE)
    main(["pick", str(tmp_path / "learning_curve.csv"), "--margin", "0.005", "--out", str(tmp_path / "out")])
    md = (tmp_path / "out" / "picks.md").read_text()
    assert "| 5 | 0.3M, 0.993, 11.00 | 0.4M, 0.996, 11.50 |" in md and "--margin 0.005" in md


def test_a_cutoff_in_minutes_picks_among_the_first_validations_only(tmp_path):
    (tmp_path / "learning_curve.csv").write_text(CURVE)
    # wall_min <= 3.0: 100k, 200k, 300k; within 0.005 of 0.996 the quickest is 300k, the best alone 200k
    got = picks(tmp_path / "learning_curve.csv", 0.005, minutes=3.0)
    assert got["validations"] == 3 and got["minutes"] == 3.0
    assert got["rule"]["frames"] == 300000 and got["success_alone"]["frames"] == 200000
    assert picks(tmp_path / "learning_curve.csv", 0.005, minutes=2.5)["rule"]["frames"] == 200000
    with pytest.raises(ValueError, match="within its first 0.5 minutes"):
        picks(tmp_path / "learning_curve.csv", 0.005, minutes=0.5)
    with pytest.raises(ValueError, match="positive"):
        recorded_validations(tmp_path / "learning_curve.csv", minutes=0.0)
    rows = [{"frames": 256, "val_success": 0.9}]  # a log row without its wall_min
    write_log(tmp_path / "log.csv.gz", rows)
    with pytest.raises(ValueError, match="no wall_min"):
        recorded_validations(tmp_path, minutes=15)
    main(
        [
            "pick",
            str(tmp_path / "learning_curve.csv"),
            "--margin",
            "0.005",
            "--minutes",
            "3",
            "--out",
            str(tmp_path / "o"),
        ]
    )
    assert "`, first 3 min | 3 | 0.3M, 0.993, 11.00 | 0.2M, 0.996, 12.00 |" in (tmp_path / "o" / "picks.md").read_text()
    with pytest.raises(SystemExit):
        main(["pick", str(tmp_path / "learning_curve.csv"), "--margin", "0.005", "--minutes", "-1", "--out", "x"])
