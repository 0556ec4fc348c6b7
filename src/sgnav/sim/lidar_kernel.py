"""The LiDAR's ray casting compiled for the CPU (numba, episodes in parallel): the first disc or edge
along each beam, as ``sgnav.sim.lidar.ray_disc`` and ``ray_segment`` compute it with tensors, without
their [B, objects, beams] intermediates."""

from __future__ import annotations

import math

import numba
import numpy as np

from sgnav.sim.threads import on_threads, threads_for

# A launch over fewer scans per thread costs more than it saves.
MIN_SCANS_PER_THREAD = 8


@numba.njit(cache=True, parallel=True, error_model="numpy")
def _cast(robot_pos, heading, human_pos, human_radius, starts, ends, offsets, out):
    for b in numba.prange(robot_pos.shape[0]):
        ox, oy = robot_pos[b, 0], robot_pos[b, 1]
        for k in range(offsets.shape[0]):
            angle = heading[b] + offsets[k]
            dx, dy = math.cos(angle), math.sin(angle)
            best = math.inf
            for j in range(human_pos.shape[1]):
                rx, ry = human_pos[b, j, 0] - ox, human_pos[b, j, 1] - oy
                along = rx * dx + ry * dy
                inside = rx * rx + ry * ry - human_radius[b, j] * human_radius[b, j]
                disc = along * along - inside
                if disc < 0:
                    continue
                t = 0.0 if inside <= 0 else along - math.sqrt(disc)
                if 0 <= t < best:
                    best = t
            for e in range(starts.shape[0]):
                ex, ey = ends[e, 0] - starts[e, 0], ends[e, 1] - starts[e, 1]
                wx, wy = starts[e, 0] - ox, starts[e, 1] - oy
                denom = dx * ey - dy * ex
                if abs(denom) <= 1e-12:
                    continue
                t = (wx * ey - wy * ex) / denom
                s = (wx * dy - wy * dx) / denom
                if t >= 0 and 0 <= s <= 1 and t < best:
                    best = t
            out[b, k] = best


def cast_beams(
    robot_pos: np.ndarray,
    heading: np.ndarray,
    human_pos: np.ndarray,
    human_radius: np.ndarray,
    starts: np.ndarray,
    ends: np.ndarray,
    offsets: np.ndarray,
) -> np.ndarray:
    """Distance along each beam to the first disc or edge [B, R] (m; inf where none), float64.

    ``robot_pos`` [B, 2], ``heading`` [B] (rad), ``human_pos`` [B, N, 2], ``human_radius`` [B, N],
    ``starts``, ``ends`` [E, 2] (m), ``offsets`` [R] (rad, from the heading); on torch's thread count.
    """
    f64 = [np.ascontiguousarray(a, dtype=np.float64) for a in (robot_pos, heading, human_pos, human_radius,
                                                               starts, ends, offsets)]  # fmt: skip
    out = np.empty((f64[0].shape[0], f64[6].shape[0]))
    on_threads(threads_for(out.shape[0], MIN_SCANS_PER_THREAD), _cast, *f64, out)
    return out
