"""CrowdNavEnv: specs, CrowdNav parity, collision/goal/time-out rules, seeding and partial resets."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from tensordict import TensorDict
from torchrl.envs import TransformedEnv, check_env_specs

from sgnav.bench import TorchRLPath
from sgnav.envs import CrowdNavEnv, human_history
from sgnav.sim.config import CrowdNavConfig
from sgnav.sim.drive import DriveConfig
from sgnav.sim.lidar import LidarConfig
from sgnav.sim.reference import CrowdSimReference
from sgnav.sim.rewards import Outcome
from sgnav.sim.scenarios import ScenarioConfig
from sgnav.sim.sensor import SensorConfig

from .test_transforms import WALLS


def step(env, td, action):
    td = td.clone()
    td["action"] = action
    return env.step(td)["next"]


@pytest.mark.parametrize("num_envs, num_humans", [(1, 5), (4, 0), (4, 1), (16, 5), (3, 10)])
def test_specs_hold(num_envs, num_humans):
    check_env_specs(CrowdNavEnv(num_envs, num_humans, seed=1000))
    check_env_specs(TransformedEnv(CrowdNavEnv(num_envs, num_humans, seed=1000), human_history(3)))


@pytest.mark.parametrize("scenario", ["circle_crossing", "square_crossing"])
def test_velocity_actions_and_visible_robot_specs_hold(scenario):
    check_env_specs(CrowdNavEnv(4, 5, scenario, robot_visible=True, action_type="velocity", seed=3))


@pytest.mark.parametrize(
    "visible, scenario, diversity",
    [
        (False, "circle_crossing", "none"),
        (True, "circle_crossing", "none"),
        (False, "square_crossing", "none"),
        (False, "circle_crossing", "paper"),
        (True, "circle_crossing", "paper"),
        (False, "square_crossing", "uniform"),
    ],
    indirect=["diversity"],
)
@pytest.mark.parametrize("backend", ["numba", "torch"])
def test_episodes_match_crowdnav_style_reference(visible, scenario, diversity, backend):
    """Whole episodes against per-human pyrvo simulators stepped as CrowdSim does (each with its own parameters)."""
    rng = np.random.default_rng(0)
    cfg = CrowdNavConfig(diversity=diversity)
    for seed in range(1000, 1006):
        env = CrowdNavEnv(
            1, 5, scenario, robot_visible=visible, seed=seed, action_type="velocity", config=cfg, backend=backend
        )
        ref = CrowdSimReference(5, scenario, robot_visible=visible, config=cfg)
        outcome, _ = drive_beside_reference(env, ref, seed, rng)
    assert outcome != Outcome.RUNNING


def drive_beside_reference(env: CrowdNavEnv, ref: CrowdSimReference, seed: int, rng) -> tuple[int, bool]:
    """Episode ``seed`` in the env and the reference, the robot at 0.7 m/s in a heading drawn from ``rng``,
    compared at every step (up to 100): the last outcome and whether the robot hit an obstacle."""
    ref.reset(seed)
    td = env.reset()
    np.testing.assert_array_equal(td["human_states"][0, :, 4].double().numpy(), np.float32(ref.radius))
    np.testing.assert_allclose(td["human_states"][0, :, :2].double().numpy(), ref.human_states()[:, :2], atol=1e-6)
    heading = rng.uniform(0, 2 * np.pi)
    vx, vy = float(np.float32(0.7 * np.cos(heading))), float(np.float32(0.7 * np.sin(heading)))
    for _ in range(100):
        nxt = step(env, td, torch.tensor([[vx, vy]]))
        reward, outcome, d_min = ref.step(vx, vy)
        np.testing.assert_allclose(nxt["human_states"][0, :, :4].double().numpy(), ref.human_states(), atol=1e-4)
        assert int(nxt["outcome"]) == outcome
        assert float(nxt["reward"]) == pytest.approx(reward, abs=1e-4)
        if outcome == Outcome.RUNNING:
            assert float(nxt["d_min"]) == pytest.approx(d_min, abs=1e-4)
        if outcome:
            break
        td = nxt
    return outcome, bool(nxt["collision_obstacle"])


def scene_config(scene: str, *overrides: str) -> CrowdNavConfig:
    """The shipped ``conf/env/<scene>.yaml`` as the env takes it."""
    from hydra import compose, initialize_config_dir

    from sgnav._conf import CONF_DIR
    from sgnav.sim.config import crowdnav_config

    with initialize_config_dir(CONF_DIR, version_base="1.3"):
        return crowdnav_config(compose("eval", [f"env={scene}", *overrides]).env)


@pytest.mark.parametrize(
    "scene, scenario", [("corridor", "corridor"), ("doorway", "doorway"), ("circle_pillars", "circle_crossing")]
)
def test_episodes_with_obstacles_match_crowdnav_style_reference(scene, scenario):
    """With walls and pillars in every human's pyrvo simulator and the robot's path checked against their
    edges: the same humans, outcomes (wall hits among them), rewards and d_min."""
    rng = np.random.default_rng(1)
    cfg = scene_config(scene)
    walls = [
        drive_beside_reference(CrowdNavEnv(1, 5, scenario, seed=seed, action_type="velocity", config=cfg),
                               CrowdSimReference(5, scenario, config=cfg), seed, rng)[1]
        for seed in range(1000, 1004)
    ]  # fmt: skip
    assert any(walls), "the robot never hit an obstacle: the wall check went untested"


def test_crowdnav_style_reference_refuses_what_it_does_not_transcribe():
    with pytest.raises(ValueError, match="ORCA humans only"):
        CrowdSimReference(5, config=scene_config("sfm_humans"))
    with pytest.raises(ValueError, match="reactivity 1"):
        CrowdSimReference(5, robot_visible=True, config=scene_config("circle_crossing", "env.humans.reactivity=0.5"))


def hand_scene(env, human_pos, human_vel, human_goal=None, robot_pos=(0.0, -4.0)):
    b = env.num_envs
    hp = torch.tensor(human_pos).expand(b, -1, -1)
    hg = hp if human_goal is None else torch.tensor(human_goal).expand(b, -1, -1)
    return env.set_state(
        hp, torch.tensor(human_vel).expand(b, -1, -1), hg, robot_pos=torch.tensor(robot_pos).expand(b, 2)
    )


def test_human_crossing_the_path_inside_one_step_is_a_collision():
    env = CrowdNavEnv(1, 1, action_type="velocity", seed=0)
    env.reset()
    # Human 1.2 m left of the robot at 8 m/s to the right: both end points 1.2 m / 0.8 m away.
    td = hand_scene(env, [[-1.2, -4.0]], [[8.0, 0.0]])
    nxt = step(env, td, torch.zeros(1, 2))
    assert int(nxt["outcome"]) == Outcome.COLLISION
    assert float(nxt["reward"]) == -2.5
    assert bool(nxt["terminated"]) and bool(nxt["done"]) and not bool(nxt["truncated"])
    assert float(nxt["d_min"]) == pytest.approx(-0.6)


def test_discomfort_reward_is_eq8():
    env = CrowdNavEnv(1, 1, action_type="velocity", seed=0)
    env.reset()
    td = hand_scene(env, [[0.7, -4.0]], [[0.0, 0.0]])  # surface gap 0.1 m
    nxt = step(env, td, torch.zeros(1, 2))
    assert int(nxt["outcome"]) == Outcome.RUNNING
    assert float(nxt["d_min"]) == pytest.approx(0.1, abs=1e-6)
    assert float(nxt["reward"]) == pytest.approx((0.1 - 0.2) * 5 * 0.25, abs=1e-6)


def test_goal_is_reached_within_the_robot_radius():
    env = CrowdNavEnv(1, 0, seed=0)
    td = env.reset()
    td = env.set_state(
        torch.zeros(1, 0, 2), torch.zeros(1, 0, 2), torch.zeros(1, 0, 2), robot_pos=torch.tensor([[0.0, 3.0]])
    )
    up = 1 + 4 * 5 + 4  # heading index 4 (90 deg), fastest speed (1 m/s)
    nxt = step(env, td, torch.tensor([up]))  # ends at (0, 3.25), 0.75 m short
    assert int(nxt["outcome"]) == Outcome.RUNNING
    nxt = step(env, nxt, torch.tensor([up]))  # would end at (0, 3.5), 0.5 m short
    assert int(nxt["outcome"]) == Outcome.RUNNING
    nxt = step(env, nxt, torch.tensor([up]))  # would end at (0, 3.75), 0.25 m < 0.3 m
    assert int(nxt["outcome"]) == Outcome.SUCCESS and float(nxt["reward"]) == 10.0


def test_time_out_after_97_steps_as_crowdnav():
    env = CrowdNavEnv(2, 0, seed=0)
    td = env.reset()
    for k in range(97):
        td = step(env, td, torch.zeros(2, dtype=torch.long))
        assert bool(td["done"].all()) == (k == 96)
    assert td["outcome"].squeeze(-1).tolist() == [Outcome.TIMEOUT] * 2
    assert td["truncated"].all() and not td["terminated"].any() and (td["reward"] == 0).all()


def test_visible_robot_is_avoided_invisible_robot_is_not():
    vel = {}
    for visible in (False, True):
        env = CrowdNavEnv(1, 1, robot_visible=visible, seed=0)
        env.reset()
        hand_scene(env, [[0.0, -2.0]], [[0.0, -1.0]], human_goal=[[0.0, -8.0]])
        vel[visible] = env.human_velocities()[0, 0]
    torch.testing.assert_close(vel[False], torch.tensor([0.0, -1.0], dtype=torch.float64))
    assert abs(float(vel[True][0])) > 0.05  # sidesteps the robot standing at (0, -4)


def test_episode_k_is_the_same_whatever_batch_size_or_finishing_order():
    def first_frames(num_envs, seed, episodes):
        env = CrowdNavEnv(num_envs, 5, seed=seed)
        gen = torch.Generator().manual_seed(num_envs)
        td, seen = env.reset(), {}
        while len(seen) < episodes:
            for row, s in enumerate(td["scenario_seed"].tolist()):
                seen.setdefault(s, td["human_states"][row].clone())
            td["action"] = torch.randint(0, 81, (num_envs,), generator=gen)
            _, td = env.step_and_maybe_reset(td)
        return seen

    alone = first_frames(1, 1000, 12)
    batched = first_frames(5, 1000, 12)
    for s in range(1000, 1012):
        torch.testing.assert_close(alone[s], batched[s], atol=0, rtol=0)


def test_partial_reset_only_touches_the_reset_rows():
    reset, kept = CrowdNavEnv(3, 5, seed=1000), CrowdNavEnv(3, 5, seed=1000)
    td, td_kept = reset.reset(), kept.reset()
    assert td["scenario_seed"].tolist() == [1000, 1001, 1002]
    action = torch.full((3,), 10)
    for _ in range(3):
        td, td_kept = step(reset, td, action), step(kept, td_kept, action)
    out = reset.reset(TensorDict({"_reset": torch.tensor([[False], [True], [False]])}, batch_size=[3]))
    assert out["scenario_seed"][1] == 1003
    fresh = CrowdNavEnv(1, 5, seed=1003).reset()
    torch.testing.assert_close(out["human_states"][1], fresh["human_states"][0])
    torch.testing.assert_close(out["robot_state"][1], fresh["robot_state"][0])
    # The other rows go on exactly as in an environment that was not reset.
    td = td.clone()
    td[1] = out[1]
    nxt, nxt_kept = step(reset, td, action), step(kept, td_kept, action)
    assert nxt["scenario_seed"].tolist() == [1000, 1003, 1002]
    for row in (0, 2):
        torch.testing.assert_close(nxt["human_states"][row], nxt_kept["human_states"][row], atol=0, rtol=0)
        torch.testing.assert_close(nxt["robot_state"][row], nxt_kept["robot_state"][row], atol=0, rtol=0)


def test_history_holds_the_last_frames_in_order_and_pads_after_reset():
    env = TransformedEnv(CrowdNavEnv(2, 5, seed=1000), human_history(3))
    td = env.reset()
    frames = [td["human_states"].clone()]
    hist = td["human_history"]
    assert hist.shape == (2, 4, 5, 5)
    assert all(torch.equal(hist[:, k], frames[0]) for k in range(4))
    for _ in range(5):
        td["action"] = torch.zeros(2, dtype=torch.long)
        td = env.step(td)["next"]
        frames.append(td["human_states"].clone())
    torch.testing.assert_close(td["human_history"], torch.stack(frames[-4:], 1))


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"num_envs": 0}, "num_envs must be a positive integer, got 0"),
        ({"num_humans": -1}, "num_humans must be a non-negative integer, got -1"),
        ({"num_humans": 2.0}, "num_humans must be a non-negative integer, got 2.0"),
        ({"scenario": "mixed"}, "unknown scenario 'mixed'"),
        ({"action_type": "unicycle"}, "unknown action_type 'unicycle'"),
        ({"dtype": torch.float16}, "dtype must be torch.float32 or torch.float64, got torch.float16"),
    ],
)
def test_bad_arguments_are_named(kwargs, message):
    args = {"num_envs": 2, "num_humans": 5, **kwargs}
    with pytest.raises(ValueError, match=message):
        CrowdNavEnv(**args)


def test_too_many_humans_fail_at_reset_with_the_count():
    env = CrowdNavEnv(1, 60)
    with pytest.raises(ValueError, match="num_humans=60"):
        env.reset()


def test_set_state_checks_shapes():
    env = CrowdNavEnv(2, 3)
    with pytest.raises(ValueError, match=r"human_pos must have shape \(2, 3, 2\)"):
        env.set_state(torch.zeros(2, 4, 2), torch.zeros(2, 3, 2), torch.zeros(2, 3, 2))


def test_option_clock_specs_and_held_subgoals():
    from torchrl.envs import Compose

    from sgnav.envs.transforms import OptionClock

    env = TransformedEnv(CrowdNavEnv(3, 5, seed=1000), Compose(human_history(3), OptionClock(2)))
    check_env_specs(env)
    assert env.action_keys == ["action", "subgoal"]
    td = env.reset()
    assert td["option_step"].squeeze(-1).tolist() == [0, 0, 0]
    # Robot at (0, -4) facing its goal (0, 4): the goal-aligned frame is the world frame.
    td["action"] = torch.zeros(3, dtype=torch.long)
    td["subgoal"] = torch.tensor([2, 0, 5])
    nxt = env.step(td)["next"]
    assert nxt["option_step"].squeeze(-1).tolist() == [1, 1, 1]
    torch.testing.assert_close(nxt["subgoal_prev_pos"], torch.tensor([[0.0, -2.0], [2.0, -4.0], [0.0, -4.0]]))
    torch.testing.assert_close(nxt["intrinsic_reward"].squeeze(-1), torch.tensor([-2.0, -2.0, 0.0]))
    # On the holding step the new high-level action is ignored: the subgoal stays put in the world.
    nxt["action"] = torch.full((3,), 1 + 4 * 5 + 4)  # 1 m/s towards +y
    nxt["subgoal"] = torch.tensor([4, 4, 4])
    after = env.step(nxt)["next"]
    assert after["subgoal_prev"].tolist() == [2, 0, 5]
    torch.testing.assert_close(after["subgoal_prev_pos"], nxt["subgoal_prev_pos"])
    torch.testing.assert_close(
        after["intrinsic_reward"].squeeze(-1),
        torch.tensor([-1.75, -2.0, -0.25]),  # 2.02 m is clipped to 2
    )
    assert after["option_step"].squeeze(-1).tolist() == [0, 0, 0]


@pytest.mark.parametrize("dtype", [torch.float32, torch.float64])
def test_auto_reset_keeps_the_finished_steps_outcome(dtype):
    env = CrowdNavEnv(4, 5, seed=1000, dtype=dtype)
    td, finished = env.reset(), 0
    for _ in range(120):
        td["action"] = torch.zeros(4, dtype=torch.long)
        out, td = env.step_and_maybe_reset(td)
        done = out["next", "done"].squeeze(-1)
        if done.any():
            finished += int(done.sum())
            assert (out["next", "outcome"][done] != Outcome.RUNNING).all()
            assert torch.isfinite(out["next", "d_min"][done]).all()
            assert (td["outcome"][done] == Outcome.RUNNING).all()
    assert finished >= 4


# An onboard sensor that sees most of the crowd at a reset (with occlusion and every error) and a LiDAR beside
# it: the reset rows' observations are their own.
SENSOR = SensorConfig(
    fov=6.0,
    range=8.0,
    occlusion=True,
    position_noise=0.1,
    dropout=0.2,
    lidar=LidarConfig(beams=16, noise=0.01, dropout=0.1),
)


@pytest.mark.parametrize(
    "kwargs",
    [
        {},
        {"config": CrowdNavConfig(scene=ScenarioConfig(obstacles=WALLS), obstacle_points=3)},
        {"config": CrowdNavConfig(scene=ScenarioConfig(num_humans_min=2))},
        {"action_type": "continuous"},
        {
            "config": CrowdNavConfig(
                scene=ScenarioConfig(obstacles=WALLS),
                sensor=SensorConfig(lidar=LidarConfig(beams=16, noise=0.01, dropout=0.1)),
            )
        },
        {"config": CrowdNavConfig(robot=DriveConfig("unicycle"), sensor=SENSOR)},
        {"backend": "torch", "config": CrowdNavConfig(sensor=SENSOR)},
    ],
    ids=["plain", "walls", "crowd_range", "continuous", "lidar", "onboard_sensor", "torch_sensor_and_lidar"],
)
def test_the_lean_step_gives_torchrls_outputs(kwargs, monkeypatch):
    lean, generic = (cls(3, 5, seed=1000, **kwargs) for cls in (CrowdNavEnv, TorchRLPath))

    def generic_path(_):
        raise AssertionError("the lean env took TorchRL's step_and_maybe_reset")

    monkeypatch.setattr(lean, "_step_and_maybe_reset", generic_path)
    gen = torch.Generator().manual_seed(0)
    td_lean, td_generic = lean.reset(), generic.reset()
    resets = 0
    for _ in range(110):  # past the 97-step time-out: every row resets at least once
        action = lean.action_spec.rand() if kwargs.get("action_type") else torch.randint(81, (3,), generator=gen)
        for td in (td_lean, td_generic):
            td["action"] = action.clone()
            td["action_value"] = torch.ones(3, 81)  # a policy's output: kept in the root, as TorchRL keeps it
            td["policy"] = TensorDict(hidden=torch.zeros(3, 4), batch_size=[3])  # nested outputs too
        given = td_lean["policy"]
        out_lean, td_lean = lean.step_and_maybe_reset(td_lean)
        out_generic, td_generic = generic.step_and_maybe_reset(td_generic)
        assert td_lean["policy"] is not given  # copied, as TorchRL's step_mdp copies nested outputs
        for a, b in ((out_lean, out_generic), (td_lean, td_generic)):
            assert list(a.keys(True, True)) == list(b.keys(True, True))
            for key in b.keys(True, True):
                assert a[key].dtype == b[key].dtype, key
                torch.testing.assert_close(a[key], b[key], rtol=0, atol=0, equal_nan=True, msg=str(key))
        resets += int(out_generic["next", "done"].sum())
    assert resets >= 3
    # What the lean path leaves to TorchRL's: a preset "next" (its keys the step does not write are kept), a
    # batch of another size.
    td = td_lean.clone()
    td["action"] = action
    td["next"] = TensorDict(note=torch.full((3, 1), 7.0), batch_size=[3])
    assert torch.equal(lean.step(td)["next", "note"], torch.full((3, 1), 7.0))
    with pytest.raises(RuntimeError, match="batch"):
        lean.step(td_lean[:2].clone())


def test_a_sensed_unicycle_step_reports_the_true_humans_and_the_heading_of_the_state():
    # The compiled step hands the env the humans' true states and writes the heading itself: both must be
    # the state's after the step, and the true states a tensor of their own.
    sensor = SensorConfig(fov=2.0, range=4.0, position_noise=0.1, dropout=0.2)
    env = CrowdNavEnv(3, 5, seed=1000, config=CrowdNavConfig(robot=DriveConfig("unicycle"), sensor=sensor))
    td = env.reset()
    gen = torch.Generator().manual_seed(0)
    for _ in range(30):
        td["action"] = torch.randint(81, (3,), generator=gen)
        out, td = env.step_and_maybe_reset(td)
        nxt = out["next"]
        running = ~nxt["done"].squeeze(-1)
        torch.testing.assert_close(nxt["human_states_true"][running], env.sim.true_humans(torch.float32)[running])
        torch.testing.assert_close(nxt["robot_state"][running, 8], env.sim.robot_heading[running].float())
        assert nxt["human_states_true"].data_ptr() != nxt["human_states"].data_ptr()
        assert not torch.equal(nxt["human_states_true"], nxt["human_states"])  # the noise and dropout
