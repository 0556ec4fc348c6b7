"""TorchRL environments: the batched crowd simulator, its transforms and the gymnasium wrapper."""

from __future__ import annotations

from sgnav.envs.crowd_env import CrowdNavEnv
from sgnav.envs.gym import register_gym_env
from sgnav.envs.transforms import human_history
from sgnav.sim.config import CrowdNavConfig, OrcaConfig

register_gym_env()

__all__ = ["CrowdNavConfig", "CrowdNavEnv", "OrcaConfig", "human_history", "register_gym_env"]
