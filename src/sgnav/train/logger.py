"""Training logs: a compressed CSV (``logger=csv``), plus wandb offline (``logger=wandb``), or none (``none``)."""

from __future__ import annotations

import math
import time
from pathlib import Path

from omegaconf import DictConfig, OmegaConf

from sgnav.runlog import COLUMNS, LOG_NAME, LogWriter, keep_until, read_rows, write_log

__all__ = ["BACKENDS", "COLUMNS", "FLUSH_S", "RunLogger"]

BACKENDS = ("csv", "wandb", "none")
FLUSH_S = 30.0  # a live run's log is readable up to this many seconds back


class RunLogger:
    """Write one row per collector batch to ``out/log.csv.gz`` (and wandb); ``out/config.yaml`` holds the config.

    Rows reach the file at :meth:`flush` (the tracker calls it before every checkpoint), every FLUSH_S
    seconds and at :meth:`close`. A run resumed at ``resume_frames`` into a folder that has a log keeps the
    rows up to those frames and drops the later ones, which the interrupted run wrote after its checkpoint
    and the resumed run redoes; an uncompressed ``log.csv`` of an older run is carried over into the new file.
    """

    def __init__(self, out: Path, cfg: DictConfig, resume_frames: int | None = None) -> None:
        backend = cfg.logger.backend
        if backend not in BACKENDS:
            raise ValueError(f"unknown logger backend {backend!r}; expected one of {', '.join(BACKENDS)}")
        out.mkdir(parents=True, exist_ok=True)
        (out / "config.yaml").write_text(OmegaConf.to_yaml(cfg, resolve=True))
        self._writer = self._wandb = None
        if backend == "none":
            return
        path, older = out / LOG_NAME, out / "log.csv"
        resumed = resume_frames is not None
        if resumed and not path.exists() and older.exists():
            write_log(path, (r for r in read_rows(older) if r.get("frames", "").isdigit()))
            older.unlink()
        if resumed and path.exists():
            keep_until(path, resume_frames)
        self._writer = LogWriter(path, append=resumed and path.exists())
        self._flushed = time.monotonic()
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
        clean = {k: (None if isinstance(v, float) and math.isnan(v) else v) for k, v in row.items()}
        self._writer.write(clean)
        if time.monotonic() - self._flushed >= FLUSH_S:
            self.flush()
        if self._wandb is not None:
            self._wandb.log({k: v for k, v in clean.items() if v is not None}, step=int(row["frames"]))

    def flush(self) -> None:
        """Make every row logged so far readable from the file."""
        if self._writer is not None:
            self._writer.flush()
            self._flushed = time.monotonic()

    def close(self) -> None:
        if self._writer is not None:
            self._writer.close()
        if self._wandb is not None:
            self._wandb.finish()
