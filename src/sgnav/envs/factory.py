"""Build a CrowdNavEnv (plus the transforms a policy needs) from the Hydra ``env`` config group."""

from __future__ import annotations

from typing import TYPE_CHECKING

import torch
from omegaconf import DictConfig
from torchrl.envs import Compose, EnvBase, Transform, TransformedEnv

from sgnav.envs.crowd_env import CrowdNavEnv
from sgnav.sim.config import CrowdNavConfig, OrcaConfig
from sgnav.sim.humans import ATTRIBUTES, DiversityConfig, TruncatedGaussian
from sgnav.sim.rewards import RewardConfig
from sgnav.sim.scenarios import ScenarioConfig

if TYPE_CHECKING:
    from sgnav.config.schema import EnvSchema


def crowdnav_config(env_cfg: DictConfig | EnvSchema) -> CrowdNavConfig:
    """The simulator configuration named by an ``env`` config group (``conf/env/*.yaml``, or its validated
    :class:`~sgnav.config.schema.EnvSchema`)."""
    radius = float(env_cfg.circle_radius)
    scene = ScenarioConfig(
        circle_radius=radius,
        square_width=float(env_cfg.square_width),
        human_radius=float(env_cfg.human_radius),
        human_v_pref=float(env_cfg.human_v_pref),
        robot_radius=float(env_cfg.robot_radius),
        # CrowdNav places the robot on the circle in every scenario.
        robot_start=(0.0, -radius),
        robot_goal=(0.0, radius),
        discomfort_dist=float(env_cfg.discomfort_dist),
    )
    reward = RewardConfig(
        success_reward=float(env_cfg.reward.success),
        collision_penalty=float(env_cfg.reward.collision),
        discomfort_dist=float(env_cfg.discomfort_dist),
        discomfort_penalty_factor=float(env_cfg.reward.discomfort_factor),
    )
    orca = OrcaConfig(
        neighbor_dist=float(env_cfg.orca.neighbor_dist),
        max_neighbors=int(env_cfg.orca.max_neighbors),
        time_horizon=float(env_cfg.orca.time_horizon),
        radius_margin=float(env_cfg.orca.radius_margin),
    )
    div = env_cfg.diversity
    diversity = DiversityConfig(
        mode=str(div.mode),
        **{
            name: TruncatedGaussian(*(float(getattr(getattr(div, name), k)) for k in ("mean", "std", "low", "high")))
            for name in ATTRIBUTES
        },
    )
    return CrowdNavConfig(
        time_step=float(env_cfg.time_step),
        time_limit=float(env_cfg.time_limit),
        robot_v_pref=float(env_cfg.robot_v_pref),
        scene=scene,
        reward=reward,
        orca=orca,
        diversity=diversity,
    )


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
