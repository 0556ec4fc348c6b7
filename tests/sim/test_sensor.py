"""The robot's sensor: who is seen in hand-built scenes, the noise's statistics, dropout, determinism,
and masks that keep an unseen human out of every policy's output."""

from __future__ import annotations

import math

import pytest
import torch
from omegaconf import OmegaConf
from torchrl.envs import TransformedEnv

from sgnav import _conf
from sgnav.envs import CrowdNavEnv
from sgnav.envs.transforms import human_history
from sgnav.models import STGANetQ
from sgnav.policies.lm_sarl import build_value
from sgnav.policies.orca_robot import OrcaRobot
from sgnav.sim.config import CrowdNavConfig
from sgnav.sim.draws import uniforms, uniforms_tensor
from sgnav.sim.sensor import SensorConfig, observe, visible

f64 = torch.float64


def scene(*humans):
    """The robot at the origin facing +y; humans (x, y) of radius 0.3 m."""
    pos = torch.tensor([humans], dtype=f64)
    return torch.zeros(1, 2, dtype=f64), torch.tensor([math.pi / 2], dtype=f64), pos, torch.full(pos.shape[:2], 0.3)


def test_field_of_view_and_range():
    cfg = SensorConfig(fov=math.pi / 2, range=5.0)
    # ahead, 44 deg right of ahead, 46 deg left, behind, ahead but 6 m away
    humans = [(0.0, 2.0), (2 * math.sin(math.radians(44)), 2 * math.cos(math.radians(44))),
              (-2 * math.sin(math.radians(46)), 2 * math.cos(math.radians(46))), (0.0, -2.0), (0.0, 6.0)]  # fmt: skip
    seen = visible(cfg, *scene(*humans))
    assert seen[0].tolist() == [True, True, False, False, False]


def test_a_nearer_human_or_a_wall_hides_the_one_behind():
    cfg = SensorConfig(occlusion=True)
    # (0, 2) hides (0, 4); the line to (0.7, 4) passes 0.34 m from (0, 2), wider than its 0.3 m radius;
    # (3, 0) is behind the wall x = 2 (from y = -1 to 1); (-3, 0) in the open.
    robot, heading, pos, radius = scene((0.0, 2.0), (0.0, 4.0), (0.7, 4.0), (3.0, 0.0), (-3.0, 0.0))
    wall = (torch.tensor([[2.0, -1.0]], dtype=f64), torch.tensor([[2.0, 1.0]], dtype=f64))
    seen = visible(cfg, robot, heading, pos, radius, wall)
    assert seen[0].tolist() == [True, False, True, False, True]
    assert visible(SensorConfig(), robot, heading, pos, radius, wall).all()  # no occlusion without asking


def test_noise_has_the_asked_spread_and_dropout_its_rate():
    b, n = 400, 50
    states = torch.zeros(b, n, 5, dtype=f64)
    cfg = SensorConfig(position_noise=0.1, velocity_noise=0.3, dropout=0.2)
    out, mask = observe(cfg, torch.ones(b, n, dtype=torch.bool), states, torch.arange(b), torch.zeros(b))
    assert 1 - mask.double().mean().item() == pytest.approx(0.2, abs=0.01)
    seen = out[mask]
    assert seen[:, 0:2].std().item() == pytest.approx(0.1, rel=0.03)
    assert seen[:, 2:4].std().item() == pytest.approx(0.3, rel=0.03)
    assert seen[:, 0:4].mean(0).abs().max().item() < 0.01
    assert (out[~mask] == 0).all()


def test_draws_are_a_function_of_seed_step_and_human():
    u = uniforms(torch.tensor([7, 8, 7]), torch.tensor([3, 3, 3]), 4, 5)
    assert torch.equal(u[0], u[2]) and not torch.equal(u[0], u[1])
    assert ((u > 0) & (u < 1)).all()
    again = uniforms(torch.tensor([7]), torch.tensor([3]), 6, 5)  # more humans: the first four draw the same
    assert torch.equal(again[0, :4], u[0])
    # the compiled CPU draws are the tensor path's (what runs on a GPU), bit for bit
    seed, step = torch.tensor([0, 7, 2**40 + 3, 0x4C69444152 ^ 1001]), torch.tensor([0, 3, 99, 5])
    assert torch.equal(uniforms(seed, step, 50, 5), uniforms_tensor(seed, step, 50, 5))


def test_env_episodes_observe_the_same_in_any_batch():
    cfg = CrowdNavConfig(sensor=SensorConfig(fov=math.pi, range=4.0, occlusion=True, position_noise=0.05, dropout=0.1))
    big = CrowdNavEnv(4, 5, seed=1000, config=cfg).rollout(8)
    one = CrowdNavEnv(1, 5, seed=1002, config=cfg).rollout(8)
    # scenario seed 1002 is row 2 of the batch and row 0 alone; the rollouts' random actions differ, so
    # compare the reset frames
    assert torch.equal(big[2, 0]["human_mask"], one[0, 0]["human_mask"])
    assert torch.equal(big[2, 0]["human_states"], one[0, 0]["human_states"])


def test_history_keeps_the_last_sight_of_a_human_and_its_age():
    cfg = CrowdNavConfig(sensor=SensorConfig(fov=math.pi / 3, range=4.0))
    env = TransformedEnv(CrowdNavEnv(8, 5, seed=1000, config=cfg), human_history(3))
    td = env.reset()
    losses = 0
    for _ in range(40):
        td["action"] = torch.zeros(8, dtype=torch.long)  # stand still, facing the goal
        prev = td
        td = env.step(td)["next"]
        lost = prev["human_mask"] & ~td["human_mask"]
        losses += int(lost.sum())
        kept = td["human_last_seen"][lost]
        assert torch.equal(kept, prev["human_states"][prev["human_mask"] & ~td["human_mask"]])
        assert (td["human_age"][lost] == 1).all() and (td["human_age"][td["human_mask"]] == 0).all()
        assert torch.equal(td["human_history_mask"][:, -1], td["human_known"])
        assert (td["human_known"] >= prev["human_known"]).all()
    assert losses > 0  # humans did walk out of view


def policy_cfg(name):
    return OmegaConf.load(f"{_conf.CONF_DIR}/policy/{name}.yaml")


def test_an_unseen_human_changes_no_policy_output():
    torch.manual_seed(0)
    robot = torch.tensor([[0.0, 4.0, 1.0, 0.0, -4.0, 0.0, 0.5, 0.3]])
    humans = torch.tensor([[[0.5, -3.0, 0.0, -0.5, 0.3], [-1.0, -2.0, 0.5, 0.0, 0.3], [0.0, -3.5, 0.0, 0.0, 0.3]]])
    mask = torch.tensor([[True, True, False]])
    moved = humans.clone()
    moved[0, 2] = torch.tensor([0.2, -3.6, 1.0, 1.0, 0.5])  # the unseen one, anywhere
    q = STGANetQ(81, history=1)
    hist, hmask = humans.unsqueeze(1).expand(1, 2, 3, 5), mask.unsqueeze(1).expand(1, 2, 3)
    assert torch.equal(q(robot, hist, hmask), q(robot, moved.unsqueeze(1).expand(1, 2, 3, 5), hmask))
    assert not torch.equal(q(robot, hist), q(robot, moved.unsqueeze(1).expand(1, 2, 3, 5)))
    for name in ("sarl", "lm_sarl"):
        value = build_value(policy_cfg(name))
        assert torch.equal(value(robot, humans, mask), value(robot, moved, mask))
        # without the padded row the reductions run over another length: equal up to rounding
        fewer = value(robot, humans[:, :2], mask[:, :2])
        torch.testing.assert_close(value(robot, humans, mask), fewer, rtol=1e-6, atol=1e-7)
    orca = OrcaRobot(CrowdNavConfig())
    assert torch.equal(orca(robot.double(), humans.double(), mask), orca(robot.double(), moved.double(), mask))
    assert not torch.equal(orca(robot.double(), humans.double()), orca(robot.double(), moved.double()))


def test_sarl_without_any_seen_human_is_defined():
    value = build_value(policy_cfg("sarl"))
    robot = torch.tensor([[0.0, 4.0, 1.0, 0.0, -4.0, 0.0, 0.5, 0.3]])
    humans = torch.rand(1, 3, 5)
    v = value(robot, humans, torch.zeros(1, 3, dtype=torch.bool))
    assert torch.isfinite(v).all()


def test_sensor_config_refuses_nonsense():
    with pytest.raises(ValueError, match="fov"):
        SensorConfig(fov=0.0)
    with pytest.raises(ValueError, match="dropout"):
        SensorConfig(dropout=1.0)
    assert SensorConfig().exact and not SensorConfig(range=3.0).exact
