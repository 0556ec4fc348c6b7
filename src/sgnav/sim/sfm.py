"""The social force model as tensor operations (any device), and the obstacles as the model sees them.

The same model as ``sgnav.sim.sfm_kernel`` (pysocialforce 1.1.2's operations, float64), batched over
scenes and humans: the compiled step runs that kernel, the tensor step this module. Their sums run in
different orders and through different ``exp``/``atan2`` implementations, so the two agree to rounding
(about 1e-15 relative per step), not bit for bit as their ORCA does.
"""

from __future__ import annotations

import numpy as np
import torch
from torch import Tensor

from sgnav.sim.sfm_kernel import (
    GAMMA,
    GOAL_THR,
    LAMBDA,
    N_PRIME,
    OBST,
    OBST_THR,
    RELAX,
    SIGMA,
    SOCIAL,
    STOP,
    THETA_NOISE,
    N,
)


def sample_edges(starts: np.ndarray, ends: np.ndarray, resolution: float) -> np.ndarray:
    """The obstacle points pysocialforce's ``EnvState`` makes of each edge (a line from start to end):
    ``int(length * resolution)`` points spaced evenly, both ends included. [P, 2] (m), float64."""
    lines = []
    for a, b in zip(np.asarray(starts, np.float64), np.asarray(ends, np.float64), strict=True):
        samples = int(np.linalg.norm((a[0] - b[0], a[1] - b[1])) * resolution)
        lines.append(np.stack([np.linspace(a[0], b[0], samples), np.linspace(a[1], b[1], samples)], -1))
    return np.concatenate(lines) if lines else np.zeros((0, 2))


def _unit(v: Tensor) -> tuple[Tensor, Tensor]:
    norm = torch.sqrt(v[..., 0] * v[..., 0] + v[..., 1] * v[..., 1])
    return torch.where(norm.unsqueeze(-1) == 0, 0.0, v / norm.unsqueeze(-1)), norm


def _social(pos: Tensor, vel: Tensor, other_pos: Tensor, other_vel: Tensor, p: Tensor) -> Tensor:
    """The social force on agents at ``pos`` [..., 2] moving ``vel`` from agents ``other_*`` [..., 2], each
    felt with the parameters ``p`` [..., 12] of the agent it acts on."""
    e, d = _unit(pos - other_pos)
    t, tl = _unit(p[..., LAMBDA, None] * (other_vel - vel) + e)
    theta = torch.atan2(t[..., 1], t[..., 0]) - torch.atan2(e[..., 1], e[..., 0])
    theta = torch.where(theta.abs() < THETA_NOISE, 0.0, theta)
    b = p[..., GAMMA] * tl
    f_v = torch.exp(-1.0 * d / b - (p[..., N_PRIME] * b * theta) ** 2)
    f_a = -torch.sign(theta) * torch.exp(-1.0 * d / b - (p[..., N] * b * theta) ** 2)
    left = torch.stack((-t[..., 1], t[..., 0]), -1)
    return f_v.unsqueeze(-1) * t + f_a.unsqueeze(-1) * left


def sfm_velocities(
    pos: Tensor,
    vel: Tensor,
    goal: Tensor,
    radius: Tensor,
    top_speed: Tensor,
    feels: Tensor,
    robot_pos: Tensor,
    robot_vel: Tensor,
    robot_seen: Tensor,
    points: Tensor,
    params: Tensor,
    dt: float,
) -> Tensor:
    """Every human's velocity after one SFM step of ``dt`` (s), [B, N, 2] (m/s).

    Args:
        pos, vel, goal: [B, N, 2] (m, m/s); radius, top_speed: [B, N] (m, m/s).
        feels: [B, N, N] bool, ``feels[b, i, j]``: human i feels human j (the diagonal is ignored).
        robot_pos, robot_vel: [B, 2]; robot_seen: [B, N] bool, the robot acts on human i as one more agent.
        points: the obstacles' sampled points [P, 2] (``sample_edges``).
        params: each human's parameters [B, N, 12] (``SfmConfig.params()`` order; [1, 1, 12]: one for all).
    """
    n = pos.shape[1]
    p = params.expand(*pos.shape[:2], -1)
    direction, dist = _unit(goal - pos)
    desired = (
        torch.where((dist > p[..., GOAL_THR]).unsqueeze(-1), direction * top_speed.unsqueeze(-1) - vel, -1.0 * vel)
        / p[..., RELAX, None]
    )
    pair = _social(pos.unsqueeze(2), vel.unsqueeze(2), pos.unsqueeze(1), vel.unsqueeze(1), p.unsqueeze(2))
    mask = feels & ~torch.eye(n, dtype=torch.bool, device=pos.device)
    social = torch.where(mask.unsqueeze(-1), pair, 0.0).sum(2)
    from_robot = _social(pos, vel, robot_pos.unsqueeze(1), robot_vel.unsqueeze(1), p)
    social = social + torch.where(robot_seen.unsqueeze(-1), from_robot, 0.0)
    obstacle = torch.zeros_like(pos)
    if points.shape[0]:
        u, d = _unit(pos.unsqueeze(2) - points)  # [B, N, P]
        d = d - radius.unsqueeze(-1)
        near = d < (p[..., OBST_THR] + radius).unsqueeze(-1)
        push = u * torch.exp(-d / p[..., SIGMA, None]).unsqueeze(-1)
        obstacle = torch.where(near.unsqueeze(-1), push, 0.0).sum(2)
    force = desired + social * p[..., SOCIAL, None] + obstacle * p[..., OBST, None]
    new = vel + dt * force
    speed = torch.sqrt(new[..., 0] * new[..., 0] + new[..., 1] * new[..., 1])
    factor = torch.where(speed == 0, 0.0, torch.minimum(torch.ones_like(speed), top_speed / speed))
    factor = torch.where(dist < p[..., STOP], 0.0, factor)
    return new * factor.unsqueeze(-1)
