"""The two-timescale DQN training loop of SG-HDRL (and of SG-HDRL-L, its low level alone).

One ``Collector`` pass over a batched CrowdNavEnv feeds both levels: every step goes to the low-level
buffer with R_L = R_E + alpha * R_I and the subgoal held on both sides of the transition; every
decision goes, once its option has ended, to the high-level buffer as one SMDP transition
(``OptionTransitions``). Each level has its own DQN loss and discount (gamma_l per step, gamma_h per
decision), target network, optimiser and epsilon schedule. Read top to bottom, as CleanRL's dqn.py.
"""

from __future__ import annotations

import logging
import math
import random
import shutil
import time
from pathlib import Path

import numpy as np
import torch
from omegaconf import DictConfig
from tensordict import TensorDictBase
from torchrl.collectors import Collector
from torchrl.data import LazyTensorStorage, TensorDictReplayBuffer
from torchrl.objectives import DQNLoss, SoftUpdate
from tqdm import tqdm

from sgnav.envs.factory import make_env
from sgnav.eval.evaluate import run_episodes
from sgnav.policies.sg_hdrl import OBS_KEYS, build_modules, env_transforms, hierarchical
from sgnav.sim.rewards import Outcome
from sgnav.train.checkpoint import load_checkpoint, save_checkpoint
from sgnav.train.logger import RunLogger
from sgnav.train.option_buffer import OptionTransitions

log = logging.getLogger("sgnav.train")

POLICIES = ("sg_hdrl", "sg_hdrl_l")
TRAIN_SEED_OFFSET = 2000


def linear_schedule(start: float, end: float, duration: float, t: float) -> float:
    """Linear from ``start`` to ``end`` over ``duration``, then ``end`` (CleanRL's schedule)."""
    if duration <= 0:
        return end
    return start + min(t / duration, 1.0) * (end - start)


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


def _make_loss(value_net, gamma: float, tau: float, double_dqn: bool, **keys) -> tuple[DQNLoss, SoftUpdate]:
    loss = DQNLoss(value_net, loss_function="l2", delay_value=True, double_dqn=double_dqn, action_space="categorical")
    if keys:
        loss.set_keys(**keys)
    loss.make_value_estimator(gamma=gamma)
    return loss, SoftUpdate(loss, tau=tau)


def _dqn_update(
    loss: DQNLoss, opt: torch.optim.Optimizer, target: SoftUpdate, batch: TensorDictBase, grad_clip: float
) -> float:
    """One gradient step on a sampled batch, then the soft target update; returns the loss value."""
    value = loss(batch)["loss"]
    opt.zero_grad()
    value.backward()
    torch.nn.utils.clip_grad_norm_(loss.parameters(), grad_clip)
    opt.step()
    target.step()
    return value.item()


def _low_level_batch(data: TensorDictBase, hier: bool, alpha: float) -> TensorDictBase:
    """Low-level transitions [B*T]: the subgoal is held across the step (h-DQN), reward R_E + alpha * R_I."""
    keys = [*OBS_KEYS, "action", *(("next", k) for k in (*OBS_KEYS, "reward", "done", "terminated", "truncated"))]
    if hier:
        keys += ["subgoal_offset", "subgoal_pos", ("next", "intrinsic_reward")]
    low = data.select(*keys)
    if hier:
        low.set(("next", "subgoal_offset"), low["subgoal_pos"] - low["next", "robot_state"][..., 3:5])
        low.set(("next", "low_reward"), low["next", "reward"] + alpha * low["next", "intrinsic_reward"])
        low = low.exclude("subgoal_pos", ("next", "intrinsic_reward"))
    return low.reshape(-1)


def train(cfg: DictConfig) -> Path:
    """Train ``cfg.policy`` (sg_hdrl or sg_hdrl_l) as configured; returns the final checkpoint path."""
    name = cfg.policy.name
    if name not in POLICIES:
        raise ValueError(f"sgnav.train trains {', '.join(POLICIES)}; got policy={name!r}")
    tc = cfg.train
    if tc.threads is not None:
        torch.set_num_threads(int(tc.threads))
    random.seed(cfg.seed)
    np.random.seed(cfg.seed)
    torch.manual_seed(cfg.seed)
    hier = hierarchical(cfg.policy)
    out = Path(tc.out)

    # Networks, losses, optimisers.
    modules = build_modules(cfg.policy)
    low_keys = {"reward": "low_reward"} if hier else {}
    low_loss, low_target = _make_loss(modules.low_value, tc.gamma_l, tc.tau, tc.double_dqn, **low_keys)
    low_opt = torch.optim.Adam(low_loss.parameters(), lr=tc.lr)
    low_rb = TensorDictReplayBuffer(storage=LazyTensorStorage(int(tc.buffer_size)), batch_size=int(tc.batch_size))
    if hier:
        high_loss, high_target = _make_loss(
            modules.high_value,
            tc.gamma_h,
            tc.tau,
            tc.double_dqn,
            action="subgoal",
            action_value="subgoal_value",
            value="chosen_subgoal_value",
        )
        high_opt = torch.optim.Adam(high_loss.parameters(), lr=tc.lr)
        high_rb = TensorDictReplayBuffer(storage=LazyTensorStorage(int(tc.buffer_size)), batch_size=int(tc.batch_size))
        options = OptionTransitions(int(cfg.policy.option_period), OBS_KEYS)

    counters = {
        "frames": 0,
        "decisions": 0,
        "episodes": 0,
        "successes": 0,
        "updates": 0,
        "wall_s": 0.0,
        "next_train_seed": TRAIN_SEED_OFFSET,
        "best_val_success": -1.0,
    }
    if tc.resume is not None:
        ckpt = load_checkpoint(tc.resume, expected_policy=name)
        ckpt.load_nets(modules.nets())
        st = ckpt.state
        low_loss.load_state_dict(st["low_loss"])
        low_opt.load_state_dict(st["low_opt"])
        if hier:
            high_loss.load_state_dict(st["high_loss"])
            high_opt.load_state_dict(st["high_opt"])
            options.load_state_dict(st["options"])
        counters.update(st["counters"])
        torch.set_rng_state(st["rng"]["torch"])
        np.random.set_state(st["rng"]["numpy"])
        random.setstate(st["rng"]["python"])
        buffers = Path(tc.resume).with_suffix(".buffers")
        if buffers.is_dir():
            low_rb.loads(buffers / "low")
            if hier:
                high_rb.loads(buffers / "high")
        log.info("resumed %s at %d frames from %s", name, counters["frames"], tc.resume)

    # Training episodes are scenario seeds 2000 + i (CrowdNav's train offset), in order; a resumed run
    # starts after the last episode begun before the checkpoint. Validation: seeds 0 .. val_episodes - 1.
    env = make_env(cfg.env, int(tc.num_envs), counters["next_train_seed"], transforms=env_transforms(cfg.policy))
    val_env = make_env(cfg.env, int(tc.val_episodes), 0, transforms=env_transforms(cfg.policy))
    collector = Collector(
        env,
        modules.policy(explore=True),
        frames_per_batch=int(tc.num_envs) * int(tc.steps_per_batch),
        total_frames=-1,
        auto_register_policy_transforms=False,
    )
    greedy = modules.policy(explore=False)
    logger = RunLogger(out, cfg)

    def epsilon(frames: int) -> float:
        return linear_schedule(tc.eps_start, tc.eps_end, tc.eps_fraction * tc.total_frames, frames)

    optimisers = [low_opt, high_opt] if hier else [low_opt]

    def set_lr(frames: int) -> float:
        lr_end = tc.lr if tc.lr_end is None else tc.lr_end
        lr = linear_schedule(tc.lr, lr_end, tc.total_frames, frames)
        for opt in optimisers:
            for group in opt.param_groups:
                group["lr"] = lr
        return lr

    def save(path: Path) -> Path:
        counters["next_train_seed"] = env.base_env.next_scenario_seed
        state = {
            "nets": {k: v.state_dict() for k, v in modules.nets().items()},
            "low_loss": low_loss.state_dict(),
            "low_opt": low_opt.state_dict(),
            "counters": dict(counters),
            "rng": {"torch": torch.get_rng_state(), "numpy": np.random.get_state(), "python": random.getstate()},
        }
        if hier:
            state.update(high_loss=high_loss.state_dict(), high_opt=high_opt.state_dict(), options=options.state_dict())
        if tc.save_buffers:
            buffers = path.with_suffix(".buffers")
            buffers.mkdir(parents=True, exist_ok=True)
            low_rb.dumps(buffers / "low")
            if hier:
                high_rb.dumps(buffers / "high")
        return save_checkpoint(path, name, cfg, state)

    def validate() -> float:
        val_env.set_seed(0)
        rec = run_episodes(val_env, greedy, int(tc.val_episodes))
        return float((rec.outcome == Outcome.SUCCESS).mean())

    start = time.perf_counter() - counters["wall_s"]
    next_val = counters["frames"] + int(tc.val_interval_frames)
    recent: list[int] = []
    recent_returns: list[float] = []
    partial_return = torch.zeros(int(tc.num_envs), dtype=torch.float64)
    loss_l = loss_h = math.nan
    bar = tqdm(total=int(tc.total_frames), initial=counters["frames"], desc=name, unit="frame", disable=not tc.progress)
    for data in collector:
        counters["frames"] += data.numel()
        eps = epsilon(counters["frames"])
        lr = set_lr(counters["frames"])
        modules.low_greedy.eps.fill_(eps)
        low_rb.extend(_low_level_batch(data, hier, float(tc.alpha)))
        if hier:
            modules.high_greedy.eps.fill_(eps)
            decisions = options(data)
            counters["decisions"] += decisions.numel()
            if decisions.numel():
                high_rb.extend(decisions)

        done = data["next", "done"].squeeze(-1)
        outcomes = data["next", "outcome"].squeeze(-1)[done].tolist()
        counters["episodes"] += len(outcomes)
        counters["successes"] += sum(o == Outcome.SUCCESS for o in outcomes)
        recent = (recent + outcomes)[-int(tc.success_window) :]
        recent_returns = (recent_returns + finished_returns(partial_return, data["next", "reward"].squeeze(-1), done))[
            -int(tc.success_window) :
        ]

        if counters["frames"] >= tc.warmup_frames:
            for _ in range(int(tc.updates_per_batch)):
                loss_l = _dqn_update(low_loss, low_opt, low_target, low_rb.sample(), tc.grad_clip)
                if hier and len(high_rb) >= tc.batch_size:
                    loss_h = _dqn_update(high_loss, high_opt, high_target, high_rb.sample(), tc.grad_clip)
                counters["updates"] += 1
            collector.update_policy_weights_()

        counters["wall_s"] = time.perf_counter() - start
        row = {
            "frames": counters["frames"],
            "wall_min": counters["wall_s"] / 60,
            "episodes": counters["episodes"],
            "train_success": sum(o == Outcome.SUCCESS for o in recent) / max(len(recent), 1),
            "train_collision": sum(o == Outcome.COLLISION for o in recent) / max(len(recent), 1),
            "train_return": sum(recent_returns) / len(recent_returns) if recent_returns else math.nan,
            "epsilon": eps,
            "lr": lr,
            "loss_low": loss_l,
            "loss_high": loss_h,
            "frames_per_s": counters["frames"] / max(counters["wall_s"], 1e-9),
        }
        if counters["frames"] >= next_val:
            row["val_success"] = validate()
            next_val += int(tc.val_interval_frames)
            if row["val_success"] >= counters["best_val_success"]:
                counters["best_val_success"] = row["val_success"]
                save(out / "best.pt")
            last = save(out / "last.pt")
            if tc.snapshots:
                snapshots = out / "snapshots"
                snapshots.mkdir(exist_ok=True)
                shutil.copyfile(last, snapshots / f"frames_{counters['frames']:09d}.pt")
        logger.log(row)
        bar.update(data.numel())
        bar.set_postfix(
            success=f"{row['train_success']:.2f}",
            eps=f"{eps:.2f}",
            loss=f"{loss_l:.3f}",
            fps=f"{row['frames_per_s']:.0f}",
            val=row.get("val_success", ""),
        )
        over_budget = tc.time_budget_min is not None and counters["wall_s"] >= 60 * tc.time_budget_min
        if counters["frames"] >= tc.total_frames or over_budget:
            break
    bar.close()
    collector.shutdown()
    final = save(out / "last.pt")
    logger.close()
    log.info(
        "%s: %d frames, %d episodes in %.1f min; checkpoint %s",
        name,
        counters["frames"],
        counters["episodes"],
        counters["wall_s"] / 60,
        final,
    )
    return final
