"""The social metrics against hand-computed trajectories, and through a whole evaluation."""

from __future__ import annotations

import math

import numpy as np
import pytest
import torch
from tensordict.nn import TensorDictModule

from sgnav.envs import CrowdNavEnv
from sgnav.eval import compute_metrics, run_episodes
from sgnav.eval.social_metrics import FIELDS, SocialAccumulator, SocialRecords, time_to_collision
from sgnav.policies.orca_robot import LinearRobot
from sgnav.sim.rewards import Outcome

ROBOT_RADIUS = 0.3


def test_time_to_collision_hand_cases():
    rel_pos = torch.tensor([[5.0, 0.0], [5.0, 0.0], [0.5, 0.0], [5.0, 0.0], [5.0, 3.0], [3.0, 4.0]])
    rel_vel = torch.tensor([[-1.0, 0.0], [1.0, 0.0], [0.0, 0.0], [0.0, 0.0], [-1.0, 0.0], [-1.5, -2.0]])
    reach = torch.ones(6)
    ttc = time_to_collision(rel_pos, rel_vel, reach)
    # head-on: the 4 m gap closes at 1 m/s; receding, overlapping, standing, passing 3 m apart;
    # straight at it from 5 m at 2.5 m/s: (5 - 1) / 2.5 s.
    assert ttc.tolist() == pytest.approx([4.0, math.inf, 0.0, math.inf, math.inf, 1.6])


def _robot(pos, goal=(2.0, 0.0), vel=(0.0, 0.0)):
    return torch.tensor([[*goal, 1.0, *pos, *vel, ROBOT_RADIUS]], dtype=torch.float64)


def _human(pos, vel=(0.0, 0.0), radius=0.3):
    return torch.tensor([[[*pos, *vel, radius]]], dtype=torch.float64)


def _run(path, humans, success=True, dt=1.0, goal=(2.0, 0.0)):
    acc = SocialAccumulator(1, dt)
    for t in range(len(path) - 1):
        acc.step(_robot(path[t], goal), _robot(path[t + 1], goal), humans[t])
    return acc.finish(torch.tensor([0]), torch.tensor([success]))


def test_detour_has_the_hand_computed_spl_and_irregularity():
    # Up 1 m (heading at right angles to the goal), then 2 m along x (atan(1/2) off the goal's direction).
    far = _human((20.0, 20.0))
    m = _run([(0.0, 0.0), (0.0, 1.0), (2.0, 1.0)], [far, far])
    assert m["spl"][0] == pytest.approx(2.0 / 3.0)
    assert m["path_irregularity"][0] == pytest.approx((math.pi / 2 + math.atan(0.5)) / 3.0)
    assert math.isnan(m["jerk"][0]) and math.isnan(m["jerk_max"][0])  # two steps: no third difference
    failed = _run([(0.0, 0.0), (0.0, 1.0), (2.0, 1.0)], [far, far], success=False)
    assert failed["spl"][0] == 0.0


def test_a_stop_keeps_the_heading_and_steps_before_any_motion_add_nothing():
    far = _human((20.0, 20.0))
    # Stands still one step, moves 1 m up, stands still: the heading (0, 1) is pi/2 off the goal at (0, 1).
    m = _run([(0.0, 0.0), (0.0, 0.0), (0.0, 1.0), (0.0, 1.0)], [far] * 3)
    turn = math.pi / 2 + (math.pi / 2 + math.atan(0.5))
    assert m["path_irregularity"][0] == pytest.approx(turn / 1.0)


def test_jerk_is_the_third_difference_of_the_positions():
    # Steps of 1, 1, 2, 3 m in 0.5 s: velocities 2, 2, 4, 6 m/s, jerks |4 - 4 + 2| / 0.25 and |6 - 8 + 2| / 0.25.
    far = _human((50.0, 50.0))
    xs = [0.0, 1.0, 2.0, 4.0, 7.0]
    m = _run([(x, 0.0) for x in xs], [far] * 4, dt=0.5, goal=(10.0, 0.0))
    assert m["jerk"][0] == pytest.approx((8.0 + 0.0) / 2)
    assert m["jerk_max"][0] == pytest.approx(8.0)
    assert m["path_irregularity"][0] == pytest.approx(0.0, abs=1e-12)


def test_proxemic_zones_and_space_compliance_count_steps_by_the_closest_surface():
    # The robot stands at the origin; one human's surface gap after each step: 0.2, 0.48, 2.0, 4.0 m,
    # a farther human never counts.
    gaps = [0.2, 0.48, 2.0, 4.0]
    humans = [torch.cat((_human((g + 2 * ROBOT_RADIUS, 0.0)), _human((g + 3.0, 0.0))), dim=1) for g in gaps]
    m = _run([(0.0, 0.0)] * 5, humans)
    assert (m["intimate_share"][0], m["personal_share"][0], m["social_share"][0]) == pytest.approx((0.25, 0.25, 0.25))
    assert m["space_compliance"][0] == pytest.approx(0.5)  # 0.48 m is inside the 0.5 m personal space
    assert m["min_ttc"][0] == math.inf  # nobody moves


def test_min_ttc_is_the_smallest_over_steps_and_humans():
    # A human 3 m ahead closing at 1 m/s: 3 - 0.6 = 2.4 s, then 1.4 s after it stepped 1 m closer.
    h = [_human((3.0, 0.0), (-1.0, 0.0)), _human((2.0, 0.0), (-1.0, 0.0))]
    m = _run([(0.0, 0.0)] * 3, h)
    assert m["min_ttc"][0] == pytest.approx(1.4)


def test_finished_rows_start_afresh():
    acc = SocialAccumulator(2, 1.0)
    far = _human((20.0, 20.0)).expand(2, 1, 5)
    robot = lambda xs: torch.cat([_robot((x, 0.0)) for x in xs])  # noqa: E731
    acc.step(robot([0.0, 0.0]), robot([1.0, 0.0]), far)
    acc.finish(torch.tensor([0]), torch.tensor([True]))
    acc.step(robot([5.0, 1.0]), robot([6.0, 2.0]), far)
    m = acc.finish(torch.tensor([0, 1]), torch.tensor([True, True]))
    # Row 0's new episode started at x = 5 (its goal at x = 2 lies behind it): SPL 1, heading pi off the goal.
    assert m["spl"].tolist() == pytest.approx([1.0, 1.0])
    assert m["path_irregularity"].tolist() == pytest.approx([math.pi, 0.0])


def test_straight_run_without_humans_scores_perfectly():
    env = CrowdNavEnv(3, 0, seed=1000, action_type="velocity")
    policy = TensorDictModule(LinearRobot(), in_keys=["robot_state"], out_keys=["action"])
    rec = run_episodes(env, policy, 4)
    s = rec.social
    assert (rec.outcome == Outcome.SUCCESS).all()
    np.testing.assert_allclose(s.spl, 1.0)  # 8 m straight, 7.75 m travelled: capped at 1
    np.testing.assert_allclose(s.path_irregularity, 0.0, atol=1e-6)
    np.testing.assert_allclose(s.jerk, 0.0, atol=1e-4)
    assert np.isinf(s.min_ttc).all() and (s.space_compliance == 1.0).all() and (s.intimate_share == 0).all()
    m = compute_metrics(rec, 0.25, 25.0)
    assert m["spl_mean"] == pytest.approx(1.0) and m["min_ttc_median"] is None


def test_summary_takes_spl_over_all_episodes_and_the_rest_over_successes():
    from sgnav.eval.metrics import social_summary

    s = SocialRecords.empty(3)
    s.spl[:] = [0.9, 0.0, 0.7]
    s.jerk[:] = [1.0, 50.0, np.nan]
    s.min_ttc[:] = [2.0, 0.0, np.inf]
    for k in FIELDS:
        if np.isnan(getattr(s, k)).all():
            getattr(s, k)[:] = 0.5
    out = social_summary(s, np.array([True, False, True]))
    assert out["spl_mean"] == pytest.approx(1.6 / 3)
    assert out["jerk_mean"] == pytest.approx(1.0)  # the NaN of a too-short success is left out
    assert out["min_ttc_median"] is None  # the median of 2 s and inf is inf: not a number JSON can hold
