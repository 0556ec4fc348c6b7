"""Gymnasium wrapper of one CrowdNavEnv episode stream, registered as ``sgnav/CrowdNav-v0``."""

from __future__ import annotations

from typing import Any

import gymnasium
import numpy as np
import torch
from gymnasium import spaces

from sgnav.envs.crowd_env import CrowdNavEnv
from sgnav.sim.rewards import Outcome

ENV_ID = "sgnav/CrowdNav-v0"


class CrowdNavGymEnv(gymnasium.Env):
    """Single-environment gymnasium view of :class:`CrowdNavEnv` (81 discrete actions).

    ``reset(seed=s)`` starts scenario seed s (CrowdNav's test case k is s = 1000 + k); later resets
    without a seed continue with s + 1, s + 2, ... Observations are a dict of float32 arrays
    ``robot_state`` (8,) and ``human_states`` (N, 5); ``info`` carries ``outcome`` and ``d_min``.
    """

    metadata: dict[str, Any] = {"render_modes": []}

    def __init__(self, num_humans: int = 5, scenario: str = "circle_crossing", robot_visible: bool = False) -> None:
        self._env = CrowdNavEnv(1, num_humans, scenario, robot_visible, seed=0)
        self._td = None
        self.action_space = spaces.Discrete(self._env.actions.shape[0])
        self.observation_space = spaces.Dict(
            robot_state=spaces.Box(-np.inf, np.inf, (8,), np.float32),
            human_states=spaces.Box(-np.inf, np.inf, (num_humans, 5), np.float32),
        )

    def _obs(self, td) -> dict[str, np.ndarray]:
        return {k: td[k][0].numpy().astype(np.float32) for k in ("robot_state", "human_states")}

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        if seed is not None:
            self._env.set_seed(seed)
        self._td = self._env.reset()
        return self._obs(self._td), {"scenario_seed": int(self._td["scenario_seed"][0])}

    def step(self, action):
        if self._td is None:
            raise RuntimeError("call reset() before step()")
        if not self.action_space.contains(action):
            raise ValueError(f"action must be an int in [0, {self.action_space.n}), got {action!r}")
        td = self._td.clone()
        td["action"] = torch.tensor([int(action)])
        nxt = self._env.step(td)["next"]
        self._td = nxt
        info = {
            "outcome": Outcome(int(nxt["outcome"][0, 0])).name.lower(),
            "d_min": float(nxt["d_min"][0, 0]),
            "scenario_seed": int(nxt["scenario_seed"][0]),
        }
        return (
            self._obs(nxt),
            float(nxt["reward"][0, 0]),
            bool(nxt["terminated"][0, 0]),
            bool(nxt["truncated"][0, 0]),
            info,
        )


def register_gym_env() -> None:
    """Register ``sgnav/CrowdNav-v0`` with gymnasium (idempotent)."""
    if ENV_ID not in gymnasium.registry:
        gymnasium.register(id=ENV_ID, entry_point="sgnav.envs.gym:CrowdNavGymEnv")
