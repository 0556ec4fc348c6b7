"""Parallel traffic: humans walk along the robot's line, both ways, in an open lane.

Each human starts anywhere in the lane (|x| <= passage_width / 2, |y| <= circle_radius), picks a way
(+y or -y, even odds) and walks to a point of the lane past the robot's start or goal at that end
(circle_radius <= |y| <= square_width / 2), so the robot meets some head-on and is overtaken by, or
overtakes, the others. No walls.
"""

from __future__ import annotations

import numba

from sgnav.sim.scene_kernel import uniform
from sgnav.sim.scenes.layout import CIRCLE_RADIUS, PASSAGE_WIDTH, SQUARE_WIDTH, Geometry, Polygon

NAME = "parallel_traffic"


def walls(g: Geometry) -> tuple[Polygon, ...]:
    """None: the lane is open."""
    return ()


@numba.njit(cache=True, _nrt=False)
def candidate(mt, at, g):
    """One human's candidate (start x, start y, goal x, goal y) (m)."""
    half, r = g[PASSAGE_WIDTH] / 2, g[CIRCLE_RADIUS]
    sx = (2 * uniform(mt, at) - 1) * half
    sy = (2 * uniform(mt, at) - 1) * r
    gx = (2 * uniform(mt, at) - 1) * half
    way = 1.0 if uniform(mt, at) < 0.5 else -1.0
    gy = way * (r + uniform(mt, at) * (g[SQUARE_WIDTH] / 2 - r))
    return sx, sy, gx, gy
