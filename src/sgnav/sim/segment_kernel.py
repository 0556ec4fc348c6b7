"""Segment geometry compiled with numba, shared by the step and the sensor kernels: each function does
what its tensor twin in ``sgnav.sim.kinematics`` does, operation for operation, so both give the same
bits."""

from __future__ import annotations

import numba
import numpy as np


@numba.njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def point_segment(px, py, ax, ay, bx, by):
    """Distance (m) from (px, py) to the segment a -> b, as ``sgnav.sim.kinematics`` computes it."""
    abx, aby = bx - ax, by - ay
    seg_sq = abx * abx + aby * aby
    t = 0.0
    if seg_sq > 0:
        t = ((px - ax) * abx + (py - ay) * aby) / seg_sq
        t = min(max(t, 0.0), 1.0)
    dx, dy = px - (ax + t * abx), py - (ay + t * aby)
    return np.sqrt(dx * dx + dy * dy)


@numba.njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def orient(ax, ay, bx, by, cx, cy):
    """> 0 when c lies left of the line a -> b."""
    return (bx - ax) * (cy - ay) - (by - ay) * (cx - ax)


@numba.njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def segment_distance(ax, ay, bx, by, cx, cy, dx, dy):
    """``sgnav.sim.kinematics.segment_distance`` of the segments a -> b and c -> d, operation for operation."""
    if (orient(cx, cy, dx, dy, ax, ay) * orient(cx, cy, dx, dy, bx, by) < 0) and (
        orient(ax, ay, bx, by, cx, cy) * orient(ax, ay, bx, by, dx, dy) < 0
    ):
        return 0.0
    return min(
        min(point_segment(ax, ay, cx, cy, dx, dy), point_segment(bx, by, cx, cy, dx, dy)),
        min(point_segment(cx, cy, ax, ay, bx, by), point_segment(dx, dy, ax, ay, bx, by)),
    )
