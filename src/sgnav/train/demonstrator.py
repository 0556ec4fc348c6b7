"""ORCA-robot demonstrations for the DQN agents: while it is active, the collector's actions are the ORCA
robot's velocity snapped to the nearest of the discrete actions, so the replay buffer holds episodes
that reach the goal (CrowdNav warm-starts its value networks on ORCA demonstrations the same way)."""

from __future__ import annotations

import torch
from tensordict import TensorDictBase
from tensordict.nn import TensorDictModuleBase
from torch import Tensor

from sgnav.policies.orca_robot import OrcaRobot
from sgnav.sim.config import CrowdNavConfig
from sgnav.sim.drive import track


def nearest_action(velocity: Tensor, actions: Tensor) -> Tensor:
    """Index [B] of the action in ``actions`` [A, 2] closest to each ``velocity`` [B, 2] (m/s; for a robot
    with a heading, its command, in the commands' own units)."""
    return torch.cdist(velocity.to(actions.dtype), actions).argmin(-1)


def margin_loss(action_value: Tensor, action: Tensor, margin: float) -> Tensor:
    """DQfD's large-margin loss (Hester et al., AAAI 2018, Eq. 2), mean over the batch:
    max_a [Q(s, a) + margin * (a != a_E)] - Q(s, a_E), for Q ``action_value`` [B, A] and the
    demonstrator's ``action`` a_E [B]. It is 0 once a_E leads every other action by ``margin``."""
    penalty = torch.full_like(action_value, margin).scatter(-1, action.unsqueeze(-1), 0.0)
    chosen = action_value.gather(-1, action.unsqueeze(-1)).squeeze(-1)
    return ((action_value + penalty).max(-1).values - chosen).mean()


class OrcaDemonstrator(TensorDictModuleBase):
    """Overwrites ``action`` with the ORCA robot's, snapped to ``actions``, while ``active`` is set, and
    writes ``demo`` [B] (True for those steps) so the learner can tell demonstrations apart.

    Placed after the exploring policy, so the other keys that policy writes (SG-HDRL's subgoal) stay as
    the policy chose them. ``active`` is a buffer, so it travels with the policy's state.
    """

    def __init__(self, env_cfg: CrowdNavConfig, safety_space: float, actions: Tensor) -> None:
        super().__init__()
        self.in_keys = ["robot_state", "human_states", "human_mask", "action"]
        self.out_keys = ["action", "demo"]
        self.orca, self.cfg = OrcaRobot(env_cfg, safety_space), env_cfg
        self.register_buffer("actions", actions.clone())
        self.register_buffer("active", torch.tensor(False))

    def forward(self, tensordict: TensorDictBase) -> TensorDictBase:
        action = tensordict["action"]
        if bool(self.active):
            robot_state = tensordict["robot_state"]
            velocity = self.orca(robot_state, tensordict["human_states"], tensordict["human_mask"])
            cfg = self.cfg
            if cfg.robot.has_heading:  # the ORCA velocity followed by the kinematics' heading controller
                velocity = track(cfg.robot, robot_state[..., 8], velocity, cfg.robot_v_pref, cfg.time_step)
            tensordict.set("action", nearest_action(velocity, self.actions).to(action.dtype).reshape(action.shape))
        tensordict.set("demo", self.active.expand(action.shape).clone())
        return tensordict
