"""A corridor with two-way flow: the robot's line between two walls, humans walking it both ways.

The walls are segments at x = +-passage_width / 2 along the square (|y| <= square_width / 2). Each human
starts anywhere inside (|y| <= circle_radius), picks a way (+y or -y, even odds) and walks to a point
inside the corridor past the robot's start or goal on that side (circle_radius <= |y| <=
square_width / 2); a straight line between two points inside stays inside, so only the crowd makes a
human touch a wall. The placement keeps starts and goals off the walls; the candidates are parallel
traffic's, in a lane as wide as the corridor.
"""

from __future__ import annotations

from sgnav.sim.scenes.layout import Geometry, Polygon
from sgnav.sim.scenes.parallel_traffic import candidate

__all__ = ["NAME", "candidate", "walls"]

NAME = "corridor"


def walls(g: Geometry) -> tuple[Polygon, ...]:
    """The corridor's two walls, 2-vertex segments (m)."""
    x, y = g.passage_width / 2, g.square_width / 2
    return (((-x, -y), (-x, y)), ((x, -y), (x, y)))
