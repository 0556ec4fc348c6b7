"""Gymnasium view of one CrowdSim episode stream, registered as ``sgnav/CrowdNav-v0``."""

from __future__ import annotations

from typing import Any

import gymnasium
import numpy as np
import torch
from gymnasium import spaces

from sgnav.sim.config import CrowdNavConfig
from sgnav.sim.crowd_sim import CrowdSim
from sgnav.sim.rewards import Outcome

ENV_ID = "sgnav/CrowdNav-v0"


class CrowdNavGymEnv(gymnasium.Env):
    """Single-environment gymnasium env over :class:`sgnav.sim.crowd_sim.CrowdSim` (81 discrete actions).

    The same simulator, seeds and action set as ``CrowdNavEnv(1, ...)``, stepped without TorchRL's
    machinery (one episode at a time has no batch to amortise it over).
    ``reset(seed=s)`` starts scenario seed s (CrowdNav's test case k is s = 1000 + k); later resets
    without a seed continue with s + 1, s + 2, ... (from 0 if no seed was ever given). Observations are a
    dict of float32 arrays ``robot_state`` (8,) ((9,) with a unicycle's or a differential drive's heading)
    and ``human_states`` (N, 5) as the sensor sees them, ``human_mask`` (N,) int8 (1: seen), and with a LiDAR
    ``lidar`` (beams,) (m, ``sgnav.sim.lidar``); the actions
    index the kinematics' 81 commands; ``info`` carries ``outcome``, ``d_min`` (m), ``collision_obstacle``
    and ``scenario_seed``.
    """

    metadata: dict[str, Any] = {"render_modes": []}

    def __init__(
        self,
        num_humans: int = 5,
        scenario: str = "circle_crossing",
        robot_visible: bool = False,
        config: CrowdNavConfig | None = None,
    ) -> None:
        self._sim = CrowdSim(1, num_humans, scenario, robot_visible, config)
        self._rows = torch.zeros(1, dtype=torch.long)
        self._next_seed, self._scenario_seed = 0, None
        self.action_space = spaces.Discrete(self._sim.actions.shape[0])
        self.observation_space = spaces.Dict(
            robot_state=spaces.Box(-np.inf, np.inf, (9 if self._sim.drive.has_heading else 8,), np.float32),
            human_states=spaces.Box(-np.inf, np.inf, (num_humans, 5), np.float32),
            human_mask=spaces.MultiBinary(num_humans),
        )
        lidar = self._sim.sensor.lidar
        if lidar.beams:
            self.observation_space["lidar"] = spaces.Box(0.0, lidar.range, (lidar.beams,), np.float32)

    def _obs(
        self, robot_state: torch.Tensor, human_states: torch.Tensor, human_mask: torch.Tensor
    ) -> dict[str, np.ndarray]:
        mask = human_mask[0].numpy().astype(np.int8)
        obs = {"robot_state": robot_state[0].numpy(), "human_states": human_states[0].numpy(), "human_mask": mask}
        if self._sim.sensor.lidar.beams:
            obs["lidar"] = self._sim.scan()[0].numpy().astype(np.float32)
        return obs

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        if seed is not None:
            if seed < 0:
                raise ValueError(f"seed must be >= 0, got {seed}")
            self._next_seed = int(seed)
        self._scenario_seed = self._next_seed
        self._next_seed += 1
        self._sim.reset_rows(self._rows, np.array([self._scenario_seed], dtype=np.int64))
        return self._obs(*self._sim.observation(torch.float32)), {"scenario_seed": self._scenario_seed}

    def step(self, action):
        if self._scenario_seed is None:
            raise RuntimeError("call reset() before step()")
        if not self.action_space.contains(action):
            raise ValueError(f"action must be an int in [0, {self.action_space.n}), got {action!r}")
        a = int(action)
        res = self._sim.step(self._sim.actions[a : a + 1], torch.float32)
        # numpy reads: indexing a tensor element costs more than the simulator step here.
        outcome = Outcome(int(res.outcome.numpy()[0, 0]))
        d_min, reward = float(res.d_min.numpy()[0, 0]), float(res.reward.numpy()[0, 0])
        info = {"outcome": outcome.name.lower(), "d_min": d_min, "scenario_seed": self._scenario_seed,
                "collision_obstacle": bool(res.collision_obstacle.numpy()[0, 0])}  # fmt: skip
        terminated = outcome in (Outcome.SUCCESS, Outcome.COLLISION)
        return (
            self._obs(res.robot_state, res.human_states, res.human_mask),
            reward,
            terminated,
            outcome == Outcome.TIMEOUT,
            info,
        )


def register_gym_env() -> None:
    """Register ``sgnav/CrowdNav-v0`` with gymnasium (idempotent)."""
    if ENV_ID not in gymnasium.registry:
        gymnasium.register(id=ENV_ID, entry_point="sgnav.envs.gym:CrowdNavGymEnv")
