"""Perpendicular traffic: humans cross the robot's line at right angles, from both sides.

Each human starts on one side (even odds) anywhere between the robot's line and the square's edge
(0 <= |x| <= square_width / 2) and along the robot's stretch (|y| <= circle_radius), and walks straight
across to the square's far edge (x = -+square_width / 2, the same y). No walls.
"""

from __future__ import annotations

import numpy as np

from sgnav.sim.scenes.layout import Geometry, Polygon, direction

NAME = "perpendicular_traffic"


def walls(g: Geometry) -> tuple[Polygon, ...]:
    """None: the crossing is open."""
    return ()


def candidates(rng: np.random.Generator, count: int, g: Geometry) -> tuple[np.ndarray, np.ndarray]:
    """``count`` candidate starts and goals [count, 2] (m) of one human."""
    u = rng.random((count, 3))
    side, half = direction(u[:, 0]), g.square_width / 2
    y = (2 * u[:, 2] - 1) * g.circle_radius
    start = np.stack([side * u[:, 1] * half, y], -1)
    goal = np.stack([-side * half, y], -1)
    return start, goal
