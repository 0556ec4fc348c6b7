"""Crowds of the scenario modules: rejection sampling as CrowdNav's, on one generator per episode.

Human after human, candidates are drawn from the scenario module and the first that keeps CrowdNav's
distance (both radii plus the discomfort distance) from every earlier start, resp. goal, the robot's
included, and at least its radius plus the discomfort distance from every obstacle is taken. Episode
``seed`` draws from ``numpy.random.default_rng([SALT, seed])`` alone, so its crowd does not depend on
the batch. Candidates come in blocks (one generator call per block, checked together); a block's
unused rest is discarded, which is still a pure function of the seed.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from types import ModuleType

import numpy as np

from sgnav.sim.obstacles import clearance
from sgnav.sim.scenes.layout import Geometry, Polygon

SALT = 0x5CE7E
"""First word of every scenario module's seed: their streams differ from CrowdNav's and the diversity's."""

BLOCK = 32
"""Candidates drawn and checked at once."""


@dataclass(frozen=True)
class Crowd:
    """Where the humans of E episodes start and go, [E, N, 2] (m), and ``failed`` [E] (1 + the human that
    could not be placed, or 0). In ``uniform`` placement v_pref and radius are written in place."""

    pos: np.ndarray
    goal: np.ndarray
    failed: np.ndarray


def _clear(points: np.ndarray, others: np.ndarray, radii: np.ndarray, margin: float) -> np.ndarray:
    """Whether each of ``points`` [C, 2] keeps ``radii + margin`` (m) from every one of ``others`` [K, 2]."""
    dist = np.linalg.norm(points[:, None] - others[None], axis=-1)
    return (dist >= radii[None] + margin).all(-1)


def place_crowd(
    module: ModuleType,
    seeds: Sequence[int],
    num_humans: int,
    geometry: Geometry,
    obstacles: Sequence[Polygon],
    robot: tuple[tuple[float, float], tuple[float, float], float],
    v_pref: np.ndarray,
    radius: np.ndarray,
    uniform: tuple[tuple[float, float], tuple[float, float]] | None,
    discomfort: float,
    max_tries: int,
) -> Crowd:
    """Place ``num_humans`` humans of scenario ``module`` in every episode ``seeds``.

    Args:
        robot: its start and goal (m) and radius (m).
        v_pref, radius: the humans' attributes [E, N] (m/s, m); overwritten with draws from the episode's
            generator, before each human is placed, when ``uniform`` gives the (low, high) ranges of
            v_pref and radius (CrowdNav's ``randomize_attributes``).
        discomfort: the extra distance kept between starts, goals and obstacles (m).
        max_tries: candidates per human before the episode is given up (``failed``).
    """
    e = len(seeds)
    pos, goal = np.zeros((e, num_humans, 2)), np.zeros((e, num_humans, 2))
    failed = np.zeros(e, dtype=np.int64)
    start0, goal0 = np.asarray([robot[0]], dtype=np.float64), np.asarray([robot[1]], dtype=np.float64)
    for row, seed in enumerate(seeds):
        rng = np.random.default_rng([SALT, int(seed)])
        starts, goals, radii = start0, goal0, np.array([robot[2]])
        for h in range(num_humans):
            if uniform is not None:
                (v_lo, v_hi), (r_lo, r_hi) = uniform
                v_pref[row, h] = rng.uniform(v_lo, v_hi)
                radius[row, h] = rng.uniform(r_lo, r_hi)
            margin = radius[row, h] + discomfort
            chosen, tries = None, 0
            while chosen is None and tries < max_tries:
                count = min(BLOCK, max_tries - tries)
                s, g = module.candidates(rng, count, geometry)
                ok = _clear(s, starts, radii, margin) & _clear(g, goals, radii, margin)
                if len(obstacles):
                    ok &= (clearance(s, obstacles) >= margin) & (clearance(g, obstacles) >= margin)
                hits = np.flatnonzero(ok)
                chosen = (s[hits[0]], g[hits[0]]) if hits.size else None
                tries += count
            if chosen is None:
                failed[row] = h + 1
                break
            pos[row, h], goal[row, h] = chosen
            starts, goals = np.vstack([starts, chosen[0]]), np.vstack([goals, chosen[1]])
            radii = np.append(radii, radius[row, h])
    return Crowd(pos, goal, failed)
