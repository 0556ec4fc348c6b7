"""Parallel traffic: humans walk along the robot's line, both ways, in an open lane.

Each human starts anywhere in the lane (|x| <= passage_width / 2, |y| <= circle_radius), picks a way
(+y or -y, even odds) and walks to a point of the lane past the robot's start or goal at that end
(circle_radius <= |y| <= square_width / 2), so the robot meets some head-on and is overtaken by, or
overtakes, the others. No walls.
"""

from __future__ import annotations

import numpy as np

from sgnav.sim.scenes.layout import Geometry, Polygon, direction

NAME = "parallel_traffic"


def walls(g: Geometry) -> tuple[Polygon, ...]:
    """None: the lane is open."""
    return ()


def candidates(rng: np.random.Generator, count: int, g: Geometry) -> tuple[np.ndarray, np.ndarray]:
    """``count`` candidate starts and goals [count, 2] (m) of one human."""
    u = rng.random((count, 5))
    half, r = g.passage_width / 2, g.circle_radius
    start = np.stack([(2 * u[:, 0] - 1) * half, (2 * u[:, 1] - 1) * r], -1)
    end = r + u[:, 4] * (g.square_width / 2 - r)
    goal = np.stack([(2 * u[:, 2] - 1) * half, direction(u[:, 3]) * end], -1)
    return start, goal
