"""Training logs: CSV columns, NaN as empty cells, wandb through its offline/disabled modes, and bad backends."""

from __future__ import annotations

import csv
import math

import pytest
from omegaconf import OmegaConf

from sgnav.train.logger import COLUMNS, RunLogger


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
    rows = list(csv.DictReader((tmp_path / "log.csv").open()))
    assert list(rows[0]) == list(COLUMNS)
    assert rows[0]["loss_low"] == "" and rows[1]["val_success"] == "0.5"
    assert (tmp_path / "config.yaml").exists()


def test_resumed_run_appends_after_the_checkpoint_rows(tmp_path):
    first = RunLogger(tmp_path, cfg("csv"))
    for frames in (16, 32, 48):  # the run is killed after logging 48; its checkpoint is at 32
        first.log({"frames": frames})
    first.close()
    logger = RunLogger(tmp_path, cfg("csv", resume="x.pt"), resume_frames=32)
    logger.log({"frames": 48})
    logger.close()
    assert [r["frames"] for r in csv.DictReader((tmp_path / "log.csv").open())] == ["16", "32", "48"]
    assert not (tmp_path / "log.csv.tmp").exists()


def test_none_writes_no_log_and_unknown_backend_is_named(tmp_path):
    RunLogger(tmp_path, cfg("none")).log({"frames": 1})
    assert not (tmp_path / "log.csv").exists()
    with pytest.raises(ValueError, match="unknown logger backend 'tensorboard'"):
        RunLogger(tmp_path, cfg("tensorboard"))
