"""The headed social force model as tensor operations (any device): ``sgnav.sim.hsfm_kernel``'s model,
batched over scenes and humans, sub-step by sub-step. The two agree to rounding (their sums run in
other orders, their ``exp``/``atan2`` differ in the last bit), not bit for bit."""

from __future__ import annotations

import math

import torch
from torch import Tensor

from sgnav.sim.hsfm_kernel import OMEGA, THETA, V_FORWARD, V_SIDEWAYS
from sgnav.sim.human_models import HsfmConfig


def _wrap(a: Tensor) -> Tensor:
    return a - 2.0 * math.pi * torch.floor((a + math.pi) / (2.0 * math.pi))


def _push(diff: Tensor, rel_vel: Tensor, reach: Tensor, a: float, b: float, cfg: HsfmConfig) -> Tensor:
    """Helbing et al. 2000's force for offsets ``diff`` = self - other [..., 2], ``rel_vel`` = the other's
    velocity less one's own (for walls: minus one's own) [..., 2] and ``reach`` [...] (m)."""
    d = torch.sqrt(diff[..., 0] * diff[..., 0] + diff[..., 1] * diff[..., 1])
    n = torch.where((d == 0).unsqueeze(-1), 0.0, diff / d.unsqueeze(-1))
    t = torch.stack((-n[..., 1], n[..., 0]), -1)
    overlap = torch.clamp(reach - d, min=0.0)
    push = torch.where(d == 0, 0.0, a * torch.exp((reach - d) / b) + cfg.k1 * overlap)
    slide = cfg.k2 * overlap * (rel_vel * t).sum(-1)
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
    cfg: HsfmConfig,
    dt: float,
) -> tuple[Tensor, Tensor]:
    """Every human over one HSFM step of ``dt`` (s): mean velocities [B, N, 2] (m/s) and the new model
    state [B, N, 4] (heading, angular rate, forward and sideways velocity).

    pos, vel, goal [B, N, 2], radius, v_pref [B, N] (m, m/s), hs [B, N, 4]; robot_pos, robot_vel [B, 2] and
    robot_seen [B, N] bool; edges: the obstacles' edge starts and ends [E, 2] each (m), or None.
    """
    n_sub = max(1, math.ceil(dt / cfg.max_substep - 1e-9))
    h = dt / n_sub
    n = pos.shape[1]
    th, om, vf, vo = (hs[..., k].clone() for k in (THETA, OMEGA, V_FORWARD, V_SIDEWAYS))
    p = pos.clone()
    inertia = cfg.mass * radius * radius / 2.0
    others = ~torch.eye(n, dtype=torch.bool, device=pos.device)
    reach = radius.unsqueeze(-1) + radius.unsqueeze(-2)  # [B, N, N]
    for _ in range(n_sub):
        c, sn = torch.cos(th), torch.sin(th)
        v = torch.stack((c * vf - sn * vo, sn * vf + c * vo), -1)
        to_goal = goal - p
        dist = torch.sqrt(to_goal[..., 0] * to_goal[..., 0] + to_goal[..., 1] * to_goal[..., 1])
        f0 = torch.where(
            (dist > radius).unsqueeze(-1),
            cfg.mass * (v_pref.unsqueeze(-1) * to_goal / dist.unsqueeze(-1) - v) / cfg.tau,
            -cfg.mass * v / cfg.tau,
        )
        pair = _push(p.unsqueeze(2) - pos.unsqueeze(1), vel.unsqueeze(1) - v.unsqueeze(2), reach, cfg.a, cfg.b, cfg)
        ext = torch.where(others.unsqueeze(-1), pair, 0.0).sum(2)
        from_robot = _push(p - robot_pos.unsqueeze(1), robot_vel.unsqueeze(1) - v, radius + robot_radius, cfg.a,
                           cfg.b, cfg)  # fmt: skip
        ext = ext + torch.where(robot_seen.unsqueeze(-1), from_robot, 0.0)
        if edges is not None:
            a, b = edges
            ab = b - a
            t = (((p.unsqueeze(2) - a) * ab).sum(-1) / (ab * ab).sum(-1)).clamp(0.0, 1.0)  # [B, N, E]
            closest = a + t.unsqueeze(-1) * ab
            wall = _push(p.unsqueeze(2) - closest, -v.unsqueeze(2).expand_as(closest), radius.unsqueeze(-1)
                         .expand_as(t), cfg.a_wall, cfg.b_wall, cfg)  # fmt: skip
            ext = ext + wall.sum(2)
        f = f0 + ext
        magnitude = torch.sqrt(f[..., 0] * f[..., 0] + f[..., 1] * f[..., 1])
        k_theta = inertia * cfg.k_lambda * magnitude
        k_omega = inertia * (1.0 + cfg.alpha) * torch.sqrt(cfg.k_lambda * magnitude / cfg.alpha)
        torque = -k_theta * _wrap(th - torch.atan2(f[..., 1], f[..., 0])) - k_omega * om
        u_forward = f[..., 0] * c + f[..., 1] * sn
        u_sideways = cfg.k_o * (-ext[..., 0] * sn + ext[..., 1] * c) - cfg.k_d * vo
        p = p + h * v
        th = _wrap(th + h * om)
        vf, vo = vf + h * u_forward / cfg.mass, vo + h * u_sideways / cfg.mass
        om = om + h * torque / inertia
        speed = torch.sqrt(vf * vf + vo * vo)
        scale = torch.where(speed > v_pref, v_pref / speed, 1.0)
        vf, vo = vf * scale, vo * scale
    return (p - pos) / dt, torch.stack((th, om, vf, vo), -1)
