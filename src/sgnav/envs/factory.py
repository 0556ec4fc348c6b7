"""Build a CrowdNavEnv (plus the transforms a policy needs) from the Hydra ``env`` config group."""

from __future__ import annotations

import torch
from omegaconf import DictConfig
from torchrl.envs import Compose, EnvBase, Transform, TransformedEnv

from sgnav.envs.crowd_env import CrowdNavEnv
from sgnav.sim.config import crowdnav_config


def make_env(
    env_cfg: DictConfig,
    num_envs: int,
    seed: int,
    *,
    action_type: str = "discrete",
    transforms: list[Transform] | None = None,
    device: str | torch.device = "cpu",
) -> EnvBase:
    """A CrowdNavEnv for ``env_cfg``, wrapped in ``transforms`` (e.g. a policy's history and subgoal clock)."""
    env = CrowdNavEnv(
        num_envs,
        env_cfg.num_humans,
        env_cfg.scenario,
        bool(env_cfg.robot_visible),
        seed,
        device,
        action_type=action_type,
        config=crowdnav_config(env_cfg),
    )
    if not transforms:
        return env
    return TransformedEnv(env, Compose(*transforms))


def base_env(env: EnvBase) -> CrowdNavEnv:
    """The CrowdNavEnv under ``make_env``'s optional transforms."""
    return getattr(env, "base_env", env)
