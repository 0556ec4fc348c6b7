"""A corridor with two-way flow: the robot's line between two walls, humans walking it both ways.

The walls are segments at x = +-passage_width / 2 along the square (|y| <= square_width / 2). Each human
starts anywhere inside (|y| <= circle_radius), picks a way (+y or -y, even odds) and walks to a point
inside the corridor past the robot's start or goal on that side (circle_radius <= |y| <=
square_width / 2); a straight line between two points inside stays inside, so only the crowd makes a
human touch a wall.
"""

from __future__ import annotations

import numpy as np

from sgnav.sim.scenes.layout import Geometry, Polygon, direction

NAME = "corridor"


def walls(g: Geometry) -> tuple[Polygon, ...]:
    """The corridor's two walls, 2-vertex segments (m)."""
    x, y = g.passage_width / 2, g.square_width / 2
    return (((-x, -y), (-x, y)), ((x, -y), (x, y)))


def candidates(rng: np.random.Generator, count: int, g: Geometry) -> tuple[np.ndarray, np.ndarray]:
    """``count`` candidate starts and goals [count, 2] (m); the placement keeps them off the walls."""
    u = rng.random((count, 5))
    half, r = g.passage_width / 2, g.circle_radius
    start = np.stack([(2 * u[:, 0] - 1) * half, (2 * u[:, 1] - 1) * r], -1)
    end = r + u[:, 4] * (g.square_width / 2 - r)
    goal = np.stack([(2 * u[:, 2] - 1) * half, direction(u[:, 3]) * end], -1)
    return start, goal
