"""Robot-centred input features for the networks (world-aligned axes, so the 81 world-frame actions keep
their meaning; in circle crossing the goal is straight ahead, so this is close to CrowdNav's goal frame)."""

from __future__ import annotations

import torch
from torch import Tensor

ROBOT_FEATURES = 7
"""(goal offset x, y, velocity x, y, v_pref, radius, distance to goal), see :func:`robot_features`."""
HEADING_FEATURES = 2
"""(cos, sin) of the heading, appended to the robot's features where it has one."""
HUMAN_FEATURES = 7
"""(offset x, y, velocity x, y, radius, distance, radius sum), see :func:`human_features`."""


def robot_features(robot_state: Tensor) -> Tensor:
    """robot_state [..., 8] -> [..., 7] (m, m/s); [..., 9] with the heading (rad) -> [..., 9], its cos and sin
    last."""
    goal, v_pref, pos, vel, radius = robot_state[..., :8].split([2, 1, 2, 2, 1], dim=-1)
    offset = goal - pos
    parts = [offset, vel, v_pref, radius, torch.linalg.vector_norm(offset, dim=-1, keepdim=True)]
    if robot_state.shape[-1] == 9:
        heading = robot_state[..., 8:9]
        parts += [torch.cos(heading), torch.sin(heading)]
    return torch.cat(parts, -1)


def human_features(robot_state: Tensor, human_history: Tensor) -> Tensor:
    """Humans [..., T+1, N, 5] relative to the robot's current position -> [..., T+1, N, 7] (m, m/s)."""
    robot = robot_state[..., None, None, :]
    offset = human_history[..., 0:2] - robot[..., 3:5]
    radius = human_history[..., 4:5]
    dist = torch.linalg.vector_norm(offset, dim=-1, keepdim=True)
    return torch.cat((offset, human_history[..., 2:4], radius, dist, radius + robot[..., 7:8]), -1)
