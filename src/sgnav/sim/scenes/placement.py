"""Crowds of the scenario modules: rejection sampling as CrowdNav's, compiled, one stream per episode.

Human after human, candidates are drawn from the scenario module and the first that keeps CrowdNav's
distance (both radii plus the discomfort distance) from every earlier start, resp. goal, the robot's
included, and lies outside every polygon and at least its radius plus the discomfort distance from every
obstacle edge is taken. Episode ``seed`` draws from ``RandomState([seed, SALT])``'s stream alone
(``sgnav.sim.scene_kernel``), so its crowd does not depend on the batch; episodes run in parallel.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from types import ModuleType

import numba
import numpy as np

from sgnav.sim.scene_kernel import LANES, clear_of, draw_attributes, streams
from sgnav.sim.scenes.layout import Geometry, Polygon
from sgnav.sim.threads import keep_torch_threads

SALT = 0x5CE7E
"""Second word of every scenario module's seed: their streams differ from CrowdNav's and the diversity's."""


@dataclass(frozen=True)
class Crowd:
    """Where the humans of E episodes start and go, [E, N, 2] (m), and ``failed`` [E] (1 + the human that
    could not be placed, or 0). In ``uniform`` placement v_pref and radius are written in place."""

    pos: np.ndarray
    goal: np.ndarray
    failed: np.ndarray


def edge_arrays(polygons: Sequence[Polygon]) -> tuple[np.ndarray, np.ndarray, int]:
    """The polygons' edges [E, 4] (start x, y, end x, y; m), each edge's polygon [E] (-1 for a 2-vertex
    segment, which has no inside) and how many polygons have an inside."""
    edges, owner, closed = [], [], 0
    for polygon in polygons:
        v = np.asarray(polygon, dtype=np.float64)
        if len(v) == 2:
            edges.append(np.concatenate([v[0], v[1]]))
            owner.append(-1)
            continue
        for a, b in zip(v, np.roll(v, -1, 0), strict=True):
            edges.append(np.concatenate([a, b]))
            owner.append(closed)
        closed += 1
    return np.array(edges).reshape(-1, 4), np.array(owner, dtype=np.int64), closed


@numba.njit(cache=True, _nrt=False)
def _blocked(px, py, margin, edges, owner, inside):
    """Whether (px, py) lies inside a polygon or closer than ``margin`` to an obstacle edge."""
    inside[:] = False
    for e in range(edges.shape[0]):
        ax, ay, bx, by = edges[e, 0], edges[e, 1], edges[e, 2], edges[e, 3]
        abx, aby = bx - ax, by - ay
        t = min(max(((px - ax) * abx + (py - ay) * aby) / (abx * abx + aby * aby), 0.0), 1.0)
        dx, dy = px - (ax + t * abx), py - (ay + t * aby)
        if np.sqrt(dx * dx + dy * dy) < margin:
            return True
        # Even-odd rule: a ray to +x crosses a polygon's boundary an odd number of times from inside.
        if owner[e] >= 0 and (ay > py) != (by > py) and px < ax + (py - ay) * abx / aby:
            inside[owner[e]] = not inside[owner[e]]
    for c in range(inside.shape[0]):
        if inside[c]:
            return True
    return False


@numba.njit(parallel=True)
def _place(
    candidate, seeds, num_humans, g, uniform_mode, ranges, v_pref, radius, robot, discomfort, edges, owner, closed,
    max_tries, salt, pos, goal, failed,
):  # fmt: skip
    for block in numba.prange((seeds.shape[0] + LANES - 1) // LANES):
        lo = block * LANES
        mts, ats = streams(seeds, lo, salt)
        px_, py_ = np.empty(num_humans + 1), np.empty(num_humans + 1)
        gx_, gy_ = np.empty(num_humans + 1), np.empty(num_humans + 1)
        rad = np.empty(num_humans + 1)
        inside = np.zeros(max(closed, 1), np.bool_)
        for lane in range(mts.shape[1]):
            e, mt, at = lo + lane, mts[:, lane], ats[lane : lane + 1]
            px_[0], py_[0], gx_[0], gy_[0], rad[0] = robot[0], robot[1], robot[2], robot[3], robot[4]
            failed[e] = 0
            for h in range(num_humans):
                k = h + 1
                if uniform_mode:
                    draw_attributes(mt, at, ranges, v_pref, radius, e, h)
                r = radius[e, h]
                placed = False
                for _ in range(max_tries):
                    sx, sy, tx, ty = candidate(mt, at, g)
                    if not (
                        clear_of(sx, sy, px_, py_, rad, k, r, discomfort)
                        and clear_of(tx, ty, gx_, gy_, rad, k, r, discomfort)
                    ):
                        continue
                    if _blocked(sx, sy, r + discomfort, edges, owner, inside):
                        continue
                    if _blocked(tx, ty, r + discomfort, edges, owner, inside):
                        continue
                    px_[k], py_[k], gx_[k], gy_[k], rad[k] = sx, sy, tx, ty, r
                    placed = True
                    break
                if not placed:
                    failed[e] = k
                    break
                pos[e, h, 0], pos[e, h, 1], goal[e, h, 0], goal[e, h, 1] = px_[k], py_[k], gx_[k], gy_[k]


def place_crowd(
    module: ModuleType,
    seeds: Sequence[int],
    num_humans: int,
    geometry: Geometry,
    obstacles: Sequence[Polygon],
    robot: tuple[tuple[float, float], tuple[float, float], float],
    v_pref: np.ndarray,
    radius: np.ndarray,
    uniform_ranges: tuple[tuple[float, float], tuple[float, float]] | None,
    discomfort: float,
    max_tries: int,
) -> Crowd:
    """Place ``num_humans`` humans of scenario ``module`` in every episode ``seeds``.

    Args:
        robot: its start and goal (m) and radius (m).
        v_pref, radius: the humans' attributes [E, N] (m/s, m); overwritten with draws from the episode's
            stream, before each human is placed, when ``uniform_ranges`` gives the (low, high) ranges of
            v_pref and radius (CrowdNav's ``randomize_attributes``).
        discomfort: the extra distance kept between starts, goals and obstacles (m).
        max_tries: candidates per human before the episode is given up (``failed``).
    """
    seeds = np.asarray(seeds, dtype=np.int64).reshape(-1)
    e = seeds.size
    pos, goal = np.zeros((e, num_humans, 2)), np.zeros((e, num_humans, 2))
    failed = np.zeros(e, dtype=np.int64)
    if e:
        edges, owner, closed = edge_arrays(obstacles)
        ranges = np.array([*uniform_ranges[0], *uniform_ranges[1]] if uniform_ranges else [0.0] * 4)
        keep_torch_threads(
            _place, module.candidate, seeds, num_humans, geometry.array(), uniform_ranges is not None, ranges,
            v_pref, radius, np.array([*robot[0], *robot[1], robot[2]], dtype=np.float64), float(discomfort), edges,
            owner, closed, int(max_tries), SALT, pos, goal, failed,
        )  # fmt: skip
    return Crowd(pos, goal, failed)
