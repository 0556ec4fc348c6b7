"""Episode outcomes and the extrinsic reward (paper Eq. 8, CrowdNav's rule scaled)."""

from __future__ import annotations

from dataclasses import dataclass
from enum import IntEnum

import torch
from torch import Tensor


class Outcome(IntEnum):
    """Per-step outcome code, as stored in the ``outcome`` key."""

    RUNNING = 0
    SUCCESS = 1
    COLLISION = 2
    TIMEOUT = 3


@dataclass(frozen=True)
class RewardConfig:
    """Reward constants. Paper Eq. 8 defaults; CrowdNav uses the same divided by 10."""

    success_reward: float = 10.0
    collision_penalty: float = -2.5
    discomfort_dist: float = 0.2
    discomfort_penalty_factor: float = 5.0


def outcome_and_reward(
    timeout: Tensor, collision: Tensor, reached: Tensor, d_min: Tensor, dt: float, cfg: RewardConfig
) -> tuple[Tensor, Tensor]:
    """Outcome codes and rewards [...] in CrowdNav's check order: timeout, collision, goal, discomfort.

    A time-out step earns 0 even if it also collides or reaches the goal; a discomfort step
    (surface distance ``d_min`` (m) below ``discomfort_dist``) earns (d_min - d) * factor * dt.
    """
    outcome = torch.full_like(timeout, Outcome.RUNNING, dtype=torch.long)
    outcome = torch.where(reached, Outcome.SUCCESS, outcome)
    outcome = torch.where(collision, Outcome.COLLISION, outcome)
    outcome = torch.where(timeout, Outcome.TIMEOUT, outcome)
    danger = (outcome == Outcome.RUNNING) & (d_min < cfg.discomfort_dist)
    reward = torch.where(danger, (d_min - cfg.discomfort_dist) * cfg.discomfort_penalty_factor * dt, 0.0)
    reward = torch.where(outcome == Outcome.SUCCESS, cfg.success_reward, reward)
    reward = torch.where(outcome == Outcome.COLLISION, cfg.collision_penalty, reward)
    return outcome, reward.to(d_min.dtype)
