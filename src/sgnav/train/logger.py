"""Training logs: a CSV file (``logger=csv``), plus wandb offline (``logger=wandb``), or nothing (``none``)."""

from __future__ import annotations

import csv
import math
import os
from pathlib import Path

from omegaconf import DictConfig, OmegaConf

COLUMNS = (
    "frames",
    "wall_min",
    "episodes",
    "train_success",
    "train_collision",
    "train_return",
    "epsilon",
    "lr",
    "loss_low",
    "loss_high",
    "frames_per_s",
    "val_success",
    "imitation_epoch",
    "loss_imitation",
)
BACKENDS = ("csv", "wandb", "none")


class RunLogger:
    """Write one row per collector batch to ``out/log.csv`` (and wandb); ``out/config.yaml`` holds the config.

    A run resumed at ``resume_frames`` into a folder that has a log keeps the rows up to those frames and
    drops the later ones, which the interrupted run wrote after its checkpoint and the resumed run redoes.
    """

    def __init__(self, out: Path, cfg: DictConfig, resume_frames: int | None = None) -> None:
        backend = cfg.logger.backend
        if backend not in BACKENDS:
            raise ValueError(f"unknown logger backend {backend!r}; expected one of {', '.join(BACKENDS)}")
        out.mkdir(parents=True, exist_ok=True)
        (out / "config.yaml").write_text(OmegaConf.to_yaml(cfg, resolve=True))
        self._file = self._writer = self._wandb = None
        if backend == "none":
            return
        path = out / "log.csv"
        fresh = not path.exists() or resume_frames is None
        if not fresh:
            _truncate(path, resume_frames)
        self._file = path.open("w" if fresh else "a", newline="")
        self._writer = csv.DictWriter(self._file, fieldnames=COLUMNS)
        if fresh:
            self._writer.writeheader()
        if backend == "wandb":
            import wandb

            self._wandb = wandb.init(
                project=cfg.logger.project,
                mode=cfg.logger.mode,
                dir=str(out),
                config=OmegaConf.to_container(cfg, resolve=True),
            )

    def log(self, row: dict) -> None:
        if self._writer is None:
            return
        clean = {k: ("" if isinstance(v, float) and math.isnan(v) else v) for k, v in row.items()}
        self._writer.writerow({k: clean.get(k, "") for k in COLUMNS})
        self._file.flush()
        if self._wandb is not None:
            self._wandb.log({k: v for k, v in clean.items() if v != ""}, step=int(row["frames"]))

    def close(self) -> None:
        if self._file is not None:
            self._file.close()
        if self._wandb is not None:
            self._wandb.finish()


def _truncate(path: Path, frames: int) -> None:
    """Keep the rows of ``path`` logged at or before ``frames`` (written atomically)."""
    with path.open(newline="") as f:
        rows = [r for r in csv.DictReader(f) if r.get("frames", "").isdigit() and int(r["frames"]) <= frames]
    tmp = path.with_name(path.name + ".tmp")
    with tmp.open("w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=COLUMNS, extrasaction="ignore")
        writer.writeheader()
        writer.writerows(rows)
    os.replace(tmp, path)
