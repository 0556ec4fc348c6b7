"""A registered policy one step at a time, for a car: the T+1-frame human history and SG-HDRL's option
state kept here exactly as the env transforms keep them in simulation."""

from __future__ import annotations

from collections import deque

import numpy as np
import torch
from omegaconf import DictConfig
from tensordict import TensorDict

from sgnav.policies import get_policy
from sgnav.policies.attention import attention_reader
from sgnav.sim.config import crowdnav_config
from sgnav.sim.kinematics import action_velocities, subgoal_offsets

OBSERVABLE = (
    "robot_state", "human_states", "human_mask", "human_history", "human_history_mask", "option_step", "subgoal_prev",
    "subgoal_prev_pos",
)  # fmt: skip
"""What a car's policy can read: the fleet's state tells every car where every other is (masks all True)."""
"""What a car can hand its policy: its own and the humans' states, their history, SG-HDRL's option state."""


class PolicyStepper:
    """Feed one observation per policy step (``step``); get the robot's velocity (m/s, world frame).

    Args:
        policy_cfg: a ``policy`` config group (``conf/policy/*.yaml``).
        env_cfg: the ``env`` config group the policy was trained for (dt, v_pref, radii).
        checkpoint: the policy's checkpoint, None for policies without one.
    """

    def __init__(self, policy_cfg: DictConfig, env_cfg: DictConfig, checkpoint: str | None) -> None:
        self.entry = get_policy(policy_cfg.name)
        self.cfg = crowdnav_config(env_cfg)
        self.policy = self.entry.build(policy_cfg, self.cfg, checkpoint)
        unobservable = set(self.policy.in_keys) - set(OBSERVABLE)
        if unobservable:
            raise ValueError(
                f"policy {policy_cfg.name!r} reads {sorted(unobservable)}, which a car cannot observe "
                "(query_env asks the simulator for the humans' next states): set policy.lookahead.query_env=false"
            )
        history, period = policy_cfg.get("history"), policy_cfg.get("option_period")
        self.frames = 1 if history is None else int(history) + 1
        self.period = None if period is None else int(period)
        self.actions = action_velocities(self.cfg.robot_v_pref, self.cfg.speed_samples, self.cfg.rotation_samples)
        self.num_subgoals = subgoal_offsets().shape[0]
        self.read_attention = attention_reader(self.policy)
        self.reset()

    def reset(self) -> None:
        """Start a new episode: empty history, first step is a high-level decision."""
        self.history: deque[torch.Tensor] = deque(maxlen=self.frames)
        self.steps = 0
        self.subgoal_prev = torch.tensor([self.num_subgoals - 1])
        self.subgoal_prev_pos: torch.Tensor | None = None
        self.last: TensorDict | None = None

    @torch.no_grad()
    def step(self, robot_state: np.ndarray, human_states: np.ndarray) -> tuple[float, float]:
        """robot_state [8] (goal 2, v_pref, pos 2, vel 2, radius), human_states [N, 5] -> (vx, vy) (m/s)."""
        robot = torch.as_tensor(np.asarray(robot_state, dtype=np.float32)).reshape(1, 8)
        humans = torch.as_tensor(np.asarray(human_states, dtype=np.float32)).reshape(1, -1, 5)
        if not self.history:
            self.history.extend([humans] * self.frames)  # the first frame repeated, as CatFrames pads
        else:
            self.history.append(humans)
        history = torch.stack(list(self.history), dim=1)
        td = TensorDict(
            robot_state=robot,
            human_states=humans,
            human_mask=torch.ones(humans.shape[:2], dtype=torch.bool),
            human_history=history,
            human_history_mask=torch.ones(history.shape[:3], dtype=torch.bool),
            batch_size=[1],
        )
        if self.period is not None:
            if self.subgoal_prev_pos is None:
                self.subgoal_prev_pos = robot[:, 3:5].clone()
            td["option_step"] = torch.tensor([[self.steps % self.period]])
            td["subgoal_prev"] = self.subgoal_prev
            td["subgoal_prev_pos"] = self.subgoal_prev_pos
        td = self.policy(td)
        if self.period is not None:
            self.subgoal_prev, self.subgoal_prev_pos = td["subgoal"].clone(), td["subgoal_pos"].clone()
        self.steps += 1
        self.last = td
        action = td["action"]
        if self.entry.action_type == "discrete":
            vel = self.actions[action.long()].reshape(2)
        else:
            vel = action.reshape(2).double()
            speed = float(torch.linalg.vector_norm(vel))
            if speed > self.cfg.robot_v_pref:
                vel = vel * (self.cfg.robot_v_pref / speed)
        return float(vel[0]), float(vel[1])

    @property
    def subgoal(self) -> tuple[float, float] | None:
        """The subgoal held during the last step (m, world frame), for SG-HDRL."""
        if self.last is None or "subgoal_pos" not in self.last.keys():
            return None
        pos = self.last["subgoal_pos"].reshape(2)
        return float(pos[0]), float(pos[1])

    @torch.no_grad()
    def attention(self) -> list[float] | None:
        """The robot's attention over the humans [N] in the last step's observation (the rest of 1 is its
        attention to itself); None for policies without attention or before the first step."""
        if self.read_attention is None or self.last is None:
            return None
        return self.read_attention(self.last).reshape(-1).tolist()
