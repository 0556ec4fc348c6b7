"""Non-learned robot policies: ORCA (CrowdNav's ``orca`` robot) and straight-line (``linear``)."""

from __future__ import annotations

import torch
from omegaconf import DictConfig
from tensordict.nn import TensorDictModule
from torch import Tensor, nn

from sgnav.policies.registry import register_policy
from sgnav.sim.config import CrowdNavConfig
from sgnav.sim.kinematics import preferred_velocity
from sgnav.sim.obstacles import ObstacleSet
from sgnav.sim.orca import orca_velocities


class OrcaRobot(nn.Module):
    """The robot runs ORCA among the humans it observes, assuming they reciprocate.

    As in CrowdNav, the robot's own RVO2 simulator holds the robot (radius + margin + safety_space,
    speed limit v_pref, preferred velocity towards the goal) and every human (radius + margin +
    safety_space); only the robot's new velocity is used. With an invisible robot the humans do not
    reciprocate, which is why CrowdNav measures 57% collisions for it. The scene's static obstacles are
    on the robot's map: its ORCA avoids them as RVO2 does (``env.orca.time_horizon_obst``).
    """

    def __init__(self, env_cfg: CrowdNavConfig, safety_space: float = 0.0) -> None:
        super().__init__()
        if safety_space < 0:
            raise ValueError(f"safety_space must be >= 0 m, got {safety_space}")
        self.env_cfg, self.safety_space = env_cfg, float(safety_space)
        self.obstacles = ObstacleSet(env_cfg.scene.obstacles) if env_cfg.scene.obstacles else None

    def forward(self, robot_state: Tensor, human_states: Tensor, human_mask: Tensor | None = None) -> Tensor:
        """robot_state [B, 8] (or [B, 9]), human_states [B, N, 5], human_mask [B, N] (bool: the humans seen,
        the only ones it avoids; None: all) -> velocity [B, 2] (m/s)."""
        orca, margin = self.env_cfg.orca, self.env_cfg.orca.radius_margin + self.safety_space
        goal, v_pref, pos, vel, radius = robot_state[..., :8].split([2, 1, 2, 2, 1], dim=-1)
        n = human_states.shape[-2]
        all_pos = torch.cat((pos.unsqueeze(-2), human_states[..., 0:2]), -2)
        all_vel = torch.cat((vel.unsqueeze(-2), human_states[..., 2:4]), -2)
        all_radius = torch.cat((radius, human_states[..., 4]), -1) + margin
        pref = torch.cat((preferred_velocity(pos, goal).unsqueeze(-2), all_pos.new_zeros(*pos.shape[:-1], n, 2)), -2)
        speed = torch.cat((v_pref, v_pref.new_ones(*v_pref.shape[:-1], n)), -1)
        # Only the robot's row is needed: the humans' rows see nobody and cost a trivial solve.
        sees = torch.zeros(*pos.shape[:-1], n + 1, n + 1, dtype=torch.bool, device=pos.device)
        sees[..., 0, 1:] = True if human_mask is None else human_mask
        new_vel = orca_velocities(
            all_pos,
            all_vel,
            all_radius,
            pref,
            speed,
            time_step=self.env_cfg.time_step,
            time_horizon=orca.time_horizon,
            neighbor_dist=orca.neighbor_dist,
            max_neighbors=orca.max_neighbors,
            sees=sees,
            obstacles=self.obstacles,
            time_horizon_obst=orca.time_horizon_obst,
        )
        return new_vel[..., 0, :]


class LinearRobot(nn.Module):
    """Straight to the goal at v_pref (CrowdNav's ``linear`` policy), whatever the humans do."""

    def forward(self, robot_state: Tensor) -> Tensor:
        """robot_state [B, 8] -> velocity [B, 2] (m/s)."""
        goal, v_pref, pos = robot_state[..., 0:2], robot_state[..., 2:3], robot_state[..., 3:5]
        offset = goal - pos
        theta = torch.atan2(offset[..., 1], offset[..., 0])
        return torch.stack((torch.cos(theta), torch.sin(theta)), -1) * v_pref


@register_policy("orca", action_type="velocity", sees_obstacles=True)
def build_orca(policy_cfg: DictConfig, env_cfg: CrowdNavConfig, checkpoint: str | None) -> TensorDictModule:
    """ORCA robot; ``policy_cfg.safety_space`` (m) widens every ORCA radius."""
    _no_checkpoint("orca", checkpoint)
    return TensorDictModule(
        OrcaRobot(env_cfg, float(policy_cfg.safety_space)),
        in_keys=["robot_state", "human_states", "human_mask"],
        out_keys=["action"],
    )


@register_policy("linear", action_type="velocity")
def build_linear(policy_cfg: DictConfig, env_cfg: CrowdNavConfig, checkpoint: str | None) -> TensorDictModule:
    """Straight-line robot."""
    _no_checkpoint("linear", checkpoint)
    return TensorDictModule(LinearRobot(), in_keys=["robot_state"], out_keys=["action"])


def _no_checkpoint(name: str, checkpoint: str | None) -> None:
    if checkpoint is not None:
        raise ValueError(f"policy {name!r} is not learned and takes no checkpoint, got checkpoint={checkpoint!r}")
