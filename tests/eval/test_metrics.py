"""CrowdNav's metric definitions on hand-made episodes, and returns of a hand-computable run."""

from __future__ import annotations

import numpy as np
import pytest
from tensordict.nn import TensorDictModule

from sgnav.envs import CrowdNavEnv
from sgnav.eval import EpisodeRecords, compute_metrics, run_episodes
from sgnav.policies.orca_robot import LinearRobot
from sgnav.sim.config import CrowdNavConfig
from sgnav.sim.rewards import Outcome
from sgnav.sim.scenarios import ScenarioConfig


def records():
    s, c, t = Outcome.SUCCESS, Outcome.COLLISION, Outcome.TIMEOUT
    return EpisodeRecords(
        seed=np.arange(1000, 1004),
        outcome=np.array([s, c, t, s]),
        steps=np.array([10, 5, 97, 20]),
        ret=np.array([1.0, -2.0, 0.0, 3.0]),
        ret_undiscounted=np.array([2.0, -2.5, -1.0, 4.0]),
        danger_steps=np.array([2, 0, 4, 1]),
        danger_dmin_sum=np.array([0.2, 0.0, 0.4, 0.05]),
        min_dmin=np.array([0.05, -0.1, 0.02, 0.05]),
        path_length=np.array([8.0, 2.0, 10.0, 9.0]),
        collision_obstacle=np.array([False, True, False, False]),
    )


def test_metrics_follow_crowdnav_definitions():
    m = compute_metrics(records(), time_step=0.25, time_limit=25.0)
    assert (m["success_rate"], m["collision_rate"], m["timeout_rate"]) == (0.5, 0.25, 0.25)
    assert (m["collision_human_rate"], m["collision_obstacle_rate"]) == (0.0, 0.25)
    assert m["time_to_goal_mean"] == pytest.approx((2.5 + 5.0) / 2)
    assert m["time_to_goal_p90"] == pytest.approx(np.percentile([2.5, 5.0], 90))
    # Time-outs count as the full 25 s: (2.5 + 1.25 + 25 + 5) s / 0.25 s = 135 steps.
    assert m["danger_frequency"] == pytest.approx(7 / 135)
    assert m["min_dist_mean"] == pytest.approx(0.65 / 7)
    assert m["return_mean"] == pytest.approx(0.5)
    assert m["return_undiscounted_mean"] == pytest.approx(0.625)
    assert m["path_length_mean"] == pytest.approx(7.25)


def test_no_success_gives_no_time_to_goal():
    rec = records()
    rec.outcome[:] = Outcome.COLLISION
    rec.danger_steps[:] = 0
    m = compute_metrics(rec, 0.25, 25.0)
    assert m["time_to_goal_mean"] is None and m["time_to_goal_p75"] is None and m["min_dist_mean"] is None


def test_unfinished_episode_is_refused():
    rec = records()
    rec.outcome[0] = Outcome.RUNNING
    with pytest.raises(ValueError, match="every episode must have ended"):
        compute_metrics(rec, 0.25, 25.0)


def test_straight_run_has_the_hand_computed_return_and_path():
    # 0 humans: 8 m at 0.25 m a step; after 31 steps the end point is 0.25 m < 0.3 m from the goal.
    env = CrowdNavEnv(3, 0, seed=1000, action_type="velocity")
    policy = TensorDictModule(LinearRobot(), in_keys=["robot_state"], out_keys=["action"])
    rec = run_episodes(env, policy, 5, gamma=0.9)
    assert rec.seed.tolist() == list(range(1000, 1005))
    assert (rec.outcome == Outcome.SUCCESS).all() and (rec.steps == 31).all()
    np.testing.assert_allclose(rec.ret, 10 * 0.9 ** (30 * 0.25), rtol=1e-6)
    np.testing.assert_allclose(rec.ret_undiscounted, 10.0)
    np.testing.assert_allclose(rec.path_length, 31 * 0.25, rtol=1e-6)


def test_collisions_with_an_obstacle_are_counted_apart():
    # A wall across the straight path at y = -2: every episode ends on it at step 7 (see tests/sim).
    wall = CrowdNavConfig(scene=ScenarioConfig(obstacles=(((-1.0, -2.0), (1.0, -2.0)),)))
    env = CrowdNavEnv(3, 0, seed=1000, action_type="velocity", config=wall)
    policy = TensorDictModule(LinearRobot(), in_keys=["robot_state"], out_keys=["action"])
    rec = run_episodes(env, policy, 4)
    assert (rec.outcome == Outcome.COLLISION).all() and rec.collision_obstacle.all() and (rec.steps == 7).all()
    m = compute_metrics(rec, 0.25, 25.0)
    assert (m["collision_rate"], m["collision_obstacle_rate"], m["collision_human_rate"]) == (1.0, 1.0, 0.0)
