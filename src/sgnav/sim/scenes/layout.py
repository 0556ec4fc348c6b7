"""What a scenario module is: the geometry keys it reads, and the walls and candidate humans it gives.

A scenario module (``sgnav.sim.scenes.<name>``, VMAS-style: one small file each) defines ``NAME``,
``walls(geometry)`` (its static polygons, as RVO2's ``addObstacle`` takes them) and ``candidate(mt, at,
g)``, one candidate (start x, start y, goal x, goal y) for one human, compiled with numba and drawn with
``sgnav.sim.scene_kernel.uniform`` from the episode's stream; ``g`` is ``Geometry.array()``.
``sgnav.sim.scenes.placement`` turns candidates into a crowd by rejection, as CrowdNav places its
humans. In every scenario the robot goes from (0, -circle_radius) to (0, circle_radius), as in CrowdNav's.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

Point = tuple[float, float]
Polygon = tuple[Point, ...]

CIRCLE_RADIUS, SQUARE_WIDTH, PASSAGE_WIDTH = range(3)
"""Indices of ``Geometry.array()``, what the compiled candidates read."""


@dataclass(frozen=True)
class Geometry:
    """The lengths a scenario reads (m)."""

    circle_radius: float
    """The robot's start and goal are (0, -r) and (0, r)."""
    square_width: float
    """The side of the square the humans walk in, centred on the origin."""
    passage_width: float
    """The width of a traffic lane or a corridor, or a doorway's gap."""

    def array(self) -> np.ndarray:
        """(circle_radius, square_width, passage_width), float64."""
        return np.array([self.circle_radius, self.square_width, self.passage_width], dtype=np.float64)
