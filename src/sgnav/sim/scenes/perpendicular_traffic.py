"""Perpendicular traffic: humans cross the robot's line at right angles, from both sides.

Each human starts on one side (even odds) anywhere between the robot's line and the square's edge
(0 <= |x| <= square_width / 2) and along the robot's stretch (|y| <= circle_radius), and walks straight
across to the square's far edge (x = -+square_width / 2, the same y). No walls.
"""

from __future__ import annotations

import numba

from sgnav.sim.scene_kernel import uniform
from sgnav.sim.scenes.layout import CIRCLE_RADIUS, SQUARE_WIDTH, Geometry, Polygon

NAME = "perpendicular_traffic"


def walls(g: Geometry) -> tuple[Polygon, ...]:
    """None: the crossing is open."""
    return ()


@numba.njit(cache=True, _nrt=False)
def candidate(mt, at, g):
    """One human's candidate (start x, start y, goal x, goal y) (m)."""
    side = 1.0 if uniform(mt, at) < 0.5 else -1.0
    half = g[SQUARE_WIDTH] / 2
    sx = side * uniform(mt, at) * half
    y = (2 * uniform(mt, at) - 1) * g[CIRCLE_RADIUS]
    return sx, y, -side * half, y
