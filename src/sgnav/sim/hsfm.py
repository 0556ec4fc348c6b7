"""The headed social force model as tensor operations (any device): ``sgnav.sim.hsfm_kernel``'s model,
batched over scenes and humans, sub-step by sub-step. The two agree to rounding (their sums run in
other orders, their ``exp``/``atan2`` differ in the last bit), not bit for bit."""

from __future__ import annotations

import math

import torch
from torch import Tensor

from sgnav.sim.hsfm_kernel import (
    A_WALL,
    ALPHA,
    B_WALL,
    K1,
    K2,
    K_D,
    K_LAMBDA,
    K_O,
    MASS,
    OMEGA,
    TAU,
    THETA,
    V_FORWARD,
    V_SIDEWAYS,
    A,
    B,
)


def _wrap(a: Tensor) -> Tensor:
    return a - 2.0 * math.pi * torch.floor((a + math.pi) / (2.0 * math.pi))


def _push(diff: Tensor, rel_vel: Tensor, reach: Tensor, a: Tensor, b: Tensor, k1: Tensor, k2: Tensor) -> Tensor:
    """Helbing et al. 2000's force for offsets ``diff`` = self - other [..., 2], ``rel_vel`` = the other's
    velocity less one's own (for walls: minus one's own) [..., 2] and ``reach`` [...] (m); the parameters
    ``a``, ``b``, ``k1``, ``k2`` [...] are those of the agent it acts on."""
    d = torch.sqrt(diff[..., 0] * diff[..., 0] + diff[..., 1] * diff[..., 1])
    n = torch.where((d == 0).unsqueeze(-1), 0.0, diff / d.unsqueeze(-1))
    t = torch.stack((-n[..., 1], n[..., 0]), -1)
    overlap = torch.clamp(reach - d, min=0.0)
    push = torch.where(d == 0, 0.0, a * torch.exp((reach - d) / b) + k1 * overlap)
    slide = k2 * overlap * (rel_vel * t).sum(-1)
    return push.unsqueeze(-1) * n + slide.unsqueeze(-1) * t


def hsfm_velocities(
    pos: Tensor,
    vel: Tensor,
    goal: Tensor,
    radius: Tensor,
    v_pref: Tensor,
    hs: Tensor,
    robot_pos: Tensor,
    robot_vel: Tensor,
    robot_radius: float,
    robot_seen: Tensor,
    edges: tuple[Tensor, Tensor] | None,
    params: Tensor,
    max_substep: float,
    dt: float,
) -> tuple[Tensor, Tensor]:
    """Every human over one HSFM step of ``dt`` (s): mean velocities [B, N, 2] (m/s) and the new model
    state [B, N, 4] (heading, angular rate, forward and sideways velocity).

    pos, vel, goal [B, N, 2], radius, v_pref [B, N] (m, m/s), hs [B, N, 4]; robot_pos, robot_vel [B, 2] and
    robot_seen [B, N] bool; edges: the obstacles' edge starts and ends [E, 2] each (m), or None; params:
    each human's parameters [B, N, 13] (``HsfmConfig.params()`` order; [1, 1, 13]: one for all) but the
    sub-step, ``max_substep`` (s), the same for all.
    """
    n_sub = max(1, math.ceil(dt / max_substep - 1e-9))
    h = dt / n_sub
    n = pos.shape[1]
    p = params.expand(*pos.shape[:2], -1)
    mass, tau, k_lambda, alpha, k1, k2 = (p[..., k] for k in (MASS, TAU, K_LAMBDA, ALPHA, K1, K2))
    th, om, vf, vo = (hs[..., k].clone() for k in (THETA, OMEGA, V_FORWARD, V_SIDEWAYS))
    q = pos.clone()
    inertia = mass * radius * radius / 2.0
    others = ~torch.eye(n, dtype=torch.bool, device=pos.device)
    reach = radius.unsqueeze(-1) + radius.unsqueeze(-2)  # [B, N, N]
    pair_p = tuple(p[..., k, None] for k in (A, B, K1, K2))  # each human's own, against every other [B, N, 1]
    wall_p = tuple(p[..., k, None] for k in (A_WALL, B_WALL, K1, K2))
    for _ in range(n_sub):
        c, sn = torch.cos(th), torch.sin(th)
        v = torch.stack((c * vf - sn * vo, sn * vf + c * vo), -1)
        to_goal = goal - q
        dist = torch.sqrt(to_goal[..., 0] * to_goal[..., 0] + to_goal[..., 1] * to_goal[..., 1])
        f0 = torch.where(
            (dist > radius).unsqueeze(-1),
            mass.unsqueeze(-1) * (v_pref.unsqueeze(-1) * to_goal / dist.unsqueeze(-1) - v) / tau.unsqueeze(-1),
            -mass.unsqueeze(-1) * v / tau.unsqueeze(-1),
        )
        pair = _push(q.unsqueeze(2) - pos.unsqueeze(1), vel.unsqueeze(1) - v.unsqueeze(2), reach, *pair_p)
        ext = torch.where(others.unsqueeze(-1), pair, 0.0).sum(2)
        from_robot = _push(q - robot_pos.unsqueeze(1), robot_vel.unsqueeze(1) - v, radius + robot_radius, p[..., A],
                           p[..., B], k1, k2)  # fmt: skip
        ext = ext + torch.where(robot_seen.unsqueeze(-1), from_robot, 0.0)
        if edges is not None:
            a, b = edges
            ab = b - a
            t = (((q.unsqueeze(2) - a) * ab).sum(-1) / (ab * ab).sum(-1)).clamp(0.0, 1.0)  # [B, N, E]
            closest = a + t.unsqueeze(-1) * ab
            wall = _push(q.unsqueeze(2) - closest, -v.unsqueeze(2).expand_as(closest), radius.unsqueeze(-1)
                         .expand_as(t), *wall_p)  # fmt: skip
            ext = ext + wall.sum(2)
        f = f0 + ext
        magnitude = torch.sqrt(f[..., 0] * f[..., 0] + f[..., 1] * f[..., 1])
        k_theta = inertia * k_lambda * magnitude
        k_omega = inertia * (1.0 + alpha) * torch.sqrt(k_lambda * magnitude / alpha)
        torque = -k_theta * _wrap(th - torch.atan2(f[..., 1], f[..., 0])) - k_omega * om
        u_forward = f[..., 0] * c + f[..., 1] * sn
        u_sideways = p[..., K_O] * (-ext[..., 0] * sn + ext[..., 1] * c) - p[..., K_D] * vo
        q = q + h * v
        th = _wrap(th + h * om)
        vf, vo = vf + h * u_forward / mass, vo + h * u_sideways / mass
        om = om + h * torque / inertia
        speed = torch.sqrt(vf * vf + vo * vo)
        scale = torch.where(speed > v_pref, v_pref / speed, 1.0)
        vf, vo = vf * scale, vo * scale
    return (q - pos) / dt, torch.stack((th, om, vf, vo), -1)
