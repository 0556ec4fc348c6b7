"""Training of LM-SARL and SARL as CrowdNav does: imitation pretraining, then TD learning of V(s).

The robot acts by one-step lookahead on the value network being trained (epsilon-greedy over the 81
actions); transitions (s, r, s') go to a replay buffer that starts with the demonstrations; each
update regresses V(s) on r + gamma_bar * V_target(s') (0 after success or collision) with SGD and
momentum, and the target network is a copy refreshed every ``target_update_frames``. Read top to bottom.
"""

from __future__ import annotations

import copy
import logging
import math
import time
from pathlib import Path

import torch
from omegaconf import DictConfig
from torch import nn
from torchrl.data import LazyTensorStorage, TensorDictReplayBuffer

from sgnav.checkpoint import load_checkpoint, restore_rng, rng_state, save_checkpoint, seed_all
from sgnav.config import validate_as
from sgnav.envs.factory import base_env, make_env
from sgnav.policies.lm_sarl import VALUE_POLICIES, build_value, env_transforms, lookahead_policy
from sgnav.sim.config import crowdnav_config
from sgnav.train.collectors import make_collector, next_train_seed
from sgnav.train.imitation import imitation_stage
from sgnav.train.logger import RunLogger
from sgnav.train.loop import TRAIN_SEED_OFFSET, linear_schedule
from sgnav.train.tracker import TrainingTracker, validation_metrics, validation_threads

log = logging.getLogger("sgnav.train")

TRANSITION_KEYS = [
    "robot_state",
    "human_states",
    "human_mask",
    *(("next", k) for k in ("robot_state", "human_states", "human_mask", "reward", "terminated")),
]


def td_update(
    value: nn.Module, target: nn.Module, opt: torch.optim.Optimizer, batch, discount: float, grad_clip: float
) -> float:
    """One MSE step of V(s) towards r + discount * V_target(s') * (1 - terminated); returns the loss."""
    nxt = batch["next"]
    with torch.no_grad():
        v_next = target(nxt["robot_state"], nxt["human_states"], nxt["human_mask"])
        y = nxt["reward"] + discount * v_next * (~nxt["terminated"])
    loss = nn.functional.mse_loss(value(batch["robot_state"], batch["human_states"], batch["human_mask"]), y)
    opt.zero_grad()
    loss.backward()
    nn.utils.clip_grad_norm_(value.parameters(), grad_clip)
    opt.step()
    return loss.item()


def train_value(cfg: DictConfig) -> Path:
    """Train ``cfg.policy`` (lm_sarl or sarl); returns the final checkpoint path. An invalid ``cfg`` raises
    :class:`~sgnav.config.ConfigError` before any work."""
    validate_as(cfg, "train")
    name = cfg.policy.name
    if name not in VALUE_POLICIES:
        raise ValueError(f"train_value trains {', '.join(VALUE_POLICIES)}; got policy={name!r}")
    tc, vc, la = cfg.train, cfg.train.value, cfg.policy.lookahead
    seed_all(int(cfg.seed), tc.threads)
    out = Path(tc.out)
    total_frames = int(vc.total_frames)
    dt, v_pref = float(cfg.env.time_step), float(cfg.env.robot_v_pref)
    discount = float(la.gamma) ** (dt * v_pref)

    value = build_value(cfg.policy, crowdnav_config(cfg.env).robot.has_heading)
    target = copy.deepcopy(value).requires_grad_(False)
    opt = torch.optim.SGD(value.parameters(), lr=float(vc.lr), momentum=float(vc.momentum))
    rb = TensorDictReplayBuffer(storage=LazyTensorStorage(int(tc.buffer_size)), batch_size=int(tc.batch_size))
    counters = {
        "frames": 0,
        "episodes": 0,
        "successes": 0,
        "updates": 0,
        "wall_s": 0.0,
        "imitation_states": 0,
        "imitation_s": 0.0,
        "next_train_seed": TRAIN_SEED_OFFSET,
        "best_val_success": -1.0,
        "best_frames": -1,  # frames of the checkpoint in best.pt
        "last_target_frames": 0,
    }
    if tc.resume is not None:
        ckpt = load_checkpoint(tc.resume, expected_policy=name)
        ckpt.load_nets({"value": value, "target": target})
        st = ckpt.state
        opt.load_state_dict(st["opt"])
        counters.update(st["counters"])
        restore_rng(st["rng"])
        buffers = Path(tc.resume).with_suffix(".buffers")
        if buffers.is_dir():
            rb.loads(buffers / "transitions")
        log.info("resumed %s at %d frames from %s", name, counters["frames"], tc.resume)
    logger = RunLogger(out, cfg, counters["frames"] if tc.resume is not None else None)
    if tc.resume is None:
        # Imitation on the first training scenarios; RL continues with the scenarios after them.
        start = time.perf_counter()
        demos, il_losses = imitation_stage(value, cfg, counters["next_train_seed"])
        target.load_state_dict(value.state_dict())
        rb.extend(demos.select(*TRANSITION_KEYS))
        counters["imitation_states"] = demos.shape[0]
        counters["next_train_seed"] += int(tc.imitation.episodes)
        counters["wall_s"] = counters["imitation_s"] = time.perf_counter() - start
        for epoch, loss in enumerate(il_losses):
            logger.log(
                {"frames": 0, "wall_min": counters["wall_s"] / 60, "imitation_epoch": epoch + 1, "loss_imitation": loss}
            )

    val_env = make_env(cfg.env, int(vc.val_episodes), 0, transforms=env_transforms(cfg.policy))
    sim_cfg = base_env(val_env).cfg
    explore, egreedy = lookahead_policy(value, cfg.policy, sim_cfg, explore=True)
    greedy, _ = lookahead_policy(value, cfg.policy, sim_cfg)
    collector, env = make_collector(
        tc.collector,
        cfg,
        env_transforms,
        counters["next_train_seed"],
        explore,
        worker_seed=int(cfg.seed) + counters["next_train_seed"],
    )

    def epsilon(frames: int) -> float:
        return linear_schedule(tc.eps_start, tc.eps_end, float(vc.eps_fraction) * total_frames, frames)

    def save(path: Path) -> Path:
        state = {
            "nets": {"value": value.state_dict(), "target": target.state_dict()},
            "opt": opt.state_dict(),
            "counters": dict(counters),
            "rng": rng_state(),
        }
        if tc.save_buffers:
            buffers = path.with_suffix(".buffers")
            buffers.mkdir(parents=True, exist_ok=True)
            rb.dumps(buffers / "transitions")
        return save_checkpoint(path, name, cfg, state)

    def validate() -> tuple[float, float]:
        return validation_metrics(val_env, greedy, int(vc.val_episodes), validation_threads(tc))

    tracker = TrainingTracker(
        name, counters, tc, total_frames, int(vc.val_interval_frames), out, logger, validate, save
    )
    loss = math.nan
    for data in collector:
        tracker.record(data)
        counters["next_train_seed"] = next_train_seed(env, data)
        eps = epsilon(counters["frames"])
        egreedy.eps.fill_(eps)
        batch = data.select(*TRANSITION_KEYS).reshape(-1)
        batch.set(("next", "reward"), batch["next", "reward"] * float(la.reward_scale))
        rb.extend(batch)

        for _ in range(int(vc.updates_per_batch)):
            loss = td_update(value, target, opt, rb.sample(), discount, float(tc.grad_clip))
            counters["updates"] += 1
        if counters["frames"] - counters["last_target_frames"] >= int(vc.target_update_frames):
            target.load_state_dict(value.state_dict())
            counters["last_target_frames"] = counters["frames"]
        # No weight push: the collector reads the value network in place (see loop.py).

        if tracker.finish_batch(data.numel(), eps, float(vc.lr), loss):
            break
    tracker.close()
    collector.shutdown()
    final = save(out / "last.pt")
    logger.close()
    log.info(
        "%s: %d imitation states, %d frames, %d episodes in %.1f min; checkpoint %s",
        name,
        counters["imitation_states"],
        counters["frames"],
        counters["episodes"],
        counters["wall_s"] / 60,
        final,
    )
    return final
