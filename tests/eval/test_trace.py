"""Traces are the episodes sgnav.eval runs: same outcomes and lengths, consistent kinematics."""

from __future__ import annotations

import numpy as np
import torch

from sgnav.envs.factory import make_env
from sgnav.eval.evaluate import run_episodes
from sgnav.eval.trace import record_episodes
from sgnav.policies import get_policy
from sgnav.policies.lm_sarl import build_value, lookahead_policy
from sgnav.sim.kinematics import action_velocities
from sgnav.sim.rewards import Outcome

from .conftest import SG_HDRL, eval_cfg


def test_trace_matches_the_evaluated_episodes(sg_traces):
    cfg = eval_cfg("policy=sg_hdrl")
    entry = get_policy("sg_hdrl")
    env = make_env(cfg.env, 2, 1000, transforms=entry.transforms(cfg.policy))
    rec = run_episodes(env, entry.build(cfg.policy, env.base_env.cfg, str(SG_HDRL)), 2)
    assert [t.seed for t in sg_traces] == [1000, 1001]
    assert [t.outcome for t in sg_traces] == rec.outcome.tolist()
    assert [t.steps for t in sg_traces] == rec.steps.tolist()
    for t, length in zip(sg_traces, rec.path_length, strict=True):
        assert abs(np.linalg.norm(np.diff(t.robot_pos, axis=0), axis=-1).sum() - length) < 1e-4


def test_trace_kinematics_and_held_subgoals(sg_traces):
    t = sg_traces[0]
    assert t.robot_pos.shape == (t.steps + 1, 2) and t.human_pos.shape == (t.steps + 1, 5, 2)
    velocities = action_velocities().double().numpy()[t.action]
    np.testing.assert_allclose(np.diff(t.robot_pos, axis=0), velocities * t.time_step, atol=1e-5)
    np.testing.assert_array_equal(t.decision, np.arange(t.steps) % 2 == 0)
    # The subgoal is fixed in the world between decisions.
    np.testing.assert_array_equal(t.subgoal_pos[1::2], t.subgoal_pos[0::2][: t.subgoal_pos[1::2].shape[0]])
    assert np.argmax(t.action_value, axis=-1).tolist() == t.action.tolist()
    assert t.subgoal.reshape(-1).tolist() == np.repeat(np.argmax(t.subgoal_value[0::2], -1), 2)[: t.steps].tolist()
    assert t.attention.shape == (t.steps, 5) and (t.attention > 0).all() and (t.attention.sum(-1) < 1).all()
    assert t.outcome == Outcome.SUCCESS and np.linalg.norm(t.robot_pos[-1] - t.goal) < t.robot_radius


def test_orca_trace_has_no_values(orca_trace):
    assert orca_trace.action_value is None and orca_trace.subgoal_pos is None and orca_trace.attention is None
    assert orca_trace.outcome == Outcome.COLLISION


def test_lm_sarl_trace_has_lookahead_values_and_attention():
    torch.manual_seed(0)
    cfg = eval_cfg("policy=lm_sarl")
    env = make_env(cfg.env, 2, 1000)
    policy, _ = lookahead_policy(build_value(cfg.policy), cfg.policy, env.cfg)
    for t in record_episodes(env, policy, "lm_sarl"):
        assert t.action_value.shape == (t.steps, 81)
        assert np.array_equal(t.action, t.action_value.argmax(-1))
        assert t.attention.shape == (t.steps, 5)
        np.testing.assert_allclose(t.attention.sum(-1), 1.0, rtol=1e-5)  # SARL pools over the humans only


def test_traces_and_social_metrics_take_the_true_humans_through_a_limited_sensor():
    from dataclasses import asdict

    from tensordict.nn import TensorDictModule

    from sgnav.envs import CrowdNavEnv
    from sgnav.sim.config import CrowdNavConfig
    from sgnav.sim.sensor import SensorConfig

    up = int(action_velocities()[:, 1].argmax())  # straight for the goal, whatever is seen
    policy = TensorDictModule(lambda s: torch.full(s.shape[:1], up), in_keys=["scenario_seed"], out_keys=["action"])
    blind = CrowdNavConfig(sensor=SensorConfig(fov=1.0, range=2.0, position_noise=0.2, dropout=0.3))
    runs = [CrowdNavEnv(3, 5, seed=1000, config=c) for c in (CrowdNavConfig(), blind)]
    exact, seen = (record_episodes(env, policy, "up") for env in runs)
    for a, b in zip(exact, seen, strict=True):
        np.testing.assert_array_equal(a.human_pos, b.human_pos)
        np.testing.assert_array_equal(a.human_radius, b.human_radius)
    social = [
        asdict(run_episodes(CrowdNavEnv(3, 5, seed=1000, config=c), policy, 3).social)
        for c in (CrowdNavConfig(), blind)
    ]
    for key, values in social[0].items():
        np.testing.assert_array_equal(values, social[1][key], err_msg=key)


def test_a_trace_of_a_policy_reading_the_obstacle_points_keeps_their_weights_and_positions():
    # The shipped SG-HDRL trained among the pillars, with a crowd of 3-5 humans: its attention covers the
    # padded humans (dropped from the trace) and the 4 points after them (kept).
    ckpt = SG_HDRL.with_name("sg_hdrl_pillars5_obstacles.pt")
    cfg = eval_cfg("policy=sg_hdrl", "env=circle_pillars", "env.obstacle_points=4", "policy.obstacle_nodes=true",
                   "+env.num_humans_min=3")  # fmt: skip
    from sgnav.eval.trace import trace_policy

    traces = trace_policy(cfg.env, cfg.policy, str(ckpt), 1000, 3)
    assert min(t.human_pos.shape[1] for t in traces) < 5  # some episode has fewer than 5 humans
    for t in traces:
        n = t.human_pos.shape[1]
        assert t.attention.shape == (t.steps, n + 4) and t.obstacle_points.shape == (t.steps, 4, 2)
        # ST-GANet's weights over robot, humans and points sum to 1 with the robot's own: the points get some.
        assert (t.attention.sum(-1) < 1).all() and (t.attention[:, n:] > 0).any()
        # Each point lies on a pillar's boundary (a square of 0.6 m side centred on a pillar's position)...
        pts = t.obstacle_points[~np.isnan(t.obstacle_points[..., 0])]
        corners = np.array([v for poly in t.obstacles for v in poly])
        assert pts.shape[0] > 0 and (np.abs(pts[:, None] - corners[None]).max(-1).min(-1) <= 0.6 + 1e-6).all()
        # ... and the first is the robot's nearest in state k.
        nearest = np.linalg.norm(t.obstacle_points[:, 0] - t.robot_pos[:-1], axis=-1)
        others = np.linalg.norm(t.obstacle_points[:, 1:] - t.robot_pos[:-1, None], axis=-1)
        assert (nearest[:, None] <= np.nan_to_num(others, nan=np.inf) + 1e-6).all()
