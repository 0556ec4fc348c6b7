"""A crowd size per episode (``env.num_humans_min``): counts drawn from the scenario seed, the first k
humans of the padded crowd are the crowd of k, and a padded human never affects anything."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
import torch
from torchrl.envs.utils import check_env_specs

from sgnav.envs import CrowdNavEnv
from sgnav.sim.config import CrowdNavConfig
from sgnav.sim.crowd_sim import CrowdSim
from sgnav.sim.human_models import STATIC
from sgnav.sim.scenarios import ScenarioConfig, crowd_sizes, generate_scenes, with_walls
from sgnav.sim.sensor import SensorConfig

RANGE = CrowdNavConfig(scene=ScenarioConfig(num_humans_min=2))


def test_counts_are_uniform_in_the_range_and_a_function_of_the_seed():
    seeds = np.arange(3000)
    counts = crowd_sizes(seeds, 6, 2)
    assert counts.min() == 2 and counts.max() == 6
    shares = np.bincount(counts, minlength=7)[2:] / counts.size
    np.testing.assert_allclose(shares, 0.2, atol=0.03)
    assert np.array_equal(crowd_sizes(seeds[500:510], 6, 2), counts[500:510])  # whatever else is drawn
    assert (crowd_sizes(seeds, 6, None) == 6).all() and (crowd_sizes(seeds, 6, 6) == 6).all()
    with pytest.raises(ValueError, match="num_humans_min"):
        crowd_sizes(seeds, 6, 7)


@pytest.mark.parametrize("scenario", ["circle_crossing", "corridor"])
def test_the_first_k_humans_are_the_crowd_of_k_and_the_rest_stand_far_away(scenario):
    scene = with_walls(scenario, replace(RANGE.scene, num_humans_min=1))
    seeds = np.arange(1000, 1012)
    padded = generate_scenes(scenario, seeds, 5, scene)
    counts = padded.present.sum(1)
    assert len(set(counts.tolist())) > 2
    for i, (seed, k) in enumerate(zip(seeds, counts, strict=True)):
        alone = generate_scenes(scenario, [seed], int(k), replace(scene, num_humans_min=None))
        np.testing.assert_array_equal(padded.human_pos[i, :k], alone.human_pos[0])
        np.testing.assert_array_equal(padded.human_goal[i, :k], alone.human_goal[0])
        assert padded.present[i].tolist() == [j < k for j in range(5)]
        far = padded.human_pos[i, k:]
        assert (np.abs(far) > 5000).all() and np.array_equal(far, padded.human_goal[i, k:])
        assert (padded.model[i, k:] == STATIC).all()


@pytest.mark.parametrize("backend", ["numba", "torch"])
def test_a_padded_human_changes_nothing_of_the_episode(backend):
    seeds = np.arange(1000, 1008)
    counts = crowd_sizes(seeds, 6, 2)
    padded = CrowdSim(len(seeds), 6, config=RANGE, backend=backend)
    padded.reset_rows(torch.arange(len(seeds)), seeds)
    up = torch.tensor([[0.0, 0.7]], dtype=torch.float64)
    for seed, k in zip(seeds, counts, strict=True):
        alone = CrowdSim(1, int(k), backend=backend)
        alone.reset_rows(torch.zeros(1, dtype=torch.long), np.array([seed]))
        mine = CrowdSim(1, 6, config=RANGE, backend=backend)
        mine.reset_rows(torch.zeros(1, dtype=torch.long), np.array([seed]))
        for _ in range(30):
            a, b = alone.step(up, torch.float64), mine.step(up, torch.float64)
            for name in ("outcome", "reward", "d_min"):
                assert torch.equal(getattr(a, name), getattr(b, name)), name
            torch.testing.assert_close(mine.human_pos[:, :k], alone.human_pos, rtol=0, atol=1e-12)
            assert torch.equal(b.human_mask[0], torch.arange(6) < k)
            assert not b.human_states[0, k:].any()
        assert (mine.human_pos[0, k:].abs() > 5000).all()
    assert torch.equal(padded.human_present, torch.from_numpy(np.arange(6) < counts[:, None]))


def test_the_env_says_who_takes_part_and_hides_the_padding_from_the_sensor():
    cfg = replace(RANGE, sensor=SensorConfig(range=6.0, position_noise=0.05))
    env = CrowdNavEnv(4, 6, seed=1000, config=cfg)
    check_env_specs(env)
    td = env.reset()
    present = td["human_present"]
    counts = crowd_sizes(td["scenario_seed"].numpy(), 6, 2)
    assert torch.equal(present, torch.from_numpy(np.arange(6) < counts[:, None]))
    assert not (td["human_mask"] & ~present).any()
    assert (td["human_states_true"][~present][:, :2].abs() > 5000).all()
    assert "human_present" not in CrowdNavEnv(2, 5).observation_spec.keys()
