"""The ORCA robot equals CrowdNav's: its own RVO2 simulator with itself and the observed humans."""

from __future__ import annotations

import numpy as np
import pyrvo
import pytest
import torch
from omegaconf import OmegaConf
from tensordict.nn import TensorDictModule

from sgnav.envs import CrowdNavEnv
from sgnav.policies import available_policies, get_policy
from sgnav.policies.orca_robot import LinearRobot, OrcaRobot
from sgnav.sim.config import CrowdNavConfig
from sgnav.sim.rewards import Outcome
from sgnav.sim.scenarios import ScenarioConfig


def crowdnav_orca_robot(robot, humans, safety_space, obstacles=()):
    """crowd_sim/envs/policy/orca.py predict(), transcribed with pyrvo (and RVO2's static obstacles)."""
    params = (10.0, 10, 5.0, 5.0)
    sim = pyrvo.RVOSimulator(0.25, *params, 0.3, 1.0)
    for polygon in obstacles:
        sim.add_obstacle([tuple(v) for v in polygon])
    sim.process_obstacles()
    gx, gy, v_pref, px, py, vx, vy, r = robot
    sim.add_agent((px, py), *params, r + 0.01 + safety_space, v_pref, (vx, vy))
    for h in humans:
        sim.add_agent((h[0], h[1]), *params, h[4] + 0.01 + safety_space, 1.0, (h[2], h[3]))
    dx, dy = gx - px, gy - py
    speed = np.hypot(dx, dy)
    sim.set_agent_pref_velocity(0, (dx / speed, dy / speed) if speed > 1 else (dx, dy))
    for i in range(len(humans)):
        sim.set_agent_pref_velocity(i + 1, (0.0, 0.0))
    sim.do_step()
    return sim.get_agent_velocity(0).to_tuple()


DIAMOND = ((0.3, -0.7), (1.0, 0.0), (0.3, 0.7), (-0.4, 0.0))  # across the straight path, off its axis
WALL = ((-2.5, 2.0), (-1.0, 2.0))


@pytest.mark.parametrize("safety_space, obstacles", [(0.0, ()), (0.15, ()), (0.0, (DIAMOND, WALL))])
def test_orca_robot_matches_crowdnav(safety_space, obstacles):
    rng = np.random.default_rng(0)
    b, n = 64, 5
    robot = np.zeros((b, 8), np.float32)
    robot[:, 0:2] = (0.0, 4.0)
    robot[:, 2] = 1.0
    robot[:, 3:5] = rng.uniform(-3, 3, (b, 2))
    robot[:, 5:7] = rng.uniform(-0.7, 0.7, (b, 2))
    robot[:, 7] = 0.3
    humans = np.concatenate(
        [rng.uniform(-3, 3, (b, n, 2)), rng.uniform(-1, 1, (b, n, 2)), np.full((b, n, 1), 0.3)], -1
    ).astype(np.float32)
    cfg = CrowdNavConfig(scene=ScenarioConfig(obstacles=obstacles))
    out = OrcaRobot(cfg, safety_space)(torch.tensor(robot), torch.tensor(humans)).numpy()
    ref = [crowdnav_orca_robot(robot[i].tolist(), humans[i].tolist(), safety_space, obstacles) for i in range(b)]
    np.testing.assert_allclose(out, np.array(ref), atol=1e-5, rtol=0)


def test_orca_robot_goes_around_an_obstacle_on_its_way():
    cfg = CrowdNavConfig(scene=ScenarioConfig(obstacles=(DIAMOND,)))
    env = CrowdNavEnv(1, 0, seed=1000, config=cfg, action_type="velocity")
    policy = TensorDictModule(OrcaRobot(cfg), in_keys=["robot_state", "human_states"], out_keys=["action"])
    td = env.rollout(100, policy)
    assert td["next", "outcome"][0, -1].item() == Outcome.SUCCESS
    assert td["next", "d_min"].min() >= 0  # it never touched the diamond
    assert td["next", "robot_state"][0, :, 3].abs().max() > 0.3  # and had to leave the straight line


def test_linear_robot_heads_for_the_goal_at_v_pref():
    state = torch.tensor([[0.0, 4.0, 1.0, 3.0, 0.0, 0.0, 0.0, 0.3]])
    torch.testing.assert_close(LinearRobot()(state), torch.tensor([[-0.6, 0.8]]))


def test_registry_knows_the_baselines_and_names_unknown_ones():
    assert {"orca", "linear"} <= set(available_policies())
    with pytest.raises(ValueError, match="unknown policy 'sarl2'; registered: .*orca"):
        get_policy("sarl2")


def test_non_learned_policies_refuse_a_checkpoint():
    with pytest.raises(ValueError, match="takes no checkpoint, got checkpoint='x.pt'"):
        get_policy("orca").build(OmegaConf.create({"safety_space": 0.0}), CrowdNavConfig(), "x.pt")


def test_negative_safety_space_is_refused():
    with pytest.raises(ValueError, match="safety_space must be >= 0 m, got -0.1"):
        OrcaRobot(CrowdNavConfig(), -0.1)
