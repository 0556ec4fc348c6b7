"""What the robot's sensor reports (``sgnav.sim.sensor``), compiled for the CPU with numba, episodes in
parallel: range, field of view, occlusion, dropout and noise in one pass per episode, without the tensor
path's [B, N, N] and [B, N, E] intermediates, with its operations in its order."""

from __future__ import annotations

import math

import numba
import numpy as np

from sgnav.sim.draws import draw, draw_key
from sgnav.sim.segment_kernel import segment_distance
from sgnav.sim.threads import on_threads, threads_for

# A launch over fewer episodes per thread costs more than it saves.
MIN_SCENES_PER_THREAD = 64
# The draws per human: two pairs for the normals of position and velocity, one for dropout.
_STREAMS = 5
# How far past cos(fov / 2) a bearing's cosine decides the field of view alone, and the distance (m) under
# which it never does (the tensor path's test of the wrapped bearing then).
_VIEW_MARGIN = 1e-6
_TINY = 1e-150


@numba.njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def _in_view(rx, ry, dist, heading, ch, sh, fov, cos_half):
    """Whether (rx, ry) (m from the robot, ``dist`` away) lies within ``fov`` (rad, under 2 pi) of the
    heading (rad; ``ch``, ``sh`` its cosine and sine, ``cos_half`` that of fov / 2): the tensor path's test
    of the wrapped bearing, which only a human near the field's edges needs. Elsewhere the cosine of the
    bearing decides alike: it is past cos(fov / 2) by ``_VIEW_MARGIN``, and two cosines differ by no more
    than their angles do, while the rounding of either test is some 1e-15."""
    if dist > _TINY:
        along = rx * ch + ry * sh
        if along >= (cos_half + _VIEW_MARGIN) * dist:
            return True
        if along <= (cos_half - _VIEW_MARGIN) * dist:
            return False
    off = math.atan2(ry, rx) - heading
    off = math.atan2(math.sin(off), math.cos(off))
    return abs(off) <= fov / 2


@numba.njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def _visible(b, j, robot_pos, heading, human_pos, human_radius, starts, ends, fov, view_range, occlusion, view):
    """Whether the sensor of episode b sees human j (``sgnav.sim.sensor.visible``); ``view``: the cosine and
    sine of its heading and the cosine of fov / 2."""
    n = human_pos.shape[1]
    ox, oy = robot_pos[b, 0], robot_pos[b, 1]
    rx, ry = human_pos[b, j, 0] - ox, human_pos[b, j, 1] - oy
    dist = np.sqrt(rx * rx + ry * ry)
    if not dist <= view_range:
        return False
    if fov < 2 * math.pi and not _in_view(rx, ry, dist, heading[b], view[0], view[1], fov, view[2]):
        return False
    if not occlusion:
        return True
    if n > 1:
        seg_sq = max(rx * rx + ry * ry, 1e-12)
        for i in range(n):
            if i == j:
                continue
            qx, qy = human_pos[b, i, 0] - ox, human_pos[b, i, 1] - oy
            u = min(max((qx * rx + qy * ry) / seg_sq, 0.0), 1.0)
            gx, gy = qx - u * rx, qy - u * ry
            if np.sqrt(gx * gx + gy * gy) < human_radius[b, i] and np.sqrt(qx * qx + qy * qy) < dist:
                return False
    hx, hy = human_pos[b, j, 0], human_pos[b, j, 1]
    for e in range(starts.shape[0]):
        if segment_distance(ox, oy, hx, hy, starts[e, 0], starts[e, 1], ends[e, 0], ends[e, 1]) <= 0:
            return False
    return True


@numba.njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def _sense_row(b, robot_pos, heading, human_pos, human_radius, present, starts, ends, seed, step, params, occlusion,
               states, mask):  # fmt: skip
    """Episode b's mask and reported states (``sgnav.sim.sensor.observe``), ``states`` noised in place."""
    fov, view_range, position_noise, velocity_noise, dropout = params[0], params[1], params[2], params[3], params[4]
    noisy = position_noise > 0 or velocity_noise > 0
    as_obs = states.dtype.type
    key = draw_key(seed[b], step[b])
    view = (1.0, 0.0, -1.0)  # unread where the field of view is whole
    if fov < 2 * math.pi:
        view = (math.cos(heading[b]), math.sin(heading[b]), math.cos(fov / 2))
    for j in range(human_pos.shape[1]):
        seen = present[b, j] and _visible(
            b, j, robot_pos, heading, human_pos, human_radius, starts, ends, fov, view_range, occlusion, view
        )
        base = np.uint64(j * _STREAMS)
        if seen and dropout > 0:
            seen = draw(key, base + np.uint64(4)) >= dropout
        mask[b, j] = seen
        if not seen:
            for k in range(5):
                states[b, j, k] = 0
            continue
        if noisy:
            # Box-Muller, as ``sgnav.sim.draws.normal_pair``: two pairs of uniforms, four standard normals.
            r = np.sqrt(-2 * math.log(draw(key, base)))
            angle = 2 * math.pi * draw(key, base + np.uint64(1))
            states[b, j, 0] += as_obs(position_noise) * as_obs(r * math.cos(angle))
            states[b, j, 1] += as_obs(position_noise) * as_obs(r * math.sin(angle))
            r = np.sqrt(-2 * math.log(draw(key, base + np.uint64(2))))
            angle = 2 * math.pi * draw(key, base + np.uint64(3))
            states[b, j, 2] += as_obs(velocity_noise) * as_obs(r * math.cos(angle))
            states[b, j, 3] += as_obs(velocity_noise) * as_obs(r * math.sin(angle))


@numba.njit(cache=True, error_model="numpy", _nrt=False)
def _sense(robot_pos, heading, human_pos, human_radius, present, starts, ends, seed, step, params, occlusion,
           states, mask):  # fmt: skip
    for b in range(robot_pos.shape[0]):
        _sense_row(b, robot_pos, heading, human_pos, human_radius, present, starts, ends, seed, step, params,
                   occlusion, states, mask)  # fmt: skip


@numba.njit(cache=True, error_model="numpy", _nrt=False, parallel=True)
def _sense_parallel(robot_pos, heading, human_pos, human_radius, present, starts, ends, seed, step, params, occlusion,
                    states, mask):  # fmt: skip
    for b in numba.prange(robot_pos.shape[0]):
        _sense_row(b, robot_pos, heading, human_pos, human_radius, present, starts, ends, seed, step, params,
                   occlusion, states, mask)  # fmt: skip


def sense_scenes(
    params: np.ndarray,
    occlusion: bool,
    robot_pos: np.ndarray,
    heading: np.ndarray,
    human_pos: np.ndarray,
    human_radius: np.ndarray,
    present: np.ndarray,
    starts: np.ndarray,
    ends: np.ndarray,
    seed: np.ndarray,
    step: np.ndarray,
    states: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    """The humans as the sensor reports them: (states [B, N, 5], mask [B, N] bool), new arrays.

    ``params`` (fov rad, range m, position noise m, velocity noise m/s, dropout); ``robot_pos`` [B, 2],
    ``heading`` [B], ``human_pos`` [B, N, 2], ``human_radius`` [B, N] (float64 state, m, rad);
    ``present`` [B, N] (bool: padding is never seen); ``starts``, ``ends`` [E, 2] the edges that occlude;
    ``seed``, ``step`` [B] (int64) key the draws; ``states`` [B, N, 5] the true states in the observation's
    dtype (float32 or float64). Parallel over episodes on torch's thread count.
    """
    out = np.array(states, copy=True, order="C")
    mask = np.empty(present.shape, dtype=np.bool_)
    f64 = [np.ascontiguousarray(a, dtype=np.float64) for a in (robot_pos, heading, human_pos, human_radius,
                                                               starts, ends, params)]  # fmt: skip
    keys = [np.ascontiguousarray(a, dtype=np.int64).view(np.uint64) for a in (seed, step)]
    args = (*f64[:4], np.ascontiguousarray(present, dtype=np.bool_), f64[4], f64[5], *keys, f64[6], bool(occlusion),
            out, mask)  # fmt: skip
    threads = threads_for(out.shape[0], MIN_SCENES_PER_THREAD)
    if threads == 1:
        _sense(*args)
    else:
        on_threads(threads, _sense_parallel, *args)
    return out, mask
