"""The robot's kinematics (``sgnav.sim.drive``: ``clip_command`` then ``move``) compiled for the CPU with
numba: one pass over the episodes, the heading updated in place. Its sines and cosines are the C
library's where the tensor path's are torch's own, so the two agree to a few units in the last place."""

from __future__ import annotations

import math

import numba
import numpy as np

HOLONOMIC, UNICYCLE, DIFF_DRIVE = 0, 1, 2
"""Codes of ``sgnav.sim.drive.KINEMATICS``, in its order."""


@numba.njit(cache=True, error_model="numpy", _nrt=False)
def _drive(kind, params, directional, heading, command, vel):
    wheel_base, dt, lo0, lo1, hi0, hi1 = params[0], params[1], params[2], params[3], params[4], params[5]
    for b in range(command.shape[0]):
        c0, c1 = command[b, 0], command[b, 1]
        if kind == HOLONOMIC:
            # taken as it is; a directional sensor faces where the robot moves
            vel[b, 0], vel[b, 1] = c0, c1
            if directional and np.sqrt(c0 * c0 + c1 * c1) > 0:
                heading[b] = math.atan2(c1, c0)
            continue
        c0, c1 = min(max(c0, lo0), hi0), min(max(c1, lo1), hi1)
        old = heading[b]
        if kind == UNICYCLE:
            new = old + c1
            vel[b, 0], vel[b, 1] = c0 * math.cos(new), c0 * math.sin(new)
        else:
            v = (c0 + c1) / 2
            w = (c1 - c0) / wheel_base
            new = old + w * dt
            if abs(w) > 1e-9:
                # the arc's end, (v / w) (sin new - sin old, cos old - cos new), over the step
                r = v / w
                vel[b, 0] = r * (math.sin(new) - math.sin(old)) / dt
                vel[b, 1] = r * (math.cos(old) - math.cos(new)) / dt
            else:
                vel[b, 0], vel[b, 1] = v * dt * math.cos(old) / dt, v * dt * math.sin(old) / dt
        heading[b] = math.atan2(math.sin(new), math.cos(new))


def drive_scenes(
    kind: int, params: np.ndarray, directional: bool, heading: np.ndarray, command: np.ndarray
) -> np.ndarray:
    """The world velocities [B, 2] (m/s) of commands [B, 2] (float64) from headings [B] (rad, updated in
    place to the step's end); ``kind`` a code of this module, ``params`` (wheel base m, time step s, the
    command box ``sgnav.sim.drive.command_bounds``: low_0, low_1, high_0, high_1); ``directional``: a
    holonomic robot then faces where it moves."""
    vel = np.empty_like(command)
    _drive(kind, params, directional, heading, command, vel)
    return vel
