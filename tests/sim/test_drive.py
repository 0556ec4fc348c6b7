"""The robot's kinematics: hand cases of each command, the action sets' limits, the env's specs, the ORCA
robot on every kinematics and the lookahead's model of the step."""

from __future__ import annotations

import math

import pytest
import torch
from tensordict.nn import TensorDictModule
from torchrl.envs.utils import check_env_specs

from sgnav.envs import CrowdNavEnv
from sgnav.eval import run_episodes
from sgnav.policies.orca_robot import OrcaRobot
from sgnav.sim.config import CrowdNavConfig, check_kinematics
from sgnav.sim.drive import (
    KINEMATICS,
    DriveConfig,
    action_set,
    clip_command,
    diff_drive_actions,
    move,
    track,
    unicycle_actions,
)
from sgnav.sim.rewards import Outcome

UNI, DIFF = DriveConfig("unicycle"), DriveConfig("diff_drive")
f64 = torch.float64


def t(*rows):
    return torch.tensor(rows, dtype=f64)


def test_unicycle_turns_then_drives_straight():
    vel, heading = move(UNI, t(0.0, math.pi / 2), t([1.0, math.pi / 3], [0.5, -math.pi / 2]), 0.25)
    assert vel[0].tolist() == pytest.approx([math.cos(math.pi / 3), math.sin(math.pi / 3)])
    assert vel[1].tolist() == pytest.approx([0.5, 0.0], abs=1e-12)
    assert heading.tolist() == pytest.approx([math.pi / 3, 0.0])


def test_unicycle_rotation_is_limited_and_speed_is_forward_only():
    cmd = clip_command(UNI, t([2.0, 2.0], [-1.0, -2.0]), v_pref=1.0)
    assert cmd.flatten().tolist() == pytest.approx([1.0, math.pi / 3, 0.0, -math.pi / 3])
    a = unicycle_actions(1.0, math.pi / 3)
    assert a.shape == (81, 2) and a[0].tolist() == [0.0, 0.0]
    assert a[1:, 1].abs().max() == pytest.approx(math.pi / 3) and a[1:, 1].min() == pytest.approx(-math.pi / 3)
    assert a[1:6, 0].tolist() == pytest.approx([0.1289, 0.2862, 0.4785, 0.7132, 1.0], abs=1e-4)  # CrowdNav's


def test_diff_drive_moves_along_the_arc_of_its_wheels():
    # Wheels 0.5 and 1.0 m/s, 0.5 m apart: v 0.75 m/s, w 1 rad/s; the arc of radius 0.75 m over 1 s.
    cfg = DriveConfig("diff_drive", wheel_base=0.5)
    vel, heading = move(cfg, t(0.0), t([0.5, 1.0]), 1.0)
    end = vel[0] * 1.0
    assert end.tolist() == pytest.approx([0.75 * math.sin(1.0), 0.75 * (1 - math.cos(1.0))])
    assert float(heading[0]) == pytest.approx(1.0)
    straight, h = move(cfg, t(math.pi / 2), t([0.8, 0.8]), 0.25)
    assert straight[0].tolist() == pytest.approx([0.0, 0.8], abs=1e-12) and float(h[0]) == pytest.approx(math.pi / 2)
    spin, h = move(cfg, t(0.0), t([-0.25, 0.25]), 1.0)  # on the spot at 1 rad/s
    assert spin[0].tolist() == pytest.approx([0.0, 0.0], abs=1e-12) and float(h[0]) == pytest.approx(1.0)


def test_diff_drive_actions_keep_both_wheels_within_v_pref():
    a = diff_drive_actions(1.0, 0.7)
    assert a.shape == (81, 2) and a[0].tolist() == [0.0, 0.0]
    assert a.abs().max() <= 1.0 + 1e-12
    assert len({tuple(r) for r in a.tolist()}) == 81
    forward = (a[:, 0] + a[:, 1]) / 2
    assert forward.min() == pytest.approx(0.0) and forward.max() == pytest.approx(1.0)
    assert clip_command(DIFF, t([1.5, -3.0]), 1.0)[0].tolist() == [1.0, -1.0]


def test_holonomic_commands_are_the_velocities():
    cmd = t([0.3, -0.4])
    vel, heading = move(DriveConfig(), t(1.0), cmd, 0.25)
    assert torch.equal(vel, cmd) and heading.tolist() == [1.0]
    assert clip_command(DriveConfig(), t([3.0, 4.0]), 1.0)[0].tolist() == pytest.approx([0.6, 0.8])


@pytest.mark.parametrize("cfg", [UNI, DIFF])
def test_tracking_a_velocity_turns_towards_it(cfg):
    # Facing +x, asked to go +y at 1 m/s: it turns (within its limits) and does not drive while facing away.
    cmd = track(cfg, t(0.0), t([0.0, 1.0]), 1.0, 0.25)
    vel, heading = move(cfg, t(0.0), cmd, 0.25)
    assert 0 < float(heading[0]) <= math.pi / 2 + 1e-9
    assert torch.linalg.vector_norm(vel[0]) <= 1.0
    ahead = track(cfg, t(0.0), t([0.6, 0.0]), 1.0, 0.25)  # already facing it: straight at its speed
    assert move(cfg, t(0.0), ahead, 0.25)[0][0].tolist() == pytest.approx([0.6, 0.0], abs=1e-12)
    still = track(cfg, t(0.3), t([0.0, 0.0]), 1.0, 0.25)
    assert move(cfg, t(0.3), still, 0.25)[0].abs().max() == 0.0


@pytest.mark.parametrize("kind", KINEMATICS)
@pytest.mark.parametrize("action_type", ["discrete", "continuous", "velocity"])
def test_env_specs_for_every_kinematics(kind, action_type):
    env = CrowdNavEnv(3, 4, seed=1000, action_type=action_type, config=CrowdNavConfig(robot=DriveConfig(kind)))
    check_env_specs(env)
    width = 8 if kind == "holonomic" else 9
    assert env.observation_spec["robot_state"].shape == (3, width)
    td = env.reset()
    if kind != "holonomic":
        assert td["robot_state"][:, 8].tolist() == pytest.approx([math.pi / 2] * 3)  # facing the goal


def test_continuous_unicycle_box_is_its_limits():
    env = CrowdNavEnv(2, 0, action_type="continuous", config=CrowdNavConfig(robot=UNI))
    assert env.action_spec.space.low[0].tolist() == pytest.approx([0.0, -math.pi / 3])
    assert env.action_spec.space.high[0].tolist() == pytest.approx([1.0, math.pi / 3])


@pytest.mark.parametrize("kind", KINEMATICS)
def test_orca_robot_reaches_its_goal_on_every_kinematics(kind):
    cfg = CrowdNavConfig(robot=DriveConfig(kind))
    env = CrowdNavEnv(2, 0, seed=1000, action_type="velocity", config=cfg)
    policy = TensorDictModule(OrcaRobot(cfg, 0.0), in_keys=["robot_state", "human_states"], out_keys=["action"])
    rec = run_episodes(env, policy, 2)
    assert (rec.outcome == Outcome.SUCCESS).all()


@pytest.mark.parametrize("kind", KINEMATICS)
@pytest.mark.parametrize("backend", ["numba", "torch"])
def test_the_step_moves_the_robot_as_move_says(kind, backend):
    cfg = CrowdNavConfig(robot=DriveConfig(kind))
    env = CrowdNavEnv(81, 0, seed=1000, config=cfg, backend=backend)
    td = env.reset()
    td["action"] = torch.arange(81)
    nxt = env.step(td)["next"]
    vel, heading = move(cfg.robot, torch.full((81,), math.pi / 2, dtype=f64), env.actions, cfg.time_step)
    pos = torch.tensor([0.0, -4.0], dtype=f64) + vel * cfg.time_step
    assert torch.allclose(nxt["robot_state"][:, 3:5].double(), pos, atol=1e-6)
    if kind != "holonomic":
        assert torch.allclose(nxt["robot_state"][:, 8].double(), heading, atol=1e-6)


def test_a_checkpoint_of_other_kinematics_is_refused():
    from omegaconf import OmegaConf

    trained = OmegaConf.create({"robot": {"kinematics": "unicycle", "rotation_limit": math.pi / 3, "wheel_base": 0.7}})
    assert check_kinematics(trained, CrowdNavConfig(robot=UNI), "x.pt") == UNI
    with pytest.raises(ValueError, match="x.pt was trained for a unicycle robot .* this env's is holonomic"):
        check_kinematics(trained, CrowdNavConfig(), "x.pt")
    assert check_kinematics(OmegaConf.create({}), CrowdNavConfig(), "old.pt").kind == "holonomic"


def test_action_set_names_each_kinematics_commands():
    assert torch.equal(action_set(UNI, 1.0), unicycle_actions(1.0, math.pi / 3))
    assert torch.equal(action_set(DIFF, 1.0), diff_drive_actions(1.0, 0.7))
    with pytest.raises(ValueError, match="unknown kinematics 'tank'"):
        DriveConfig("tank")
