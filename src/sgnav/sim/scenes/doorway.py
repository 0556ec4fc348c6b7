"""A doorway (bottleneck): a wall across the robot's line with one gap, humans going through both ways.

The wall lies on y = 0 across the square (|x| <= square_width / 2) with a gap of passage_width centred on
the robot's line: two segments. Each human starts on one side (even odds), at least half the gap from
the wall (passage_width / 2 <= |y| <= circle_radius, |x| <= circle_radius), and heads for the point
opposite it through the door's centre, (-x, -y), so the humans' straight lines all meet in the gap.
"""

from __future__ import annotations

import numpy as np

from sgnav.sim.scenes.layout import Geometry, Polygon, direction

NAME = "doorway"


def walls(g: Geometry) -> tuple[Polygon, ...]:
    """The wall on both sides of the gap, 2-vertex segments (m)."""
    gap, end = g.passage_width / 2, g.square_width / 2
    return (((-end, 0.0), (-gap, 0.0)), ((gap, 0.0), (end, 0.0)))


def candidates(rng: np.random.Generator, count: int, g: Geometry) -> tuple[np.ndarray, np.ndarray]:
    """``count`` candidate starts and goals [count, 2] (m) of one human."""
    u = rng.random((count, 3))
    lo, hi = g.passage_width / 2, g.circle_radius
    start = np.stack([(2 * u[:, 0] - 1) * hi, direction(u[:, 1]) * (lo + u[:, 2] * (hi - lo))], -1)
    return start, -start
