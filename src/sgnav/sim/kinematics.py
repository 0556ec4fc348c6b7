"""Robot action set and CrowdNav's continuous closest-approach distance."""

from __future__ import annotations

import math

import torch
from torch import Tensor


def action_velocities(
    v_pref: float = 1.0, speed_samples: int = 5, rotation_samples: int = 16, *, dtype: torch.dtype = torch.float32
) -> Tensor:
    """CrowdNav's holonomic action set as velocities [1 + rotations * speeds, 2] (m/s).

    Index 0 stops; then rotation-major, speeds (e^(i/S) - 1)/(e - 1) * v_pref for i = 1..S,
    headings 2*pi*j/R in the world frame (``itertools.product(rotations, speeds)`` in CrowdNav).
    """
    speeds = torch.tensor(
        [(math.exp((i + 1) / speed_samples) - 1) / (math.e - 1) * v_pref for i in range(speed_samples)],
        dtype=torch.float64,
    )
    rotations = torch.arange(rotation_samples, dtype=torch.float64) * (2 * math.pi / rotation_samples)
    rot, spd = torch.meshgrid(rotations, speeds, indexing="ij")
    moves = torch.stack((spd * torch.cos(rot), spd * torch.sin(rot)), dim=-1).reshape(-1, 2)
    return torch.cat((moves.new_zeros(1, 2), moves)).to(dtype)


def closest_approach(rel_pos: Tensor, rel_vel: Tensor, dt: float) -> Tensor:
    """Smallest distance (m) to the origin of the segment rel_pos -> rel_pos + rel_vel * dt.

    Shapes [..., 2] -> [...]. This is CrowdNav's ``point_to_segment_dist`` applied to the
    human's position relative to the robot, which makes collision checking continuous in time.
    """
    seg = rel_vel * dt
    seg_sq = (seg * seg).sum(-1)
    u = -(rel_pos * seg).sum(-1) / torch.where(seg_sq > 0, seg_sq, torch.ones_like(seg_sq))
    u = torch.where(seg_sq > 0, u.clamp(0.0, 1.0), torch.zeros_like(u))
    closest = rel_pos + u.unsqueeze(-1) * seg
    return torch.linalg.vector_norm(closest, dim=-1)


def preferred_velocity(pos: Tensor, goal: Tensor) -> Tensor:
    """CrowdNav's ORCA preferred velocity [..., 2]: unit vector to the goal, the raw offset within 1 m."""
    offset = goal - pos
    dist = torch.linalg.vector_norm(offset, dim=-1, keepdim=True)
    return torch.where(dist > 1.0, offset / dist.clamp_min(1e-12), offset)
