"""The gymnasium wrapper passes gymnasium's checker and follows CrowdNav's seeds."""

from __future__ import annotations

import warnings

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import sgnav.envs  # noqa: F401  (registers sgnav/CrowdNav-v0)
from sgnav.envs import CrowdNavEnv


def test_registered_env_passes_the_checker():
    env = gymnasium.make("sgnav/CrowdNav-v0")
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message=".*Box observation space (minimum|maximum) value is .*infinity")
        check_env(env.unwrapped)


def test_a_unicycle_passes_the_checker_with_its_heading():
    from sgnav.sim.config import CrowdNavConfig
    from sgnav.sim.drive import DriveConfig

    env = gymnasium.make("sgnav/CrowdNav-v0", config=CrowdNavConfig(robot=DriveConfig("unicycle")))
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message=".*Box observation space (minimum|maximum) value is .*infinity")
        check_env(env.unwrapped)
    obs, _ = env.reset(seed=1000)
    assert obs["robot_state"].shape == (9,) and obs["robot_state"][8] == pytest.approx(np.pi / 2)


def test_a_lidar_passes_the_checker_and_scans_as_the_batched_env():
    from sgnav.sim.config import CrowdNavConfig
    from sgnav.sim.lidar import LidarConfig
    from sgnav.sim.scenarios import ScenarioConfig
    from sgnav.sim.sensor import SensorConfig

    pillar = ((1.0, -0.5), (2.0, -0.5), (2.0, 0.5), (1.0, 0.5))
    cfg = CrowdNavConfig(scene=ScenarioConfig(obstacles=(pillar,)),
                         sensor=SensorConfig(lidar=LidarConfig(beams=90, noise=0.02, dropout=0.05)))  # fmt: skip
    env = gymnasium.make("sgnav/CrowdNav-v0", config=cfg)
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message=".*Box observation space (minimum|maximum) value is .*infinity")
        check_env(env.unwrapped)
    obs, _ = env.reset(seed=1003)
    assert obs["lidar"].shape == (90,) and obs["lidar"].dtype == np.float32
    np.testing.assert_array_equal(obs["lidar"], CrowdNavEnv(1, 5, seed=1003, config=cfg).reset()["lidar"][0].numpy())


def test_reset_seed_is_the_scenario_seed():
    env = gymnasium.make("sgnav/CrowdNav-v0", num_humans=5)
    obs, info = env.reset(seed=1004)
    assert info["scenario_seed"] == 1004
    expected = CrowdNavEnv(1, 5, seed=1004).reset()["human_states"][0].numpy()
    np.testing.assert_array_equal(obs["human_states"], expected)
    _, info = env.reset()
    assert info["scenario_seed"] == 1005


def test_episode_runs_to_an_outcome():
    env = gymnasium.make("sgnav/CrowdNav-v0", num_humans=5)
    env.reset(seed=1000)
    for _ in range(200):
        _, reward, terminated, truncated, info = env.step(0)
        if terminated or truncated:
            break
    assert info["outcome"] in ("collision", "timeout")


def test_bad_action_is_refused():
    env = gymnasium.make("sgnav/CrowdNav-v0").unwrapped
    env.reset(seed=0)
    with pytest.raises(ValueError, match="action must be an int in \\[0, 81\\), got 81"):
        env.step(81)
