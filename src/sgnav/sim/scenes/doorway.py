"""A doorway (bottleneck): a wall across the robot's line with one gap, humans going through both ways.

The wall lies on y = 0 across the square (|x| <= square_width / 2) with a gap of passage_width centred on
the robot's line: two segments. Each human starts on one side (even odds), at least half the gap from
the wall (passage_width / 2 <= |y| <= circle_radius, |x| <= circle_radius), and heads for the point
opposite it through the door's centre, (-x, -y), so the humans' straight lines all meet in the gap.
"""

from __future__ import annotations

import numba

from sgnav.sim.scene_kernel import uniform
from sgnav.sim.scenes.layout import CIRCLE_RADIUS, PASSAGE_WIDTH, Geometry, Polygon

NAME = "doorway"


def walls(g: Geometry) -> tuple[Polygon, ...]:
    """The wall on both sides of the gap, 2-vertex segments (m)."""
    gap, end = g.passage_width / 2, g.square_width / 2
    return (((-end, 0.0), (-gap, 0.0)), ((gap, 0.0), (end, 0.0)))


@numba.njit(cache=True, _nrt=False)
def candidate(mt, at, g):
    """One human's candidate (start x, start y, goal x, goal y) (m)."""
    lo, hi = g[PASSAGE_WIDTH] / 2, g[CIRCLE_RADIUS]
    sx = (2 * uniform(mt, at) - 1) * hi
    side = 1.0 if uniform(mt, at) < 0.5 else -1.0
    sy = side * (lo + uniform(mt, at) * (hi - lo))
    return sx, sy, -sx, -sy
