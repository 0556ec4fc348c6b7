"""A per-scene numpy LiDAR, as a user would write one: a loop over the beams, each cast against every
disc and edge of one scene. The reference ``sgnav.sim.lidar`` is tested against and the bench
(``sgnav.bench``) times the batched scan beside; noise-free (the errors are the same draws either way)."""

from __future__ import annotations

import math

import numpy as np


def scan_scene(
    robot_pos: np.ndarray,
    heading: float,
    human_pos: np.ndarray,
    human_radius: np.ndarray,
    starts: np.ndarray,
    ends: np.ndarray,
    beams: int,
    fov: float,
    max_range: float,
) -> np.ndarray:
    """One scene's ranges [beams] (m): ``robot_pos`` [2], ``heading`` (rad), humans [N, 2] and [N] (m),
    edges [E, 2] -> [E, 2] (m); beam k at ``heading - fov / 2 + fov * (k + 0.5) / beams``."""
    out = np.full(beams, max_range)
    edge = ends - starts
    for k in range(beams):
        angle = heading - fov / 2 + fov * (k + 0.5) / beams
        d = np.array([math.cos(angle), math.sin(angle)])
        best = math.inf
        if len(human_pos):
            # |robot + t d - c|^2 = r^2, the smaller root; from inside a disc the beam stops at once.
            rel = human_pos - robot_pos
            b = rel @ d
            c = np.einsum("nc,nc->n", rel, rel) - human_radius**2
            disc = b * b - c
            t = np.where(c <= 0, 0.0, b - np.sqrt(np.maximum(disc, 0.0)))
            t = t[(disc >= 0) & (t >= 0)]
            if t.size:
                best = min(best, float(t.min()))
        if len(starts):
            # robot + t d = start + s edge as a 2x2 system [d, -edge] (t, s) = start - robot.
            det = -d[0] * edge[:, 1] + d[1] * edge[:, 0]
            ok = np.abs(det) > 1e-12
            rhs = starts - robot_pos
            det_safe = np.where(ok, det, 1.0)
            t = (-rhs[:, 0] * edge[:, 1] + rhs[:, 1] * edge[:, 0]) / det_safe
            s = (d[0] * rhs[:, 1] - d[1] * rhs[:, 0]) / det_safe
            t = t[ok & (t >= 0) & (s >= 0) & (s <= 1)]
            if t.size:
                best = min(best, float(t.min()))
        if best <= max_range:
            out[k] = best
    return out
