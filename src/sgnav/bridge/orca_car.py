"""``role=orca``: an obstacle car that plays a CrowdNav human."""

from __future__ import annotations

import torch
from omegaconf import DictConfig

from sgnav.bridge.car import CarNode
from sgnav.bridge.messages import CarState
from sgnav.bridge.node import ROBOT
from sgnav.sim.config import CrowdNavConfig
from sgnav.sim.kinematics import preferred_velocity
from sgnav.sim.obstacles import ObstacleSet
from sgnav.sim.orca import orca_velocities
from sgnav.sim.scenarios import generate_scenes


class OrcaNode(CarNode):
    """An obstacle car that behaves as a CrowdNav human: ORCA towards its goal, seeing the other ORCA
    cars and the robot only when ``env.robot_visible``, and avoiding the scene's obstacles as RVO2 does."""

    def __init__(self, cfg: DictConfig, car_id: str) -> None:
        super().__init__(cfg, car_id)
        if car_id == ROBOT:
            raise ValueError("the robot runs role=robot")
        self.index = int(car_id.split("_")[1])
        scenes = generate_scenes(cfg.env.scenario, [int(cfg.seed)], int(cfg.env.num_humans), self.env.scene)
        self.goal = torch.as_tensor(scenes.human_goal[0, self.index], dtype=torch.float64)
        self.obstacles = scene_obstacles(self.env)

    def decide(self, own: CarState, others: dict[str, CarState]) -> tuple[float, float]:
        seen = [others[c] for c in self.cars if c in others and (c != ROBOT or self.cfg.env.robot_visible)]
        return orca_command([own, *seen], self.goal, self.env, self.obstacles)


def scene_obstacles(env: CrowdNavConfig) -> ObstacleSet | None:
    """The scene's obstacles as RVO2 processes them (``env.scene.obstacles``); None where it has none."""
    return ObstacleSet(env.scene.obstacles) if env.scene.obstacles else None


def orca_command(
    agents: list[CarState], goal: torch.Tensor, env: CrowdNavConfig, obstacles: ObstacleSet | None = None
) -> tuple[float, float]:
    """The ORCA velocity (m/s, world frame) of ``agents[0]``, a CrowdNav human heading for ``goal`` [2] (m),
    among the other ``agents`` (the robot among them has the robot's radius) and the static ``obstacles``
    (the scene's, ``env.scene.obstacles``; None: none)."""
    scene, orca = env.scene, env.orca
    pos = torch.tensor([[a.x, a.y] for a in agents], dtype=torch.float64)
    vel = torch.tensor([[a.vx, a.vy] for a in agents], dtype=torch.float64)
    radius = torch.tensor(
        [(scene.robot_radius if a.car_id == ROBOT else scene.human_radius) + orca.radius_margin for a in agents]
    )
    pref = torch.zeros_like(pos)
    pref[0] = preferred_velocity(pos[0], goal)
    speed = torch.full((len(agents),), scene.human_v_pref)
    new = orca_velocities(
        pos.float(),
        vel.float(),
        radius.float(),
        pref.float(),
        speed.float(),
        time_step=env.time_step,
        time_horizon=orca.time_horizon,
        neighbor_dist=orca.neighbor_dist,
        max_neighbors=orca.max_neighbors,
        obstacles=obstacles,
        time_horizon_obst=orca.time_horizon_obst,
    )
    return float(new[0, 0]), float(new[0, 1])


def compile_orca(env: CrowdNavConfig) -> None:
    """Compile the ORCA cars' kernel in this process, into numba's on-disk cache, so that cars started
    afterwards load it instead of each compiling it at the same time (from a cold cache, three cars
    compiling side by side on a loaded 2-core machine outlasted the world's 60 s start timeout)."""
    agents = [CarState("car_0", 0.0, 0.0, 0.0, 0.0, 0.0), CarState(ROBOT, 0.0, 1.0, 0.0, 0.0, 0.0)]
    orca_command(agents, torch.zeros(2, dtype=torch.float64), env, scene_obstacles(env))
