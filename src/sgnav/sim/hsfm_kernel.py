"""The headed social force model for one human over one env step, compiled with numba.

Farina et al. 2017's equations (``sgnav.sim.human_models.HsfmConfig`` names the parameters), explicit
Euler in equal sub-steps of at most ``max_substep``. The other humans, the robot and the obstacles act
with where they are at the start of the env step, as every model decides from the step's start state
(the others' motion within one step is seen at the next). ``sgnav.sim.hsfm`` is the same model as
tensor operations.
"""

from __future__ import annotations

import numba
import numpy as np

MASS, TAU, A, B, A_WALL, B_WALL, K1, K2, K_O, K_D, ALPHA, K_LAMBDA, MAX_SUBSTEP = range(13)
"""Indices of ``HsfmConfig.params()``."""
THETA, OMEGA, V_FORWARD, V_SIDEWAYS = range(4)
"""The model's own state per human: heading (rad), angular rate (rad/s), body-frame velocity (m/s)."""


@numba.njit(cache=True, error_model="numpy", _nrt=False)
def substeps(dt, max_substep):
    """How many equal sub-steps of at most ``max_substep`` make one step of ``dt`` (s)."""
    return max(1, int(np.ceil(dt / max_substep - 1e-9)))


@numba.njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def wrap(a):
    """An angle in [-pi, pi) (rad)."""
    return a - 2.0 * np.pi * np.floor((a + np.pi) / (2.0 * np.pi))


@numba.njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def physical_force(px, py, vx, vy, qx, qy, ux, uy, reach, a, b, k1, k2):
    """Helbing et al. 2000's force on an agent at (px, py) moving (vx, vy) from one at (qx, qy) moving
    (ux, uy), ``reach`` (m) the sum of their radii: repulsion, body contact and sliding friction."""
    dx, dy = px - qx, py - qy
    d = np.sqrt(dx * dx + dy * dy)
    if d == 0:
        return 0.0, 0.0
    nx, ny = dx / d, dy / d
    tx, ty = -ny, nx
    overlap = max(reach - d, 0.0)
    push = a * np.exp((reach - d) / b) + k1 * overlap
    slide = k2 * overlap * ((ux - vx) * tx + (uy - vy) * ty)
    return push * nx + slide * tx, push * ny + slide * ty


@numba.njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def wall_force(px, py, vx, vy, r, ax, ay, bx, by, a, b, k1, k2):
    """The force on an agent of radius ``r`` from the closest point of the edge a -> b."""
    abx, aby = bx - ax, by - ay
    t = min(max(((px - ax) * abx + (py - ay) * aby) / (abx * abx + aby * aby), 0.0), 1.0)
    dx, dy = px - (ax + t * abx), py - (ay + t * aby)
    d = np.sqrt(dx * dx + dy * dy)
    if d == 0:
        return 0.0, 0.0
    nx, ny = dx / d, dy / d
    tx, ty = -ny, nx
    overlap = max(r - d, 0.0)
    push = a * np.exp((r - d) / b) + k1 * overlap
    slide = -k2 * overlap * (vx * tx + vy * ty)
    return push * nx + slide * tx, push * ny + slide * ty


@numba.njit(cache=True, error_model="numpy", _nrt=False)
def hsfm_velocity(pos, vel, goal, radius, v_pref, hs, s, i, rx, ry, rvx, rvy, robot_radius, seen, edges, p, dt):
    """Human i of scene s over one step of ``dt`` (s): updates its ``hs[s, i]`` (``THETA`` ...) and returns
    its mean velocity over the step (vx, vy) (m/s), so that position + mean velocity * dt is where it ends.

    pos, vel, goal [B, N, 2] and radius, v_pref [B, N] (m, m/s); the robot at (rx, ry) moving (rvx, rvy),
    of radius ``robot_radius``, acts on it when ``seen``; ``edges`` [E, 4]: the obstacles' edges (m).
    """
    m, tau = p[MASS], p[TAU]
    n_sub = substeps(dt, p[MAX_SUBSTEP])
    h = dt / n_sub
    x0, y0 = pos[s, i, 0], pos[s, i, 1]
    px, py = x0, y0
    th, om, vf, vo = hs[s, i, THETA], hs[s, i, OMEGA], hs[s, i, V_FORWARD], hs[s, i, V_SIDEWAYS]
    r, top = radius[s, i], v_pref[s, i]
    inertia = m * r * r / 2.0
    for _ in range(n_sub):
        c, sn = np.cos(th), np.sin(th)
        vx, vy = c * vf - sn * vo, sn * vf + c * vo
        gx, gy = goal[s, i, 0] - px, goal[s, i, 1] - py
        dist = np.sqrt(gx * gx + gy * gy)
        if dist > r:
            f0x, f0y = m * (top * gx / dist - vx) / tau, m * (top * gy / dist - vy) / tau
        else:
            f0x, f0y = -m * vx / tau, -m * vy / tau
        ex, ey = 0.0, 0.0
        for j in range(pos.shape[1]):
            if j != i:
                fx, fy = physical_force(px, py, vx, vy, pos[s, j, 0], pos[s, j, 1], vel[s, j, 0], vel[s, j, 1],
                                        r + radius[s, j], p[A], p[B], p[K1], p[K2])  # fmt: skip
                ex, ey = ex + fx, ey + fy
        if seen:
            fx, fy = physical_force(px, py, vx, vy, rx, ry, rvx, rvy, r + robot_radius, p[A], p[B], p[K1], p[K2])
            ex, ey = ex + fx, ey + fy
        for e in range(edges.shape[0]):
            fx, fy = wall_force(px, py, vx, vy, r, edges[e, 0], edges[e, 1], edges[e, 2], edges[e, 3],
                                p[A_WALL], p[B_WALL], p[K1], p[K2])  # fmt: skip
            ex, ey = ex + fx, ey + fy
        fx, fy = f0x + ex, f0y + ey
        magnitude = np.sqrt(fx * fx + fy * fy)
        k_theta = inertia * p[K_LAMBDA] * magnitude
        k_omega = inertia * (1.0 + p[ALPHA]) * np.sqrt(p[K_LAMBDA] * magnitude / p[ALPHA])
        torque = -k_theta * wrap(th - np.arctan2(fy, fx)) - k_omega * om
        u_forward = fx * c + fy * sn
        u_sideways = p[K_O] * (-ex * sn + ey * c) - p[K_D] * vo
        px, py = px + h * vx, py + h * vy
        th = wrap(th + h * om)
        vf, vo = vf + h * u_forward / m, vo + h * u_sideways / m
        om = om + h * torque / inertia
        speed = np.sqrt(vf * vf + vo * vo)
        if speed > top:
            scale = top / speed
            vf, vo = vf * scale, vo * scale
    hs[s, i, THETA], hs[s, i, OMEGA], hs[s, i, V_FORWARD], hs[s, i, V_SIDEWAYS] = th, om, vf, vo
    return (px - x0) / dt, (py - y0) / dt
