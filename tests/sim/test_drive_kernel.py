"""The compiled kinematics against ``clip_command`` and ``move`` on random commands, beyond the limits too."""

from __future__ import annotations

import math

import numpy as np
import pytest
import torch

from sgnav.sim.drive import KINEMATICS, DriveConfig, clip_command, command_bounds, move
from sgnav.sim.drive_kernel import DIFF_DRIVE, HOLONOMIC, UNICYCLE, drive_scenes

f64 = torch.float64
DT, V_PREF = 0.25, 1.0


def test_the_codes_are_the_kinematics_order():
    assert [KINEMATICS[c] for c in (HOLONOMIC, UNICYCLE, DIFF_DRIVE)] == ["holonomic", "unicycle", "diff_drive"]


@pytest.mark.parametrize("kind", ["unicycle", "diff_drive"])
def test_the_compiled_drive_moves_as_move_does(kind):
    cfg = DriveConfig(kind)
    gen = torch.Generator().manual_seed(0)
    command = torch.rand(500, 2, generator=gen, dtype=f64) * 4 - 2  # many beyond the limits
    command[:50, 1] = command[:50, 0]  # a differential drive's straight lines (no turning)
    heading = torch.rand(500, generator=gen, dtype=f64) * 2 * math.pi - math.pi
    vel, new = move(cfg, heading, clip_command(cfg, command, V_PREF), DT)
    (lo0, lo1), (hi0, hi1) = command_bounds(cfg, V_PREF)
    params = np.array([cfg.wheel_base, DT, lo0, lo1, hi0, hi1])
    got_heading = heading.numpy().copy()
    got = drive_scenes(KINEMATICS.index(kind), params, True, got_heading, command.numpy())
    np.testing.assert_allclose(got, vel.numpy(), rtol=0, atol=1e-12)
    np.testing.assert_allclose(got_heading, new.numpy(), rtol=0, atol=1e-12)


def test_a_holonomic_command_is_taken_as_it_is_and_a_directional_sensor_faces_it():
    command = np.array([[0.0, 2.0], [0.0, 0.0], [-0.5, -0.5]])
    heading = np.array([0.3, 0.3, 0.3])
    vel = drive_scenes(HOLONOMIC, np.zeros(6), True, heading, command)
    assert np.array_equal(vel, command)  # not clipped: the env clips a holonomic command
    np.testing.assert_allclose(heading, [math.pi / 2, 0.3, -3 * math.pi / 4])  # standing still keeps the heading
    still = np.array([0.3, 0.3, 0.3])
    drive_scenes(HOLONOMIC, np.zeros(6), False, still, command)
    assert (still == 0.3).all()
