"""The two-timescale DQN training loop of SG-HDRL (and of SG-HDRL-L, its low level alone).

One ``Collector`` pass over a batched CrowdNavEnv feeds both levels: every step goes to the low-level
buffer with R_L = R_E + alpha * R_I and the subgoal held on both sides of the transition; every
decision goes, once its option has ended, to the high-level buffer as one SMDP transition
(``OptionTransitions``). Each level has its own DQN loss and discount (gamma_l per step, gamma_h per
decision), target network, optimiser and epsilon schedule. Read top to bottom, as CleanRL's dqn.py.

With ``train.parallel_levels`` the two levels' gradient steps run at once, the high level's in a second
thread (torch releases the GIL in its kernels, the backward pass and the optimiser): both batches are
drawn first, in the serial loop's order, and the updates share nothing and draw no random numbers, so
the run is the same bit for bit.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import torch
from omegaconf import DictConfig
from tensordict import TensorDictBase
from tensordict.nn import TensorDictSequential
from torchrl.data import LazyTensorStorage, TensorDictReplayBuffer

from sgnav.checkpoint import load_checkpoint, restore_rng, rng_state, save_checkpoint, seed_all
from sgnav.config import validate_as
from sgnav.envs.factory import make_env
from sgnav.policies.sg_hdrl import OBS_KEYS, build_modules, env_transforms, hierarchical
from sgnav.sim.config import crowdnav_config
from sgnav.train.collectors import make_collector, next_train_seed
from sgnav.train.demonstrator import OrcaDemonstrator, margin_loss
from sgnav.train.dqn import DQNLoss, PolyakUpdate, from_torchrl_state
from sgnav.train.logger import RunLogger
from sgnav.train.mixed_replay import MixedReplay
from sgnav.train.option_buffer import OptionTransitions
from sgnav.train.tracker import TrainingTracker, validation_metrics, validation_threads

log = logging.getLogger("sgnav.train")

POLICIES = ("sg_hdrl", "sg_hdrl_l")
TRAIN_SEED_OFFSET = 2000


def linear_schedule(start: float, end: float, duration: float, t: float) -> float:
    """Linear from ``start`` to ``end`` over ``duration``, then ``end`` (CleanRL's schedule)."""
    if duration <= 0:
        return end
    return start + min(t / duration, 1.0) * (end - start)


def _make_loss(value_net, gamma: float, tau: float, double_dqn: bool, **keys) -> tuple[DQNLoss, PolyakUpdate]:
    loss = DQNLoss(value_net, gamma, double_dqn, **keys)
    return loss, PolyakUpdate(loss, tau)


def _dqn_update(
    loss: DQNLoss,
    opt: torch.optim.Optimizer,
    target: PolyakUpdate,
    batch: TensorDictBase,
    grad_clip: float,
    extra: Callable[[TensorDictBase, torch.Tensor], torch.Tensor] | None = None,
) -> float:
    """One gradient step on a sampled batch (the DQN loss, plus ``extra(batch, q)`` when given, ``q`` the
    loss's online Q-values of the batch), then the soft target update; returns the loss value."""
    out = loss(batch)
    value = out["loss"]
    if extra is not None:
        value = value + extra(batch, out["action_value"])
    opt.zero_grad()
    value.backward()
    torch.nn.utils.clip_grad_norm_(loss.value_network.parameters(), grad_clip)
    opt.step()
    target.step()
    return value.item()


def demo_margin_term(weight: float, margin: float) -> Callable[[TensorDictBase, torch.Tensor], torch.Tensor]:
    """``weight`` x DQfD's large-margin loss on a batch's demonstration rows (``demo``; 0 without any), from
    the online Q-values ``q`` [B, A] of the batch, so the demonstrator's action leads the actions it never
    took."""

    def term(batch: TensorDictBase, q: torch.Tensor) -> torch.Tensor:
        demo = batch["demo"].reshape(-1)
        if not demo.any():
            return torch.zeros(())
        return weight * margin_loss(q[demo], batch["action"][demo], margin)

    return term


def goal_shaping(robot_state: torch.Tensor, next_robot_state: torch.Tensor, terminated: torch.Tensor, gamma: float,
                 weight: float) -> torch.Tensor:  # fmt: skip
    """Potential-based shaping (Ng et al., ICML 1999) with Phi(s) = -weight * |goal - p| (per m):
    F = gamma * Phi(s') - Phi(s) [B, 1], Phi(s') = 0 after a terminal step, so the optimal policy of
    R_E + F is R_E's. ``robot_state`` and ``next_robot_state`` are [B, 8] (goal 0:2, position 3:5)."""

    def phi(state: torch.Tensor) -> torch.Tensor:
        return -weight * torch.linalg.vector_norm(state[..., 0:2] - state[..., 3:5], dim=-1, keepdim=True)

    return gamma * torch.where(terminated, 0.0, phi(next_robot_state)) - phi(robot_state)


def low_level_batch(data: TensorDictBase, hier: bool, alpha: float, shaping: float, gamma: float) -> TensorDictBase:
    """Low-level transitions [B*T] whose reward ``low_reward`` is R_E + alpha * R_I for SG-HDRL (the
    subgoal held across the step, h-DQN), and R_E plus ``goal_shaping`` (weight ``shaping``, 0: none) for
    the flat agent."""
    nxt = (*OBS_KEYS, "reward", "done", "terminated", "truncated")
    keys = [*OBS_KEYS, "action", "demo", *(("next", k) for k in nxt)]
    if hier:
        keys += ["subgoal_offset", "subgoal_pos", ("next", "intrinsic_reward")]
    low = data.select(*keys)
    if hier:
        low.set(("next", "subgoal_offset"), low["subgoal_pos"] - low["next", "robot_state"][..., 3:5])
        low.set(("next", "low_reward"), low["next", "reward"] + alpha * low["next", "intrinsic_reward"])
        low = low.exclude("subgoal_pos", ("next", "intrinsic_reward"))
    else:
        nrs, term = low["next", "robot_state"], low["next", "terminated"]
        bonus = goal_shaping(low["robot_state"], nrs, term, gamma, shaping) if shaping else 0.0
        low.set(("next", "low_reward"), low["next", "reward"] + bonus)
    return low.reshape(-1)


def train(cfg: DictConfig) -> Path:
    """Train ``cfg.policy`` (sg_hdrl or sg_hdrl_l) as configured; returns the final checkpoint path.
    An invalid ``cfg`` raises :class:`~sgnav.config.ConfigError` before any work."""
    validate_as(cfg, "train")
    name = cfg.policy.name
    if name not in POLICIES:
        raise ValueError(f"sgnav.train trains {', '.join(POLICIES)}; got policy={name!r}")
    tc = cfg.train
    seed_all(int(cfg.seed), tc.threads)
    hier = hierarchical(cfg.policy)
    out = Path(tc.out)

    # Networks, losses, optimisers.
    modules = build_modules(cfg.policy, heading=crowdnav_config(cfg.env).robot.has_heading)
    low_loss, low_target = _make_loss(modules.low_value, tc.gamma_l, tc.tau, tc.double_dqn, reward="low_reward")
    low_opt = torch.optim.Adam(low_loss.value_network.parameters(), lr=tc.lr, foreach=True)
    # Warm start: the first demo_frames are driven by the ORCA robot (CrowdNav's demonstrator, with its
    # safety space), kept for the whole run in their own buffer (DQfD).
    demo_frames = int(cfg.policy.demo_frames or 0)
    low_rb = MixedReplay(int(tc.buffer_size), demo_frames, int(tc.batch_size), float(tc.demo_ratio))
    if hier:
        high_loss, high_target = _make_loss(
            modules.high_value,
            tc.gamma_h,
            tc.tau,
            tc.double_dqn,
            action="subgoal",
            action_value="subgoal_value",
        )
        high_opt = torch.optim.Adam(high_loss.value_network.parameters(), lr=tc.lr, foreach=True)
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
        "best_frames": -1,  # frames of the checkpoint in best.pt
    }
    if tc.resume is not None:
        ckpt = load_checkpoint(tc.resume, expected_policy=name)
        ckpt.load_nets(modules.nets())
        st = ckpt.state
        low_loss.load_state_dict(from_torchrl_state(st["low_loss"]))
        low_opt.load_state_dict(st["low_opt"])
        if hier:
            high_loss.load_state_dict(from_torchrl_state(st["high_loss"]))
            high_opt.load_state_dict(st["high_opt"])
            options.load_state_dict(st["options"])
        counters.update(st["counters"])
        restore_rng(st["rng"])
        buffers = Path(tc.resume).with_suffix(".buffers")
        if buffers.is_dir():
            low_rb.loads(buffers / "low")
            if hier:
                high_rb.loads(buffers / "high")
        kept = Path(tc.resume).parent / "demos"
        if demo_frames and not low_rb.num_demos and kept.is_dir():
            low_rb.load_demos(kept)
        if demo_frames and not low_rb.num_demos and counters["frames"] >= demo_frames:
            log.warning("resumed past the demonstrations without %s: none are replayed", kept)
        log.info("resumed %s at %d frames from %s", name, counters["frames"], tc.resume)

    # Training episodes are scenario seeds 2000 + i (CrowdNav's train offset), in order; a resumed run
    # starts after the last episode begun before the checkpoint. Validation: seeds 0 .. val_episodes - 1.
    val_env = make_env(cfg.env, int(tc.val_episodes), 0, transforms=env_transforms(cfg.policy))
    shaping = float(cfg.policy.goal_shaping or 0.0)
    demo = OrcaDemonstrator(val_env.base_env.cfg, float(tc.imitation.safety_space), val_env.base_env.actions)
    demo.active.fill_(counters["frames"] < demo_frames)
    margin = demo_margin_term(float(tc.demo_weight), float(tc.demo_margin)) if demo_frames else None
    collector, env = make_collector(
        tc.collector,
        cfg,
        env_transforms,
        counters["next_train_seed"],
        TensorDictSequential(modules.policy(explore=True), demo),
        worker_seed=int(cfg.seed) + counters["next_train_seed"],
    )
    greedy = modules.policy(explore=False)
    logger = RunLogger(out, cfg, counters["frames"] if tc.resume is not None else None)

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
        state = {
            "nets": {k: v.state_dict() for k, v in modules.nets().items()},
            "low_loss": low_loss.state_dict(),
            "low_opt": low_opt.state_dict(),
            "counters": dict(counters),
            "rng": rng_state(),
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

    def validate() -> tuple[float, float]:
        return validation_metrics(val_env, greedy, int(tc.val_episodes), validation_threads(tc))

    tracker = TrainingTracker(
        name, counters, tc, int(tc.total_frames), int(tc.val_interval_frames), out, logger, validate, save
    )
    loss_l = loss_h = math.nan
    levels = ThreadPoolExecutor(1, thread_name_prefix="high-level") if hier and tc.parallel_levels else None
    for data in collector:
        tracker.record(data)
        counters["next_train_seed"] = next_train_seed(env, data)
        demo.active.fill_(counters["frames"] < demo_frames)
        eps = epsilon(counters["frames"])
        lr = set_lr(counters["frames"])
        modules.low_greedy.eps.fill_(eps)
        low_rb.extend(low_level_batch(data, hier, float(tc.alpha), shaping, float(tc.gamma_l)))
        if hier:
            modules.high_greedy.eps.fill_(eps)
            decisions = options(data)
            counters["decisions"] += decisions.shape[0]
            if decisions.shape[0]:
                high_rb.extend(decisions)

        updates = int(tc.updates_per_batch)
        if counters["frames"] - data.numel() < demo_frames <= counters["frames"]:
            # The buffer holds the demonstrations alone: pre-train on them once (DQfD's pre-training phase),
            # and keep them beside the run, so a resumed run replays them too.
            low_rb.dump_demos(out / "demos")
            updates += int(tc.demo_updates)
            log.info("pre-training on %d demonstration frames: %d updates", counters["frames"], updates)
        if counters["frames"] >= tc.warmup_frames:
            for _ in range(updates):
                low_batch = low_rb.sample()
                high_args = None
                if hier and len(high_rb) >= tc.batch_size:
                    high_args = (high_loss, high_opt, high_target, high_rb.sample(), tc.grad_clip)
                parallel = levels is not None and high_args is not None
                pending = levels.submit(_dqn_update, *high_args) if parallel else None
                loss_l = _dqn_update(low_loss, low_opt, low_target, low_batch, tc.grad_clip, margin)
                if pending is not None:
                    loss_h = pending.result()
                elif high_args is not None:
                    loss_h = _dqn_update(*high_args)
                counters["updates"] += 1
            # No weight push: the collector acts with these modules (sync) or reads them from shared
            # memory (async); update_policy_weights_ would only copy them again, every batch.

        if tracker.finish_batch(data.numel(), eps, lr, loss_l, loss_h):
            break
    tracker.close()
    collector.shutdown()
    if levels is not None:
        levels.shutdown()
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
