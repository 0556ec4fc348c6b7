"""Training logs: compressed CSV columns, NaN as empty cells, wandb through its offline/disabled modes, resumes,
and bad backends."""

from __future__ import annotations

import csv
import math

import pytest
from omegaconf import OmegaConf

from sgnav.runlog import COLUMNS, read_rows
from sgnav.train.logger import RunLogger


def cfg(backend, mode="disabled", resume=None):
    return OmegaConf.create(
        {"logger": {"backend": backend, "project": "sgnav", "mode": mode}, "train": {"resume": resume}}
    )


@pytest.mark.parametrize("backend", ["csv", "wandb"])
def test_rows_are_written_with_empty_cells_for_missing_values(tmp_path, backend):
    logger = RunLogger(tmp_path, cfg(backend))
    logger.log({"frames": 10, "wall_min": 0.1, "loss_low": math.nan})
    logger.log({"frames": 20, "wall_min": 0.2, "val_success": 0.5})
    logger.close()
    rows = read_rows(tmp_path / "log.csv.gz")
    assert list(rows[0]) == list(COLUMNS)
    assert rows[0]["loss_low"] == "" and rows[1]["val_success"] == "0.5"
    assert (tmp_path / "config.yaml").exists() and not (tmp_path / "log.csv").exists()


def test_flushed_rows_are_readable_while_the_run_goes_on(tmp_path):
    logger = RunLogger(tmp_path, cfg("csv"))
    logger.log({"frames": 16, "lr": 1 / 3})
    logger.flush()  # what the tracker does before each checkpoint
    logger.log({"frames": 32})  # not flushed yet: the run may still die before it reaches the file
    assert [(r["frames"], r["lr"]) for r in read_rows(tmp_path / "log.csv.gz")] == [("16", "0.333333")]
    logger.close()
    assert [r["frames"] for r in read_rows(tmp_path / "log.csv.gz")] == ["16", "32"]


def test_resumed_run_appends_after_the_checkpoint_rows(tmp_path):
    first = RunLogger(tmp_path, cfg("csv"))
    for frames in (16, 32, 48):  # the run is killed after logging 48; its checkpoint is at 32
        first.log({"frames": frames})
    first.close()
    logger = RunLogger(tmp_path, cfg("csv", resume="x.pt"), resume_frames=32)
    logger.log({"frames": 48})
    logger.close()
    assert [r["frames"] for r in read_rows(tmp_path / "log.csv.gz")] == ["16", "32", "48"]
    assert not (tmp_path / "log.csv.gz.tmp").exists()


def test_a_resumed_older_run_carries_its_plain_log_over(tmp_path):
    with (tmp_path / "log.csv").open("w", newline="") as f:
        csv.writer(f).writerows([["frames", "wall_min"], [16, 0.1], [32, 0.2], [48, 0.3]])
    logger = RunLogger(tmp_path, cfg("csv", resume="x.pt"), resume_frames=32)
    logger.log({"frames": 48, "wall_min": 0.35})
    logger.close()
    rows = read_rows(tmp_path / "log.csv.gz")
    assert [(r["frames"], r["wall_min"]) for r in rows] == [("16", "0.1"), ("32", "0.2"), ("48", "0.35")]
    assert not (tmp_path / "log.csv").exists()


def test_none_writes_no_log_and_unknown_backend_is_named(tmp_path):
    RunLogger(tmp_path, cfg("none")).log({"frames": 1})
    assert not (tmp_path / "log.csv.gz").exists()
    with pytest.raises(ValueError, match="unknown logger backend 'tensorboard'"):
        RunLogger(tmp_path, cfg("tensorboard"))
