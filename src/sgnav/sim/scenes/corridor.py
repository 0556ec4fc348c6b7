"""A corridor with two-way flow: the robot's line between two walls, humans walking it both ways.

The walls are segments at x = +-passage_width / 2 along the square (|y| <= square_width / 2). Each human
starts anywhere inside (|y| <= circle_radius), picks a way (+y or -y, even odds) and walks to a point
inside the corridor past the robot's start or goal on that side (circle_radius <= |y| <=
square_width / 2); a straight line between two points inside stays inside, so only the crowd makes a
human touch a wall. The placement keeps starts and goals off the walls.
"""

from __future__ import annotations

import numba

from sgnav.sim.scene_kernel import uniform
from sgnav.sim.scenes.layout import CIRCLE_RADIUS, PASSAGE_WIDTH, SQUARE_WIDTH, Geometry, Polygon

NAME = "corridor"


def walls(g: Geometry) -> tuple[Polygon, ...]:
    """The corridor's two walls, 2-vertex segments (m)."""
    x, y = g.passage_width / 2, g.square_width / 2
    return (((-x, -y), (-x, y)), ((x, -y), (x, y)))


@numba.njit(cache=True)
def candidate(mt, at, g):
    """One human's candidate (start x, start y, goal x, goal y) (m)."""
    half, r = g[PASSAGE_WIDTH] / 2, g[CIRCLE_RADIUS]
    sx = (2 * uniform(mt, at) - 1) * half
    sy = (2 * uniform(mt, at) - 1) * r
    gx = (2 * uniform(mt, at) - 1) * half
    way = 1.0 if uniform(mt, at) < 0.5 else -1.0
    gy = way * (r + uniform(mt, at) * (g[SQUARE_WIDTH] / 2 - r))
    return sx, sy, gx, gy
