"""CrowdNav's action set and the continuous closest approach."""

from __future__ import annotations

import itertools
import math

import numpy as np
import torch

from sgnav.sim.kinematics import action_velocities, closest_approach, preferred_velocity


def test_actions_follow_crowdnavs_order_and_speeds():
    actions = action_velocities(1.0, dtype=torch.float64).numpy()
    speeds = [(np.exp((i + 1) / 5) - 1) / (np.e - 1) for i in range(5)]
    rotations = np.linspace(0, 2 * np.pi, 16, endpoint=False)
    expected = [(0.0, 0.0)] + [(s * np.cos(r), s * np.sin(r)) for r, s in itertools.product(rotations, speeds)]
    assert actions.shape == (81, 2)
    np.testing.assert_allclose(actions, expected, atol=1e-12)
    np.testing.assert_allclose(np.linalg.norm(actions[1:6], axis=1), [0.1289, 0.2862, 0.4785, 0.7132, 1.0], atol=1e-4)


def test_closest_approach_catches_a_pass_through_inside_the_step():
    # Starts 1 m to the left, ends 1 m to the right: both end points are far, the middle is at 0.
    d = closest_approach(torch.tensor([[-1.0, 0.0]]), torch.tensor([[8.0, 0.0]]), 0.25)
    assert float(d) == 0.0
    d = closest_approach(torch.tensor([[-1.0, 0.5]]), torch.tensor([[8.0, 0.0]]), 0.25)
    assert math.isclose(float(d), 0.5, rel_tol=1e-6)


def test_closest_approach_end_points_and_standing_still():
    d = closest_approach(torch.tensor([[3.0, 4.0], [1.0, 0.0]]), torch.tensor([[0.0, 0.0], [4.0, 0.0]]), 0.25)
    torch.testing.assert_close(d, torch.tensor([5.0, 1.0]))


def test_preferred_velocity_is_unit_far_and_raw_near():
    pos = torch.tensor([[0.0, 0.0], [0.0, 0.0]])
    goal = torch.tensor([[3.0, 4.0], [0.3, 0.4]])
    torch.testing.assert_close(preferred_velocity(pos, goal), torch.tensor([[0.6, 0.8], [0.3, 0.4]]))
