"""The scenario modules: their walls by hand, crowds that depend on their seed only, never overlap and
keep clear of every obstacle, humans that stay out of the walls, and a scene config without its walls
refused."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import torch
from hypothesis import given, settings
from hypothesis import strategies as st
from torchrl.envs.utils import check_env_specs

from sgnav.config.schema import WALLED_SCENARIOS
from sgnav.envs.crowd_env import CrowdNavEnv
from sgnav.sim.config import CrowdNavConfig
from sgnav.sim.crowd_sim import CrowdSim
from sgnav.sim.obstacles import clearance
from sgnav.sim.scenarios import ScenarioConfig, generate_scenes, scenario_walls, with_walls
from sgnav.sim.scenes import MODULES

GEOMETRY = ScenarioConfig(circle_radius=4.0, square_width=12.0, passage_width=3.0)


def config(scenario: str, **scene: object) -> CrowdNavConfig:
    return CrowdNavConfig(scene=with_walls(scenario, dataclasses.replace(GEOMETRY, **scene)))


def test_walls_by_hand():
    assert scenario_walls("corridor", GEOMETRY) == (((-1.5, -6.0), (-1.5, 6.0)), ((1.5, -6.0), (1.5, 6.0)))
    doorway = dataclasses.replace(GEOMETRY, passage_width=2.0)
    assert scenario_walls("doorway", doorway) == (((-6.0, 0.0), (-1.0, 0.0)), ((1.0, 0.0), (6.0, 0.0)))
    assert scenario_walls("parallel_traffic", GEOMETRY) == scenario_walls("circle_crossing", GEOMETRY) == ()
    assert set(WALLED_SCENARIOS) == {name for name in MODULES if scenario_walls(name, GEOMETRY)}
    pillar = (((0.0, 0.0), (1.0, 0.0), (1.0, 1.0)),)
    cfg = with_walls("corridor", dataclasses.replace(GEOMETRY, obstacles=pillar))
    assert cfg.obstacles == scenario_walls("corridor", GEOMETRY) + pillar
    assert with_walls("corridor", cfg) is cfg


def test_a_scene_config_without_its_walls_is_refused():
    with pytest.raises(ValueError, match="lacks the corridor walls: build it with sgnav.sim.scenarios.with_walls"):
        CrowdSim(2, 3, "corridor", config=CrowdNavConfig(scene=GEOMETRY))
    with pytest.raises(ValueError, match="lacks the doorway walls"):
        generate_scenes("doorway", [0], 3, GEOMETRY)
    with pytest.raises(ValueError, match="unknown scenario 'hallway'"):
        generate_scenes("hallway", [0], 3, GEOMETRY)


@pytest.mark.parametrize("scenario", sorted(MODULES))
def test_an_episode_depends_on_its_seed_only(scenario):
    cfg = config(scenario).scene
    alone = generate_scenes(scenario, [1007], 5, cfg)
    among = generate_scenes(scenario, [5, 1007, 3, 2000], 5, cfg)
    np.testing.assert_array_equal(alone.human_pos[0], among.human_pos[1])
    np.testing.assert_array_equal(alone.human_goal[0], among.human_goal[1])
    other = generate_scenes(scenario, [1008], 5, cfg)
    assert not np.array_equal(alone.human_pos, other.human_pos)


def pairwise_clear(points: np.ndarray, radius: np.ndarray, margin: float) -> bool:
    dist = np.linalg.norm(points[:, None] - points[None], axis=-1)
    need = radius[:, None] + radius[None] + margin
    return bool((dist[~np.eye(len(points), dtype=bool)] >= need[~np.eye(len(points), dtype=bool)]).all())


@settings(max_examples=25, deadline=None)
@given(
    scenario=st.sampled_from(sorted(MODULES)),
    seed=st.integers(0, 2**32 - 1),
    n=st.integers(0, 6),
    mode=st.sampled_from(["none", "uniform"]),
    pillar=st.booleans(),
)
def test_crowds_never_overlap_and_keep_clear_of_obstacles(scenario, seed, n, mode, pillar):
    obstacles = (((-2.5, 1.5), (-2.0, 1.5), (-2.0, 2.0), (-2.5, 2.0)),) if pillar else ()
    cfg = config(scenario, obstacles=obstacles)
    div = dataclasses.replace(cfg.diversity, mode=mode)
    sc = generate_scenes(scenario, [seed], n, cfg.scene, div)
    pos, goal, radius = sc.human_pos[0], sc.human_goal[0], sc.attributes.radius[0]
    margin = cfg.scene.discomfort_dist
    robot_r = np.array([cfg.scene.robot_radius])
    assert pairwise_clear(np.vstack([cfg.scene.robot_start, pos]), np.concatenate([robot_r, radius]), margin)
    assert pairwise_clear(np.vstack([cfg.scene.robot_goal, goal]), np.concatenate([robot_r, radius]), margin)
    if cfg.scene.obstacles and n:
        assert (clearance(pos, cfg.scene.obstacles) >= radius + margin).all()
        assert (clearance(goal, cfg.scene.obstacles) >= radius + margin).all()
    if mode == "uniform" and n:
        assert ((0.5 <= sc.attributes.v_pref) & (sc.attributes.v_pref < 1.5)).all()
        assert ((0.3 <= radius) & (radius < 0.5)).all()


def test_scenario_shapes_by_their_definitions():
    seeds, cfg = range(200), GEOMETRY
    par = generate_scenes("parallel_traffic", seeds, 5, cfg)
    assert (np.abs(par.human_pos[..., 0]) <= 1.5).all() and (np.abs(par.human_pos[..., 1]) <= 4.0).all()
    assert ((np.abs(par.human_goal[..., 1]) >= 4.0) & (np.abs(par.human_goal[..., 1]) <= 6.0)).all()
    assert 0.3 < (par.human_goal[..., 1] > 0).mean() < 0.7  # both ways
    per = generate_scenes("perpendicular_traffic", seeds, 5, cfg)
    np.testing.assert_array_equal(per.human_goal[..., 1], per.human_pos[..., 1])
    np.testing.assert_array_equal(np.abs(per.human_goal[..., 0]), 6.0)
    assert (np.sign(per.human_goal[..., 0]) != np.sign(per.human_pos[..., 0])).all()
    door_cfg = config("doorway", passage_width=2.0).scene
    door = generate_scenes("doorway", seeds, 5, door_cfg)
    np.testing.assert_array_equal(door.human_goal, -door.human_pos)
    assert (np.abs(door.human_pos[..., 1]) >= 1.0).all()


@pytest.mark.parametrize("scenario, width", [("corridor", 3.0), ("doorway", 2.0)])
def test_orca_humans_stay_out_of_the_walls(scenario, width):
    cfg = config(scenario, passage_width=width)
    sim = CrowdSim(16, 6, scenario, config=cfg)
    sim.reset_rows(torch.arange(16), np.arange(1000, 1016))
    crossed = 0
    side = None
    for _ in range(60):
        sim.step(torch.zeros(16, 2, dtype=torch.float64))
        pos, radius = sim.human_pos.reshape(-1, 2).numpy(), sim.human_radius.reshape(-1).numpy()
        # RVO2 keeps a human's disc out of every obstacle, up to float32 rounding.
        assert (clearance(pos, cfg.scene.obstacles) >= radius - 1e-3).all()
        if scenario == "doorway":
            now = np.sign(pos[:, 1])
            crossed += int((side is not None) * (now != side).sum())
            side = now
        else:
            # Along the walls (a crowd may push a human past the corridor's open end).
            inside = np.abs(pos[:, 1]) <= GEOMETRY.square_width / 2
            assert (np.abs(pos[inside, 0]) + radius[inside] <= width / 2 + 1e-3).all()
    if scenario == "doorway":
        assert crossed > 0  # some humans do get through the gap


@pytest.mark.parametrize("scenario", ["corridor", "doorway"])
def test_the_env_with_walls_passes_torchrl_checks(scenario):
    cfg = config(scenario, passage_width=2.0)
    env = CrowdNavEnv(num_envs=3, num_humans=4, scenario=scenario, config=dataclasses.replace(cfg, obstacle_points=3))
    check_env_specs(env, seed=0)
    td = env.reset()
    # Two walls, one edge each: two real points and one padded row.
    assert td["obstacle_points"].shape == (3, 3, 3)
    assert td["obstacle_points"][..., 2].tolist() == [[1.0, 1.0, 0.0]] * 3
