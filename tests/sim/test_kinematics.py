"""CrowdNav's action set, the continuous closest approach and the segment distance."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
import torch

from sgnav.sim.kinematics import action_velocities, closest_approach, preferred_velocity, segment_distance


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


def _dist(p0, p1, q0, q1):
    return float(segment_distance(*(torch.tensor(p, dtype=torch.float64) for p in (p0, p1, q0, q1))))


@pytest.mark.parametrize(
    "p0, p1, q0, q1, expected",
    [
        ((0, 0), (2, 2), (0, 2), (2, 0), 0.0),  # crossing
        ((0, 0), (2, 0), (0, 1), (2, 1), 1.0),  # parallel, 1 m apart
        ((0, 0), (1, 0), (3, -1), (3, 1), 2.0),  # an endpoint to the other's interior
        ((0, 0), (0, 0), (-1, 2), (1, 2), 2.0),  # a robot standing still
        ((0, 0), (1, 1), (1, 1), (2, 0), 0.0),  # sharing an endpoint
        ((0, 0), (2, 0), (1, 0), (3, 0), 0.0),  # collinear, overlapping
        ((0, 0), (1, 0), (2.5, 0), (3, 0), 1.5),  # collinear, apart
        ((0, 0), (3, 4), (6, 0), (6, 8), 3.0),  # skew: the end (3, 4) to the line x = 6
    ],
)
def test_segment_distance_hand_cases(p0, p1, q0, q1, expected):
    assert _dist(p0, p1, q0, q1) == pytest.approx(expected, abs=1e-12)
    assert _dist(q1, q0, p1, p0) == pytest.approx(expected, abs=1e-12)  # symmetric, direction-free


def test_segment_distance_is_the_smallest_over_both_segments():
    rng = np.random.default_rng(0)
    u = np.linspace(0.0, 1.0, 801)[:, None]
    for _ in range(40):
        p0, p1, q0, q1 = rng.uniform(-2, 2, (4, 2))
        p, q = p0 + u * (p1 - p0), q0 + u * (q1 - q0)
        sampled = np.linalg.norm(p[:, None] - q[None], axis=-1).min()
        exact = _dist(p0, p1, q0, q1)
        step = (np.linalg.norm(p1 - p0) + np.linalg.norm(q1 - q0)) / 800
        assert exact <= sampled + 1e-12 and sampled - exact <= step
