"""The LiDAR's ray casting compiled for the CPU (numba, episodes in parallel): the first disc or edge
along each beam, as ``sgnav.sim.lidar.ray_disc`` and ``ray_segment`` compute it with tensors, without
their [B, objects, beams] intermediates. Each disc and edge is tested against the beams of its angular
span from the robot only (a 0.3 m disc 2 m away spans 17 of 360 beams), and the beams' directions are
the heading's turned by each offset's precomputed cosine and sine (the tensor path takes the cosine and
sine of their sum: they agree to a few units in the last place)."""

from __future__ import annotations

import math

import numba
import numpy as np

from sgnav.sim.draws import draw, draw_key
from sgnav.sim.threads import on_threads, threads_for

# A launch over fewer scans per thread costs more than it saves.
MIN_SCANS_PER_THREAD = 8


@numba.njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def _wrap(angle):
    """``angle`` in (-3 pi, 3 pi) (rad) into (-pi, pi]: a span's margin of a beam absorbs its rounding."""
    if angle > math.pi:
        return angle - 2 * math.pi
    if angle <= -math.pi:
        return angle + 2 * math.pi
    return angle


@numba.njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def _bearing(x, y, ch, sh):
    """The angle of (x, y) from the heading whose (cos, sin) is (``ch``, ``sh``), in [-pi, pi] (rad)."""
    return math.atan2(y * ch - x * sh, x * ch + y * sh)


@numba.njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def _beam_range(centre, half, fov, beams):
    """The first and last beam (k0 <= k1, unclipped) whose angle from the heading may lie within ``half``
    (rad) of ``centre``, one beam of margin either side against rounding."""
    lo = (centre - half + fov / 2) / fov * beams - 0.5
    hi = (centre + half + fov / 2) / fov * beams - 0.5
    return int(math.floor(lo)) - 1, int(math.ceil(hi)) + 1


@numba.njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def _direction(ch, sh, cos_off, sin_off, k):
    """Beam k's unit vector: the heading's (cos, sin) ``ch``, ``sh`` turned by the beam's offset."""
    return ch * cos_off[k] - sh * sin_off[k], sh * cos_off[k] + ch * sin_off[k]


@numba.njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def _disc_hit(dx, dy, rx, ry, radius):
    along = rx * dx + ry * dy
    inside = rx * rx + ry * ry - radius * radius
    disc = along * along - inside
    if disc < 0:
        return math.inf
    t = 0.0 if inside <= 0 else along - math.sqrt(disc)
    return t if t >= 0 else math.inf


@numba.njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def _segment_hit(dx, dy, wx, wy, ex, ey):
    denom = dx * ey - dy * ex
    if abs(denom) <= 1e-12:
        return math.inf
    t = (wx * ey - wy * ex) / denom
    s = (wx * dy - wy * dx) / denom
    return t if t >= 0 and 0 <= s <= 1 else math.inf


@numba.njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def _clipped(k0, k1, beams, full):
    """Beams k0 .. k1 as (start, count) of a loop over ``(start + i) % beams``: every beam once when the
    span covers the scan; in a scan narrower than 2 pi (not ``full``), those that exist."""
    if k1 - k0 + 1 >= beams:
        return 0, beams
    if full:
        return k0 % beams, k1 - k0 + 1
    k0, k1 = max(k0, 0), min(k1, beams - 1)
    return k0, max(k1 - k0 + 1, 0)


@numba.njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def _spans(centre, half, fov, beams):
    """The beams within ``half`` (rad) of ``centre`` (rad from the heading, in (-pi, pi]) as two loops
    (start, count, start, count): in a scan narrower than 2 pi the second is the span's part past +-pi."""
    full = fov >= 2 * math.pi
    k0, k1 = _beam_range(centre, half, fov, beams)
    s1, c1 = _clipped(k0, k1, beams, full)
    if full:
        return s1, c1, 0, 0
    other = centre - 2 * math.pi if centre > 0 else centre + 2 * math.pi
    k0, k1 = _beam_range(other, half, fov, beams)
    s2, c2 = _clipped(k0, k1, beams, full)
    return s1, c1, s2, c2


@numba.njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def _beam(s1, c1, s2, i, beams):
    """The i-th beam of the loops ``_spans`` gives (``s1`` < ``beams``, so one subtraction wraps it)."""
    if i >= c1:
        return s2 + i - c1
    k = s1 + i
    return k - beams if k >= beams else k


@numba.njit(cache=True, error_model="numpy", _nrt=False, parallel=True)
def _scan(robot_pos, heading, human_pos, human_radius, starts, ends, cos_off, sin_off, fov, errors, seed, step, out):
    # Each disc and edge is tested against the beams within its angular span from the robot only: a beam's
    # distance is the same test on the same direction as testing every beam against everything.
    beams = cos_off.shape[0]
    for b in numba.prange(robot_pos.shape[0]):
        ox, oy, h = robot_pos[b, 0], robot_pos[b, 1], heading[b]
        ch, sh = math.cos(h), math.sin(h)
        for k in range(beams):
            out[b, k] = math.inf
        for j in range(human_pos.shape[1]):
            rx, ry = human_pos[b, j, 0] - ox, human_pos[b, j, 1] - oy
            radius = human_radius[b, j]
            s1, c1, s2, c2 = 0, beams, 0, 0  # from inside the disc every beam meets it (at 0)
            if rx * rx + ry * ry - radius * radius > 0:
                half = math.asin(min(radius / math.sqrt(rx * rx + ry * ry), 1.0))
                s1, c1, s2, c2 = _spans(_bearing(rx, ry, ch, sh), half, fov, beams)
            for i in range(c1 + c2):
                k = _beam(s1, c1, s2, i, beams)
                dx, dy = _direction(ch, sh, cos_off, sin_off, k)
                out[b, k] = min(out[b, k], _disc_hit(dx, dy, rx, ry, radius))
        for e in range(starts.shape[0]):
            ax, ay = starts[e, 0] - ox, starts[e, 1] - oy
            ex, ey = ends[e, 0] - starts[e, 0], ends[e, 1] - starts[e, 1]
            bx, by = ax + ex, ay + ey
            s1, c1, s2, c2 = 0, beams, 0, 0  # from (nearly) on the edge's line through it, any beam may meet it
            if abs(ax * by - ay * bx) > 1e-9 * math.sqrt(ex * ex + ey * ey):
                # The edge's angle seen from the robot, from its start's bearing to its end's (signed).
                span = math.atan2(ax * by - ay * bx, ax * bx + ay * by)
                s1, c1, s2, c2 = _spans(_wrap(_bearing(ax, ay, ch, sh) + span / 2), abs(span) / 2, fov, beams)
            for i in range(c1 + c2):
                k = _beam(s1, c1, s2, i, beams)
                dx, dy = _direction(ch, sh, cos_off, sin_off, k)
                out[b, k] = min(out[b, k], _segment_hit(dx, dy, ax, ay, ex, ey))
        _returns(b, errors, seed, step, out)


@numba.njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def _returns(b, errors, seed, step, out):
    """Row b's distances as the LiDAR reports them (``sgnav.sim.lidar.scan``): no return beyond range,
    Gaussian noise clipped to [0, range], dropout; only a beam that returns draws."""
    view_range, noise, dropout = errors[0], errors[1], errors[2]
    key = draw_key(seed[b], step[b])
    for k in range(out.shape[1]):
        t = out[b, k]
        if not t <= view_range:
            out[b, k] = view_range
            continue
        if noise > 0:
            # Box-Muller's first normal, as ``sgnav.sim.draws.normal_pair``
            r = np.sqrt(-2 * math.log(draw(key, np.uint64(3 * k))))
            z = r * math.cos(2 * math.pi * draw(key, np.uint64(3 * k + 1)))
            t = min(max(t + noise * z, 0.0), view_range)
        if dropout > 0 and draw(key, np.uint64(3 * k + 2)) < dropout:
            t = view_range
        out[b, k] = t


def scan_beams(
    robot_pos: np.ndarray,
    heading: np.ndarray,
    human_pos: np.ndarray,
    human_radius: np.ndarray,
    starts: np.ndarray,
    ends: np.ndarray,
    offsets: np.ndarray,
    fov: float,
    errors: tuple[float, float, float],
    seed: np.ndarray,
    step: np.ndarray,
) -> np.ndarray:
    """Distance along each beam to the first disc or edge [B, R] (m), float64, as the LiDAR reports it.

    ``robot_pos`` [B, 2], ``heading`` [B] (rad), ``human_pos`` [B, N, 2], ``human_radius`` [B, N],
    ``starts``, ``ends`` [E, 2] (m), ``offsets`` [R] (rad, from the heading: ``sgnav.sim.lidar.beam_angles``
    of a scan over ``fov``); ``errors`` (range m, noise m, dropout) with ``seed``, ``step`` [B] (int64) keying
    the draws. On torch's thread count.
    """
    f64 = [np.ascontiguousarray(a, dtype=np.float64) for a in (robot_pos, heading, human_pos, human_radius,
                                                               starts, ends, offsets)]  # fmt: skip
    b = f64[0].shape[0]
    out = np.empty((b, f64[6].shape[0]))
    offsets = f64.pop()
    keys = [np.ascontiguousarray(k, dtype=np.int64).view(np.uint64) for k in (seed, step)]
    on_threads(threads_for(b, MIN_SCANS_PER_THREAD), _scan, *f64, np.cos(offsets), np.sin(offsets), float(fov),
               np.array(errors, dtype=np.float64), *keys, out)  # fmt: skip
    return out
