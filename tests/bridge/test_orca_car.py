"""The ORCA cars' decision: a CrowdNav human's ORCA velocity among the other cars and the scene's walls."""

from __future__ import annotations

import torch
from hydra import compose, initialize_config_dir

from sgnav._conf import CONF_DIR
from sgnav.bridge.messages import CarState
from sgnav.bridge.orca_car import orca_command
from sgnav.sim.config import crowdnav_config
from sgnav.sim.obstacles import ObstacleSet
from sgnav.sim.orca import orca_velocities


def corridor():
    with initialize_config_dir(str(CONF_DIR), version_base="1.3"):
        return crowdnav_config(compose("bridge", ["env=corridor", "env.num_humans=2"]).env)


def test_an_orca_car_stops_at_the_corridors_wall_as_rvo2_would():
    env = corridor()  # walls at x = +-1.5 m
    walls = ObstacleSet(env.scene.obstacles)
    car = CarState("car_0", 0.0, 1.0, 0.0, 0.0, 0.0)
    robot = CarState("robot", 0.0, -1.0, -3.0, 0.0, 0.0)
    goal = torch.tensor([4.0, 0.0], dtype=torch.float64)  # through the right wall
    vx, vy = orca_command([car, robot], goal, env, walls)
    # Against a wall 0.5 m away, its ORCA (radius 0.3 + margin) may close the gap only over time_horizon_obst.
    assert 0.0 <= vx <= (0.5 - 0.3 - env.orca.radius_margin) / env.orca.time_horizon_obst + 1e-6
    assert orca_command([car, robot], goal, env)[0] > 0.99  # blind to the walls it walks on at v_pref
    # The same velocity as the simulator's ORCA of that agent (float32, RVO2-exact, tested against pyrvo).
    pos = torch.tensor([[1.0, 0.0], [-1.0, -3.0]])
    radius = torch.tensor([env.scene.human_radius, env.scene.robot_radius]) + env.orca.radius_margin
    pref = torch.tensor([[1.0, 0.0], [0.0, 0.0]])
    speed = torch.tensor([env.scene.human_v_pref] * 2)
    new = orca_velocities(
        pos, torch.zeros(2, 2), radius, pref, speed, time_step=env.time_step, time_horizon=env.orca.time_horizon,
        neighbor_dist=env.orca.neighbor_dist, max_neighbors=env.orca.max_neighbors, obstacles=walls,
        time_horizon_obst=env.orca.time_horizon_obst,
    )  # fmt: skip
    assert (vx, vy) == (float(new[0, 0]), float(new[0, 1]))
