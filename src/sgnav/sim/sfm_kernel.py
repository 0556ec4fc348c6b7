"""The social force model for one human, compiled with numba, as pysocialforce 1.1.2 computes it.

pysocialforce's operations in its order, on float64, but for the interaction angle (one ``atan2``, not
two: ``_angle_between``) and ``THETA_NOISE`` (``sgnav.sim.human_models.SfmConfig``
names the parameters): the desired force, the social force summed over the other agents in index order, the
obstacle force summed over the obstacles' sampled points, then the explicit Euler velocity update capped
at the human's top speed, and zero within ``stop_distance`` of the goal. ``sgnav.sim.sfm`` is the same
model as tensor operations.

The force from j on i and the one from i on j take the same ``atan2`` and, where the two interaction
angles are equal (humans with the same parameters, on the same side of ``atan2``'s cut), the same
exponentials: each human keeps its pairs' transcendental calls, arguments and values, in a memo that the
other human of the pair reads (``MEMO``). A value is taken from it only where its arguments are the same
floats, so the forces are the same bit for bit as without it, at about half the calls.
"""

from __future__ import annotations

import math

import numba
import numpy as np

THETA_NOISE = 1e-9
"""rad: an interaction angle this small is rounding noise (zero in exact arithmetic: equal velocities),
where pysocialforce would take the sign of a rounding error for a full-size sideways force; it is 0."""

RELAX, GOAL_THR, SOCIAL, LAMBDA, GAMMA, N, N_PRIME, OBST, SIGMA, OBST_THR, RESOLUTION, STOP = range(12)
"""Indices of ``SfmConfig.params()``."""

ATAN_Y, ATAN_X, ATAN, EXP_V, EXP_A, MEMO = 0, 1, 2, 3, 5, 7
"""A pair's memo: the ``atan2`` arguments (y, x) and value, each exponential's argument (its value follows
it), and the floats it holds."""
NONE, KEEP, READ = range(3)
"""What a social force does with its memo."""


@numba.njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def _unit(x, y):
    """(x, y) / |(x, y)| and the norm; (0, 0) for the zero vector, as pysocialforce's ``normalize``."""
    d = np.sqrt(x * x + y * y)
    if d == 0:
        return 0.0, 0.0, d
    return x / d, y / d, d


@numba.njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def _atan2(y, x, memo, use):
    """atan2(y, x); ``use`` READ: read from ``memo`` where it holds the same (y, x), signs of zeros included
    (``==`` does not tell +0 from -0, whose atan2 differ: atan2(+0, -1) = pi, atan2(-0, -1) = -pi); KEEP:
    kept in it."""
    if use == KEEP:
        value = np.arctan2(y, x)
        memo[ATAN_Y], memo[ATAN_X], memo[ATAN] = y, x, value
        return value
    same = (
        use == READ
        and y == memo[ATAN_Y]
        and x == memo[ATAN_X]
        and math.copysign(1.0, y) == math.copysign(1.0, memo[ATAN_Y])
        and math.copysign(1.0, x) == math.copysign(1.0, memo[ATAN_X])
    )
    return memo[ATAN] if same else np.arctan2(y, x)


@numba.njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def _exp(x, memo, use, k):
    """exp(x); ``use`` READ: read from ``memo[k + 1]`` where ``memo[k]`` is the same x; KEEP: kept in
    ``memo[k:k + 2]``."""
    if use == KEEP:
        value = np.exp(x)
        memo[k], memo[k + 1] = x, value
        return value
    return memo[k + 1] if use == READ and x == memo[k] else np.exp(x)


@numba.njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def _angle_between(ex, ey, tx, ty, memo, use):
    """pysocialforce's ``atan2(t) - atan2(e)`` (rad, in (-2 pi, 2 pi)) from one ``atan2`` (``_atan2``, with
    ``memo`` and ``use``): the turn from e to t in [-pi, pi], shifted by 2 pi where the two angles lie on
    either side of atan2's cut (the sign of y: atan2 is >= +0 where y's sign bit is clear) and the turn has
    the other sign than their difference. The same angle to rounding, for one transcendental call instead
    of two."""
    turn = _atan2(ex * ty - ey * tx, ex * tx + ey * ty, memo, use)
    t_upper, e_upper = math.copysign(1.0, ty) > 0, math.copysign(1.0, ey) > 0
    if t_upper and not e_upper and turn < 0:
        return turn + 2 * np.pi
    if e_upper and not t_upper and turn > 0:
        return turn - 2 * np.pi
    return turn


@numba.njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def social_force(px, py, vx, vy, qx, qy, ux, uy, p, memo, use):
    """The force (x, y) on an agent at (px, py) moving (vx, vy) from one at (qx, qy) moving (ux, uy);
    ``memo`` [MEMO]: where this force keeps its calls (``use`` KEEP) or reads the pair's other force's
    (READ), or neither (NONE)."""
    ex, ey, d = _unit(px - qx, py - qy)
    tx, ty = p[LAMBDA] * (ux - vx) + ex, p[LAMBDA] * (uy - vy) + ey
    tx, ty, tl = _unit(tx, ty)
    theta = _angle_between(ex, ey, tx, ty, memo, use)
    if abs(theta) < THETA_NOISE:
        theta = 0.0
    b = p[GAMMA] * tl
    f_v = _exp(-1.0 * d / b - (p[N_PRIME] * b * theta) ** 2, memo, use, EXP_V)
    f_a = -np.sign(theta) * _exp(-1.0 * d / b - (p[N] * b * theta) ** 2, memo, use, EXP_A)
    return f_v * tx + f_a * -ty, f_v * ty + f_a * tx


@numba.njit(cache=True, error_model="numpy", _nrt=False)
def sfm_velocity(pos, vel, goal, radius, top_speed, s, i, others, rx, ry, rvx, rvy, seen, points, p, dt, memo):
    """Human i of scene s's velocity after one step of ``dt`` (s): (vx, vy) in m/s.

    pos, vel, goal [B, N, 2] and radius, top_speed [B, N] (m, m/s); ``others`` [N] bool: the humans it
    feels (i itself is skipped); the robot at (rx, ry) moving (rvx, rvy) acts on it as one more agent
    when ``seen``; ``points`` [P, 2]: the obstacles' sampled points; ``p``: ``SfmConfig.params()``;
    ``memo`` [N, N, MEMO]: the force on i from a later human j keeps its calls in ``memo[i, j]``, and the
    force from an earlier one reads ``memo[j, i]``, which that human's own step kept. Any floats will do as
    its contents (NaN: nothing to read; another scene's calls): a value is read only beside its own
    arguments.
    """
    px, py, vx, vy = pos[s, i, 0], pos[s, i, 1], vel[s, i, 0], vel[s, i, 1]
    dx, dy, dist = _unit(goal[s, i, 0] - px, goal[s, i, 1] - py)
    if dist > p[GOAL_THR]:
        fx, fy = dx * top_speed[s, i] - vx, dy * top_speed[s, i] - vy
    else:
        fx, fy = -1.0 * vx, -1.0 * vy
    fx, fy = fx / p[RELAX], fy / p[RELAX]
    sx, sy = 0.0, 0.0
    for j in range(pos.shape[1]):
        if j != i and others[j]:
            ax, ay = social_force(
                px, py, vx, vy, pos[s, j, 0], pos[s, j, 1], vel[s, j, 0], vel[s, j, 1], p,
                memo[j, i] if j < i else memo[i, j], READ if j < i else KEEP,
            )  # fmt: skip
            sx, sy = sx + ax, sy + ay
    if seen:
        ax, ay = social_force(px, py, vx, vy, rx, ry, rvx, rvy, p, memo[i, i], NONE)
        sx, sy = sx + ax, sy + ay
    ox, oy = 0.0, 0.0
    r = radius[s, i]
    threshold = p[OBST_THR] + r
    for k in range(points.shape[0]):
        ux, uy, d = _unit(px - points[k, 0], py - points[k, 1])
        d = d - r
        if d < threshold:
            w = np.exp(-d / p[SIGMA])
            ox, oy = ox + ux * w, oy + uy * w
    fx = fx + sx * p[SOCIAL] + ox * p[OBST]
    fy = fy + sy * p[SOCIAL] + oy * p[OBST]
    nx, ny = vx + dt * fx, vy + dt * fy
    speed = np.sqrt(nx * nx + ny * ny)
    factor = 0.0 if speed == 0 else min(1.0, top_speed[s, i] / speed)
    if dist < p[STOP]:
        factor = 0.0
    return nx * factor, ny * factor
