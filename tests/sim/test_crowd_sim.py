"""CrowdSim: the compiled step and the tensor step give the same episodes; the gymnasium view equals the TorchRL one."""

from __future__ import annotations

import gymnasium
import numpy as np
import pytest
import torch

import sgnav.envs  # noqa: F401  (registers sgnav/CrowdNav-v0)
from sgnav.envs import CrowdNavEnv
from sgnav.sim.config import CrowdNavConfig
from sgnav.sim.crowd_sim import CrowdSim
from sgnav.sim.obstacles import clearance
from sgnav.sim.rewards import Outcome
from sgnav.sim.scenarios import ScenarioConfig

from .lockstep import lockstep

KEYS = ("human_states", "robot_state", "reward", "d_min", "outcome", "done", "scenario_seed")
UP = 1 + 4 * 5 + 4  # CrowdNav's action at heading pi/2 (rotation 4 of 16), fastest of 5 speeds


@pytest.mark.parametrize(
    "num_humans, scenario, visible, diversity",
    [
        (5, "circle_crossing", False, "none"),
        (5, "circle_crossing", True, "none"),
        (10, "square_crossing", False, "uniform"),
        (5, "circle_crossing", False, "paper"),
        (0, "circle_crossing", False, "none"),
    ],
    indirect=["diversity"],
)
def test_compiled_and_tensor_steps_give_the_same_episodes(num_humans, scenario, visible, diversity):
    cfg = CrowdNavConfig(diversity=diversity)
    envs = [CrowdNavEnv(12, num_humans, scenario, visible, 1000, config=cfg, backend=b) for b in ("numba", "torch")]
    gen = torch.Generator().manual_seed(0)
    finished = 0
    for outs in lockstep(envs, (torch.randint(0, 81, (12,), generator=gen) for _ in range(150))):
        for key in KEYS:
            torch.testing.assert_close(outs[0][key], outs[1][key], atol=0, rtol=0, msg=key)
        finished += int(outs[0]["done"].sum())
    assert finished >= 12  # the comparison crossed resets


@pytest.mark.parametrize("scene", ["circle", "corridor with mixed humans"])
def test_parallel_step_equals_the_serial_one(scene):
    from sgnav.sim.human_models import HumanModelConfig
    from sgnav.sim.scenarios import with_walls

    scenario, visible, cfg = "circle_crossing", False, CrowdNavConfig()
    if scene != "circle":
        # Obstacles (a tuple of arrays among the kernel's arrays), every human model, partial reactivity.
        humans = HumanModelConfig(model="mixture", mixture=(0.2, 0.2, 0.2, 0.2, 0.2), reactivity=0.5)
        scenario, visible = "corridor", True
        cfg = CrowdNavConfig(scene=with_walls("corridor", ScenarioConfig(square_width=12.0)), humans=humans)
    threads = torch.get_num_threads()
    results = []
    try:
        for t in (1, 2):
            torch.set_num_threads(t)
            env = CrowdNavEnv(420, 5, scenario, visible, seed=1000, config=cfg)  # 2100 agents: two worker threads
            td = env.reset()
            assert torch.get_num_threads() == t  # numba's thread pool left torch's count alone
            for _ in range(30):
                td["action"] = torch.full((420,), 12)
                td = env.step(td)["next"]
            assert env.sim._work()[0][0].shape[0] == t  # the kernel ran on t threads
            results.append(td)
    finally:
        torch.set_num_threads(threads)
    for key in KEYS:
        torch.testing.assert_close(results[0][key], results[1][key], atol=0, rtol=0)


def test_gym_env_equals_the_torchrl_env():
    gym_env = gymnasium.make("sgnav/CrowdNav-v0", num_humans=5).unwrapped
    rng = np.random.default_rng(1)
    for seed in (1000, 1001):
        env = CrowdNavEnv(1, 5, seed=seed)
        td = env.reset()
        obs, info = gym_env.reset(seed=seed)
        np.testing.assert_array_equal(obs["human_states"], td["human_states"][0].numpy())
        for _ in range(100):
            action = int(rng.integers(81))
            td["action"] = torch.tensor([action])
            nxt = env.step(td)["next"]
            obs, reward, terminated, truncated, info = gym_env.step(action)
            np.testing.assert_array_equal(obs["robot_state"], nxt["robot_state"][0].numpy())
            np.testing.assert_array_equal(obs["human_states"], nxt["human_states"][0].numpy())
            assert reward == float(nxt["reward"][0, 0])
            assert (terminated, truncated) == (bool(nxt["terminated"][0, 0]), bool(nxt["truncated"][0, 0]))
            if terminated or truncated:
                break
            td = nxt
        assert terminated or truncated


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"backend": "jax"}, "unknown backend 'jax'"),
        ({"num_envs": 0}, "num_envs must be a positive integer"),
        ({"scenario": "mixed"}, "unknown scenario"),
    ],
)
def test_bad_arguments_are_named(kwargs, message):
    args = {"num_envs": 2, **kwargs}
    with pytest.raises(ValueError, match=message):
        CrowdSim(**args)


@pytest.mark.skipif(not torch.cuda.is_available(), reason="needs CUDA")
def test_cuda_episodes_follow_the_cpu_ones():
    cpu, gpu = CrowdNavEnv(64, 5, seed=1000), CrowdNavEnv(64, 5, seed=1000, device="cuda")
    td_c, td_g = cpu.reset(), gpu.reset()
    for _ in range(20):
        td_c["action"] = torch.full((64,), 30)
        td_g["action"] = torch.full((64,), 30, device="cuda")
        td_c, td_g = cpu.step(td_c)["next"], gpu.step(td_g)["next"]
    torch.testing.assert_close(td_g["human_states"].cpu(), td_c["human_states"], atol=1e-4, rtol=0)


@pytest.mark.parametrize("visible", [False, True])
def test_humans_avoid_the_scene_obstacles_alike_in_both_steps(visible):
    pillar = ((-0.7, -0.7), (0.7, -0.7), (0.7, 0.7), (-0.7, 0.7))
    walled = CrowdNavConfig(scene=ScenarioConfig(obstacles=(pillar,)))
    runs = {}
    for name, cfg, backend in (("numba", walled, "numba"), ("torch", walled, "torch"), ("open", None, "numba")):
        env = CrowdNavEnv(8, 5, "circle_crossing", visible, 1000, config=cfg, backend=backend)
        td, states = env.reset(), []
        for _ in range(40):
            td["action"] = torch.zeros(8, dtype=torch.long)  # the robot stands still on the circle
            td = env.step(td)["next"]
            states.append(td["human_states"])
        runs[name] = torch.stack(states)
    torch.testing.assert_close(runs["numba"], runs["torch"], atol=0, rtol=0)
    assert (runs["numba"] - runs["open"]).abs().amax() > 0.5  # the pillar changed the humans' paths
    # No human's disc ever overlaps the pillar (its centre stays a radius outside every edge).
    assert clearance(runs["numba"][..., :2].reshape(-1, 2).numpy(), [pillar]).min() >= 0.3 - 1e-3


def _walled(*polygons) -> CrowdNavConfig:
    return CrowdNavConfig(scene=ScenarioConfig(obstacles=polygons))


@pytest.mark.parametrize("backend", ["numba", "torch"])
def test_the_robot_collides_with_a_wall_across_its_path(backend):
    # Straight up from (0, -4) at 1 m/s: step k ends at y = -4 + 0.25 k, and the wall y = -2 is
    # 2 - 0.25 k m from that end, so d_min = 2 - 0.25 k - 0.3 until step 7 dips below zero.
    wall, aside = ((-1.0, -2.0), (1.0, -2.0)), ((2.5, -3.0), (2.5, 3.0))
    env = CrowdNavEnv(2, 0, config=_walled(wall, aside), action_type="velocity", backend=backend)
    td, d_min, outcome, hit = env.reset(), [], [], []
    for _ in range(7):
        td["action"] = torch.tensor([[0.0, 1.0]] * 2)
        td = env.step(td)["next"]
        d_min.append(td["d_min"][0, 0].item())
        outcome.append(td["outcome"][0, 0].item())
        hit.append(td["collision_obstacle"][0, 0].item())
    assert d_min == pytest.approx([1.7 - 0.25 * k for k in range(1, 8)], abs=1e-6)
    assert outcome == [Outcome.RUNNING] * 6 + [Outcome.COLLISION] and hit == [False] * 6 + [True]
    assert td["reward"][0, 0].item() == pytest.approx(env.cfg.reward.collision_penalty)
    assert env.reset()["collision_obstacle"].sum() == 0  # cleared with the episode


@pytest.mark.parametrize("backend", ["numba", "torch"])
def test_a_wall_beside_the_path_counts_in_d_min_only(backend):
    env = CrowdNavEnv(1, 0, config=_walled(((1.0, -5.0), (1.0, 5.0))), action_type="velocity", backend=backend)
    td, outcome = env.reset(), []
    for _ in range(31):
        td["action"] = torch.tensor([[0.0, 1.0]])
        td = env.step(td)["next"]
        assert td["d_min"].item() == pytest.approx(0.7)  # 1 m from the wall, less the robot's radius
        outcome.append(td["outcome"].item())
    assert outcome == [Outcome.RUNNING] * 30 + [Outcome.SUCCESS]


def test_both_steps_agree_on_collisions_with_humans_and_obstacles():
    pillar = ((-0.6, -0.6), (0.6, -0.6), (0.6, 0.6), (-0.6, 0.6))
    cfg = _walled(pillar, ((-3.0, -2.5), (-1.5, -2.0)), ((1.5, 2.0), (3.0, 2.5)))
    envs = [CrowdNavEnv(16, 5, seed=1000, config=cfg, backend=b) for b in ("numba", "torch")]
    gen = torch.Generator().manual_seed(1)
    hits = {True: 0, False: 0}

    def actions():
        # Half the time full speed towards the goal (+y), through the pillar's place; else at random.
        for _ in range(120):
            action = torch.randint(0, 81, (16,), generator=gen)
            yield torch.where(torch.rand(16, generator=gen) < 0.5, UP, action)

    for outs in lockstep(envs, actions()):
        for key in (*KEYS, "collision_obstacle"):
            torch.testing.assert_close(outs[0][key], outs[1][key], atol=0, rtol=0, msg=key)
        collided = outs[0]["outcome"] == Outcome.COLLISION
        wall = outs[0]["collision_obstacle"]
        assert not (wall & ~collided).any()
        hits[True] += int(wall.sum())
        hits[False] += int((collided & ~wall).sum())
    assert hits[True] >= 5 and hits[False] >= 5, hits  # both kinds of collision were compared
