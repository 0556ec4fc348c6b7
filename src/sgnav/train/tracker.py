"""What every training loop does around its updates: count the training episodes that end, keep their
recent success, collision and return, validate and checkpoint on schedule, log a row, show progress,
and say when the frame schedule or the time budget is spent."""

from __future__ import annotations

import math
import os
import shutil
import time
from collections.abc import Callable
from pathlib import Path

import torch
from omegaconf import DictConfig
from tensordict import TensorDictBase
from tensordict.nn import TensorDictModuleBase
from torchrl.envs import EnvBase
from tqdm import tqdm

from sgnav.checkpoint import load_checkpoint
from sgnav.eval.evaluate import run_episodes
from sgnav.sim.rewards import Outcome
from sgnav.train.logger import RunLogger


def finished_returns(partial: torch.Tensor, reward: torch.Tensor, done: torch.Tensor) -> list[float]:
    """Undiscounted returns of the episodes that end in a collector batch.

    ``partial`` [E] holds each env's return so far and is updated in place; ``reward`` and ``done`` are
    [E, S] (time last, as the Collector lays out a batched env's frames).
    """
    finished: list[float] = []
    for t in range(reward.shape[-1]):
        partial.add_(reward[:, t].double())
        finished += partial[done[:, t]].tolist()
        partial.masked_fill_(done[:, t], 0.0)
    return finished


def validation_success(env: EnvBase, policy: TensorDictModuleBase, episodes: int) -> float:
    """Success rate of ``policy`` on the validation scenarios 0 .. episodes - 1 (CrowdNav's val seeds)."""
    env.set_seed(0)
    rec = run_episodes(env, policy, episodes)
    return float((rec.outcome == Outcome.SUCCESS).mean())


class TrainingTracker:
    """Bookkeeping of one training run; ``counters`` (frames, episodes, successes, wall_s,
    best_val_success) is updated in place.

    Args:
        name: the policy, for the progress bar.
        counters: the run's counters (restored ones when resuming).
        tc: the ``train`` config (num_envs, success_window, snapshots, progress, time_budget_min,
            resume).
        total_frames: length of the frame schedule.
        val_interval: frames between validations.
        out: the run folder (best.pt, last.pt, snapshots/). last.pt is written first and best.pt is its
            copy, so a run killed at any point leaves a best.pt that the resumed run can trust.
        logger: where the rows go.
        validate: success rate of the greedy policy on the validation seeds.
        save: writes a checkpoint to a path and returns it.
    """

    def __init__(
        self,
        name: str,
        counters: dict,
        tc: DictConfig,
        total_frames: int,
        val_interval: int,
        out: Path,
        logger: RunLogger,
        validate: Callable[[], float],
        save: Callable[[Path], Path],
    ) -> None:
        self.counters, self.tc, self.total_frames, self.val_interval = counters, tc, total_frames, val_interval
        self.out, self.logger, self.validate, self.save = out, logger, validate, save
        if tc.resume is not None:
            restore_best(Path(tc.resume), counters, out / "best.pt")
        self.start = time.perf_counter() - counters["wall_s"]
        self.next_val = counters["frames"] + val_interval
        self.recent: list[int] = []
        self.recent_returns: list[float] = []
        self.partial_return = torch.zeros(int(tc.num_envs), dtype=torch.float64)
        self.bar = tqdm(
            total=total_frames, initial=counters["frames"], desc=name, unit="frame", disable=not tc.progress
        )

    def record(self, data: TensorDictBase) -> None:
        """Count a collector batch [E, S]: its frames and the episodes that end in it."""
        c, window = self.counters, int(self.tc.success_window)
        c["frames"] += data.numel()
        done = data["next", "done"].squeeze(-1)
        outcomes = data["next", "outcome"].squeeze(-1)[done].tolist()
        c["episodes"] += len(outcomes)
        c["successes"] += sum(o == Outcome.SUCCESS for o in outcomes)
        self.recent = (self.recent + outcomes)[-window:]
        returns = finished_returns(self.partial_return, data["next", "reward"].squeeze(-1), done)
        self.recent_returns = (self.recent_returns + returns)[-window:]

    def finish_batch(
        self, frames: int, epsilon: float, lr: float, loss_low: float, loss_high: float = math.nan
    ) -> bool:
        """Log the batch (validating and checkpointing when due); True when the run should stop."""
        c, tc = self.counters, self.tc
        c["wall_s"] = time.perf_counter() - self.start
        recent = self.recent
        row = {
            "frames": c["frames"],
            "wall_min": c["wall_s"] / 60,
            "episodes": c["episodes"],
            "train_success": sum(o == Outcome.SUCCESS for o in recent) / max(len(recent), 1),
            "train_collision": sum(o == Outcome.COLLISION for o in recent) / max(len(recent), 1),
            "train_return": sum(self.recent_returns) / len(self.recent_returns) if self.recent_returns else math.nan,
            "epsilon": epsilon,
            "lr": lr,
            "loss_low": loss_low,
            "loss_high": loss_high,
            "frames_per_s": c["frames"] / max(c["wall_s"], 1e-9),
        }
        due = c["frames"] >= self.next_val
        if due:
            row["val_success"] = self.validate()
            self.next_val += self.val_interval
        # The row goes first: a run killed between the two resumes from the older checkpoint, and the
        # log, cut back to that checkpoint's frames, never lacks a row the checkpoint has counted.
        self.logger.log(row)
        if due:
            self.logger.flush()
            if row["val_success"] >= c["best_val_success"]:
                c["best_val_success"], c["best_frames"] = row["val_success"], c["frames"]
            last = self.save(self.out / "last.pt")
            if c["best_frames"] == c["frames"]:
                copy_atomic(last, self.out / "best.pt")
            if tc.snapshots:
                snapshots = self.out / "snapshots"
                snapshots.mkdir(exist_ok=True)
                copy_atomic(last, snapshots / f"frames_{c['frames']:09d}.pt")
        self.bar.update(frames)
        self.bar.set_postfix(
            success=f"{row['train_success']:.2f}",
            eps=f"{epsilon:.2f}",
            loss=f"{loss_low:.4f}",
            fps=f"{row['frames_per_s']:.0f}",
            val=row.get("val_success", ""),
        )
        over_budget = tc.time_budget_min is not None and c["wall_s"] >= 60 * tc.time_budget_min
        return c["frames"] >= self.total_frames or over_budget

    def close(self) -> None:
        self.bar.close()


def copy_atomic(src: Path, dst: Path) -> None:
    """Copy ``src`` to ``dst`` through a temporary file, so ``dst`` is always whole."""
    tmp = dst.with_name(dst.name + ".tmp")
    shutil.copyfile(src, tmp)
    os.replace(tmp, dst)


def restore_best(resume: Path, counters: dict, best: Path) -> None:
    """When the checkpoint a run resumes from is its best (``counters['best_frames']``) but ``best`` is not
    that checkpoint (the run was killed between writing last.pt and copying it), copy it there."""
    if counters["best_frames"] != counters["frames"] or resume.resolve() == best.resolve():
        return
    if best.is_file() and load_checkpoint(best).state["counters"]["frames"] == counters["frames"]:
        return
    copy_atomic(resume, best)
