"""LM-SARL / SARL lookahead: hand-computed values on tiny scenes, batched = per-action loop, query_env."""

from __future__ import annotations

import math

import pytest
import torch
from omegaconf import OmegaConf
from torch import nn
from torchrl.envs import TransformedEnv

from sgnav import _conf
from sgnav.envs.crowd_env import CrowdNavEnv
from sgnav.envs.transforms import NextHumanStates
from sgnav.policies.lm_sarl import OneStepLookahead, build_value, lookahead_policy
from sgnav.sim.config import CrowdNavConfig
from sgnav.sim.kinematics import action_velocities

CFG = CrowdNavConfig()
GAMMA, SCALE = 0.9, 0.1
DISCOUNT = GAMMA ** (CFG.time_step * CFG.robot_v_pref)


class HomingValue(nn.Module):
    """V(s) = 10 - distance to goal: a value whose greedy lookahead is easy to work out by hand."""

    def maps(self, human_states, mask=None):
        return None

    def net(self, robot_state, human_states, local_map=None, mask=None):
        return 10 - (robot_state[..., 0:2] - robot_state[..., 3:5]).norm(dim=-1, keepdim=True)


def policy_cfg(name):
    return OmegaConf.load(f"{_conf.CONF_DIR}/policy/{name}.yaml")


def reference_values(robot, crowd, value_fn):
    """CrowdNav's loop over the actions, in plain Python floats: r(s, a) + discount * V(s'_a)."""
    gx, gy, v_pref, px, py, _, _, r = robot
    out = []
    for ax, ay in action_velocities(CFG.robot_v_pref).tolist():
        d_min = math.inf
        for hx, hy, hvx, hvy, hr in crowd:
            rx, ry = hx - px, hy - py
            sx, sy = (hvx - ax) * CFG.time_step, (hvy - ay) * CFG.time_step
            seg = sx * sx + sy * sy
            u = 0.0 if seg == 0 else min(max(-(rx * sx + ry * sy) / seg, 0.0), 1.0)
            d_min = min(d_min, math.hypot(rx + u * sx, ry + u * sy) - hr - r)
        ex, ey = px + ax * CFG.time_step, py + ay * CFG.time_step
        if d_min < 0:
            out.append(SCALE * CFG.reward.collision_penalty)
            continue
        if math.hypot(ex - gx, ey - gy) < CFG.scene.robot_radius:
            out.append(SCALE * CFG.reward.success_reward)
            continue
        reward = (d_min - 0.2) * CFG.reward.discomfort_penalty_factor * CFG.time_step if d_min < 0.2 else 0.0
        moved = [(hx + hvx * CFG.time_step, hy + hvy * CFG.time_step, hvx, hvy, hr) for hx, hy, hvx, hvy, hr in crowd]
        out.append(SCALE * reward + DISCOUNT * value_fn((gx, gy, v_pref, ex, ey, ax, ay, r), moved))
    return torch.tensor(out)


def test_free_space_goes_straight_at_full_speed():
    robot = torch.tensor([[0.0, 4.0, 1.0, 0.0, -4.0, 0.0, 0.0, 0.3]])
    crowd = torch.tensor([[[10.0, 10.0, 0.0, 0.0, 0.3]]])
    action, values = OneStepLookahead(HomingValue(), CFG, GAMMA, SCALE)(robot, crowd)
    assert action.item() == 1 + 4 * 5 + 4  # heading index 4 (90 deg, at the goal), fastest speed
    torch.testing.assert_close(values[0, 25], torch.tensor(DISCOUNT * (10 - 7.75)))
    torch.testing.assert_close(values[0, 0], torch.tensor(DISCOUNT * 2.0))


@pytest.mark.parametrize(
    "crowd",
    [
        [(0.0, -3.5, 0.0, 0.0, 0.3)],  # standing in the way: the fast forward actions collide
        [(0.4, -3.2, -0.5, -0.5, 0.3), (-0.7, -3.6, 0.6, 0.0, 0.3)],  # two closing in: discomfort and collisions
        [(0.0, 3.6, 0.0, -1.0, 0.3)],  # near the goal
    ],
)
def test_lookahead_equals_the_hand_computed_loop_over_actions(crowd):
    robot = [0.0, 4.0, 1.0, 0.0, -4.0, 0.0, 0.5, 0.3]
    if crowd[0][1] > 0:
        robot[4] = 3.8  # the robot 0.2 m below its goal: reaching it ends the episode
    action, values = OneStepLookahead(HomingValue(), CFG, GAMMA, SCALE)(
        torch.tensor([robot], dtype=torch.float64), torch.tensor([crowd], dtype=torch.float64)
    )
    expected = reference_values(robot, crowd, lambda s, h: 10 - math.hypot(s[0] - s[3], s[1] - s[4])).double()
    torch.testing.assert_close(values[0], expected, atol=1e-6, rtol=0)  # float32 action set
    assert action.item() == int(expected.argmax())


@pytest.mark.parametrize("name", ["lm_sarl", "sarl"])
def test_batched_lookahead_equals_one_network_call_per_action(name):
    torch.manual_seed(0)
    cfg = policy_cfg(name)
    value = build_value(cfg).double()
    env = CrowdNavEnv(2, 5, seed=1000, dtype=torch.float64)
    td = env.rollout(12)[:, -1]["next"]
    policy, _ = lookahead_policy(value, cfg, env.cfg)
    with torch.no_grad():
        out = policy(td.clone())
        for row in range(2):
            robot, crowd = td["robot_state"][row].tolist(), td["human_states"][row].tolist()
            expected = reference_values(
                robot, crowd, lambda s, h: value(torch.tensor([s]).double(), torch.tensor([h]).double()).item()
            ).double()
            torch.testing.assert_close(out["action_value"][row], expected, atol=1e-6, rtol=0)
    assert torch.equal(out["action"], out["action_value"].argmax(-1))


def test_query_env_next_states_are_the_simulators_next_step():
    env = TransformedEnv(CrowdNavEnv(4, 5, seed=1000), NextHumanStates())
    td = env.reset()
    for _ in range(3):
        predicted = td["human_next_states"].clone()
        td["action"] = torch.randint(0, 81, (4,))
        td = env.step(td)["next"]
        torch.testing.assert_close(td["human_states"], predicted)
    visible = TransformedEnv(CrowdNavEnv(2, 5, robot_visible=True, seed=1000), NextHumanStates())
    with pytest.raises(ValueError, match="invisible robot"):
        visible.reset()


def test_query_env_policy_reads_the_true_next_states():
    torch.manual_seed(0)
    cfg = policy_cfg("sarl")
    value = build_value(cfg)
    env = TransformedEnv(CrowdNavEnv(2, 5, seed=1000), NextHumanStates())
    td = env.reset()
    policy, _ = lookahead_policy(value, cfg, env.base_env.cfg, query_env=True)
    assert "human_next_states" in policy.in_keys
    with torch.no_grad():
        out = policy(td.clone())
        direct = OneStepLookahead(value, env.base_env.cfg, GAMMA, SCALE)(
            td["robot_state"], td["human_states"], td["human_mask"], td["human_next_states"]
        )
    torch.testing.assert_close(out["action_value"], direct[1])


@pytest.mark.parametrize("kind", ["unicycle", "diff_drive"])
def test_lookahead_moves_the_robot_by_the_env_kinematics(kind):
    # Env row a takes command a: the lookahead's reward of that action (its value under V = 0) is the
    # env's reward for the step, collisions and discomfort included.
    from sgnav.sim.drive import DriveConfig

    cfg = CrowdNavConfig(robot=DriveConfig(kind))
    env = CrowdNavEnv(81, 5, seed=1003, config=cfg, dtype=torch.float64)
    td = env.reset()
    for _ in range(14):  # the humans near the centre, where the robot is put
        td["action"] = torch.zeros(81, dtype=torch.long)
        td = env.step(td)["next"]
    sim = env.sim
    td = env.set_state(sim.human_pos, sim.human_vel, sim.human_goal, robot_pos=torch.zeros(81, 2, dtype=torch.float64))
    humans_next = env.sim.human_pos + env.human_velocities() * cfg.time_step

    class Zero(HomingValue):
        def net(self, robot_state, human_states, local_map=None, mask=None):
            return torch.zeros(*robot_state.shape[:-1], 1, dtype=robot_state.dtype)

    nxt = torch.cat((humans_next, env.human_velocities(), env.sim.human_radius.unsqueeze(-1)), -1)
    _, values = OneStepLookahead(Zero(), cfg, GAMMA, 1.0)(td["robot_state"], td["human_states"], None, nxt)
    td["action"] = torch.arange(81)
    reward = env.step(td)["next", "reward"].squeeze(-1)
    rows = torch.arange(81)
    torch.testing.assert_close(values[rows, rows], reward, atol=1e-5, rtol=0)
    assert (reward < 0).sum() >= 5  # the comparison covers penalised steps
