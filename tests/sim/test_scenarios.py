"""The episode generators reproduce CrowdNav's CrowdSim draws exactly, seeded per episode."""

from __future__ import annotations

import numpy as np
import pytest
from numpy.linalg import norm

from sgnav.sim.scenarios import ScenarioConfig, generate_scenes

ROBOT = ((0.0, -4.0), (0.0, 4.0), 0.3)


def crowdnav_circle(seed, n, radius=4.0, v_pref=1.0, r=0.3, discomfort=0.2):
    """CrowdSim.generate_circle_crossing_human, transcribed (global numpy RNG re-seeded per case)."""
    np.random.seed(seed)
    agents, out = [ROBOT], []
    for _ in range(n):
        while True:
            angle = np.random.random() * np.pi * 2
            px_noise = (np.random.random() - 0.5) * v_pref
            py_noise = (np.random.random() - 0.5) * v_pref
            px = radius * np.cos(angle) + px_noise
            py = radius * np.sin(angle) + py_noise
            collide = False
            for p, g, ar in agents:
                min_dist = r + ar + discomfort
                if norm((px - p[0], py - p[1])) < min_dist or norm((px - g[0], py - g[1])) < min_dist:
                    collide = True
                    break
            if not collide:
                break
        agents.append(((px, py), (-px, -py), r))
        out.append(((px, py), (-px, -py)))
    return np.array(out)


def crowdnav_square(seed, n, width=10.0, r=0.3, discomfort=0.2):
    """CrowdSim.generate_square_crossing_human, transcribed."""
    np.random.seed(seed)
    agents, out = [ROBOT], []
    for _ in range(n):
        sign = -1 if np.random.random() > 0.5 else 1
        while True:
            px = np.random.random() * width * 0.5 * sign
            py = (np.random.random() - 0.5) * width
            if all(norm((px - p[0], py - p[1])) >= r + ar + discomfort for p, _, ar in agents):
                break
        while True:
            gx = np.random.random() * width * 0.5 * -sign
            gy = (np.random.random() - 0.5) * width
            if all(norm((gx - g[0], gy - g[1])) >= r + ar + discomfort for _, g, ar in agents):
                break
        agents.append(((px, py), (gx, gy), r))
        out.append(((px, py), (gx, gy)))
    return np.array(out)


@pytest.mark.parametrize(
    "scenario, ref, n",
    [
        ("circle_crossing", crowdnav_circle, 5),
        ("circle_crossing", crowdnav_circle, 12),
        ("square_crossing", crowdnav_square, 5),
        ("square_crossing", crowdnav_square, 20),
    ],
)
def test_scenes_equal_crowdnav_draws(scenario, ref, n):
    seeds = list(range(1000, 1060))
    scenes = generate_scenes(scenario, seeds, n)
    expected = np.stack([ref(s, n) for s in seeds])
    np.testing.assert_array_equal(scenes.human_pos, expected[:, :, 0])
    np.testing.assert_array_equal(scenes.human_goal, expected[:, :, 1])


def test_episode_depends_on_its_seed_only():
    alone = generate_scenes("circle_crossing", [1007], 5)
    among = generate_scenes("circle_crossing", [5, 1007, 3, 2000], 5)
    np.testing.assert_array_equal(alone.human_pos[0], among.human_pos[1])


def test_circle_goals_are_antipodes_and_starts_respect_spacing():
    scenes = generate_scenes("circle_crossing", range(200), 8)
    np.testing.assert_array_equal(scenes.human_goal, -scenes.human_pos)
    pos = np.concatenate([np.broadcast_to([0.0, -4.0], (200, 1, 2)), scenes.human_pos], 1)
    goal = np.concatenate([np.broadcast_to([0.0, 4.0], (200, 1, 2)), scenes.human_goal], 1)
    for k in range(1, 9):
        gap_pos = norm(pos[:, k : k + 1] - pos[:, :k], axis=-1)
        gap_goal = norm(pos[:, k : k + 1] - goal[:, :k], axis=-1)
        assert (gap_pos >= 0.8).all() and (gap_goal >= 0.8).all()


@pytest.mark.parametrize("bad", [-1, 2.5, "5", True, None])
def test_bad_crowd_sizes_are_named(bad):
    with pytest.raises(ValueError, match=f"num_humans must be a non-negative integer, got {bad!r}"):
        generate_scenes("circle_crossing", [0], bad)


def test_unknown_scenario_is_named():
    with pytest.raises(ValueError, match="unknown scenario 'spiral'"):
        generate_scenes("spiral", [0], 5)


def test_too_many_humans_for_the_circle_fails_clearly():
    with pytest.raises(ValueError, match=r"could not place human \d+ of num_humans=40 in circle_crossing"):
        generate_scenes("circle_crossing", [0], 40, ScenarioConfig(max_tries_per_human=200))
