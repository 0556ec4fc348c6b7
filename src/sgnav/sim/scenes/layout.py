"""What a scenario module is: the geometry keys it reads, and the walls and candidate humans it gives.

A scenario module (``sgnav.sim.scenes.<name>``, VMAS-style: one small file each) defines ``NAME``,
``walls(geometry)`` (its static polygons, as RVO2's ``addObstacle`` takes them) and
``candidates(rng, count, geometry)``, ``count`` candidate (start, goal) pairs for one human, drawn from
the episode's generator. ``sgnav.sim.scenes.placement`` turns them into a crowd by rejection, as
CrowdNav places its humans. In every scenario the robot goes from (0, -circle_radius) to
(0, circle_radius), as in CrowdNav's.
"""

from __future__ import annotations

from dataclasses import dataclass

Point = tuple[float, float]
Polygon = tuple[Point, ...]


@dataclass(frozen=True)
class Geometry:
    """The lengths a scenario reads (m)."""

    circle_radius: float
    """The robot's start and goal are (0, -r) and (0, r)."""
    square_width: float
    """The side of the square the humans walk in, centred on the origin."""
    passage_width: float
    """The width of a traffic lane or a corridor, or a doorway's gap."""


def direction(u: object) -> object:
    """-1 or +1 from uniforms in [0, 1) (numpy arrays): the way a human walks along an axis."""
    return 2.0 * (u < 0.5) - 1.0
