"""What every training loop does around its updates: count the training episodes that end, keep their
recent success, collision and return, validate and checkpoint on schedule, log a row, show progress,
and say when the frame schedule or the time budget is spent."""

from __future__ import annotations

import logging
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

from sgnav.envs.factory import base_env
from sgnav.eval.evaluate import run_episodes
from sgnav.eval.metrics import compute_metrics
from sgnav.selection import Validation, candidates, pick
from sgnav.sim.rewards import Outcome
from sgnav.sim.threads import torch_threads, usable_cores
from sgnav.train.logger import RunLogger

log = logging.getLogger("sgnav.train")


def validation_threads(tc: DictConfig) -> int:
    """Threads of a run's validations: ``train.val_threads``, or every core the process may use (null).
    The learner and its collector wait for a validation to end, so it can have their cores."""
    return usable_cores() if tc.val_threads is None else int(tc.val_threads)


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


def validation_metrics(
    env: EnvBase, policy: TensorDictModuleBase, episodes: int, threads: int | None = None
) -> tuple[float, float]:
    """Success rate and mean time to goal (s, NaN when none succeeds) of ``policy`` on the validation
    scenarios 0 .. episodes - 1 (CrowdNav's val seeds), on ``threads`` torch threads (None: the caller's);
    the caller's count is put back after."""
    env.set_seed(0)
    with torch_threads(threads):
        rec = run_episodes(env, policy, episodes)
    cfg = base_env(env).cfg
    m = compute_metrics(rec, cfg.time_step, cfg.time_limit)
    return m["success_rate"], math.nan if m["time_to_goal_mean"] is None else m["time_to_goal_mean"]


class TrainingTracker:
    """Bookkeeping of one training run; ``counters`` (frames, episodes, successes, wall_s, validations,
    best_val_success, best_frames) is updated in place.

    best.pt is the validation :func:`sgnav.selection.pick` keeps (success first, then time to goal,
    ``tc.select_margin``); the checkpoints it may still keep later are in ``out/candidates/``.

    Args:
        name: the policy, for the progress bar.
        counters: the run's counters (restored ones when resuming).
        tc: the ``train`` config (num_envs, success_window, snapshots, progress, time_budget_min,
            resume, select_margin).
        total_frames: length of the frame schedule.
        val_interval: frames between validations.
        out: the run folder (best.pt, last.pt, candidates/, snapshots/). last.pt is written first, then
            its copies, so a run killed at any point leaves files that the resumed run can trust.
        logger: where the rows go.
        validate: success rate and mean time to goal (s) of the greedy policy on the validation seeds.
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
        validate: Callable[[], tuple[float, float]],
        save: Callable[[Path], Path],
    ) -> None:
        self.counters, self.tc, self.total_frames, self.val_interval = counters, tc, total_frames, val_interval
        self.out, self.logger, self.validate, self.save = out, logger, validate, save
        counters.setdefault("validations", [])
        if tc.resume is not None:
            restore_candidates(Path(tc.resume), counters, out, float(tc.select_margin))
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
            # what else the machine runs meanwhile: runs sharing the cores collect fewer frames in a budget
            "load_1min": os.getloadavg()[0],
        }
        due = c["frames"] >= self.next_val
        if due:
            row["val_success"], row["val_time_to_goal"] = self.validate()
            c["validations"].append([c["frames"], row["val_success"], row["val_time_to_goal"]])
            self.next_val += self.val_interval
        # The row goes first: a run killed between the two resumes from the older checkpoint, and the
        # log, cut back to that checkpoint's frames, never lacks a row the checkpoint has counted.
        self.logger.log(row)
        if due:
            self.logger.flush()
            vals = validations(c)
            best = vals[pick(vals, float(tc.select_margin))]
            c["best_val_success"], c["best_frames"] = best.success, best.frames
            last = self.save(self.out / "last.pt")
            # A new checkpoint replaces any file a killed run left under its frames.
            candidate_path(self.out, c["frames"]).unlink(missing_ok=True)
            update_candidates(vals, float(tc.select_margin), self.out, {c["frames"]: last})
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


def validations(counters: dict) -> list[Validation]:
    """The run's validations so far, from its counters."""
    return [Validation(int(f), float(s), float(t)) for f, s, t in counters["validations"]]


def candidate_path(out: Path, frames: int) -> Path:
    return out / "candidates" / f"frames_{frames:09d}.pt"


def update_candidates(vals: list[Validation], margin: float, out: Path, sources: dict[int, Path]) -> None:
    """Make ``out/candidates/`` hold the checkpoints the rule may still keep (a missing one is copied from
    ``sources[frames]``, where it is given), point best.pt at the rule's pick, delete the others."""
    keep = {vals[i].frames for i in candidates(vals, margin)}
    (out / "candidates").mkdir(parents=True, exist_ok=True)
    for frames in keep:
        dst, src = candidate_path(out, frames), sources.get(frames)
        if not dst.is_file() and src is not None and src.is_file():
            copy_atomic(src, dst)
    best = candidate_path(out, vals[pick(vals, margin)].frames)
    if not best.is_file():
        raise FileNotFoundError(f"{best}: the checkpoint the selection rule keeps is missing")
    copy_atomic(best, out / "best.pt")
    for path in (out / "candidates").glob("frames_*.pt"):
        if int(path.stem.removeprefix("frames_")) not in keep:
            path.unlink()


def restore_candidates(resume: Path, counters: dict, out: Path, margin: float) -> None:
    """Bring the candidates of the run that ``resume`` belongs to into ``out/candidates/`` and best.pt up
    to date: the resumed checkpoint itself where it is a candidate (a run killed between writing last.pt
    and copying it), the others from ``resume``'s folder (a resumed run may write to a new folder)."""
    vals = validations(counters)
    if not vals:
        if counters["best_frames"] >= 0:
            log.warning("%s predates the selection rule's history: best.pt is chosen among later validations", resume)
        return
    sources = {v.frames: candidate_path(resume.parent, v.frames) for v in vals}
    update_candidates(vals, margin, out, sources | {int(counters["frames"]): resume})
