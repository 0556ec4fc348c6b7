"""``role=orca``: an obstacle car that plays a CrowdNav human."""

from __future__ import annotations

import torch
from omegaconf import DictConfig

from sgnav.bridge.car import CarNode
from sgnav.bridge.messages import CarState
from sgnav.bridge.node import ROBOT
from sgnav.sim.kinematics import preferred_velocity
from sgnav.sim.orca import orca_velocities
from sgnav.sim.scenarios import generate_scenes


class OrcaNode(CarNode):
    """An obstacle car that behaves as a CrowdNav human: ORCA towards its goal, seeing the other ORCA
    cars and the robot only when ``env.robot_visible``."""

    def __init__(self, cfg: DictConfig, car_id: str) -> None:
        super().__init__(cfg, car_id)
        if car_id == ROBOT:
            raise ValueError("the robot runs role=robot")
        self.index = int(car_id.split("_")[1])
        scenes = generate_scenes(cfg.env.scenario, [int(cfg.seed)], int(cfg.env.num_humans), self.env.scene)
        self.goal = torch.as_tensor(scenes.human_goal[0, self.index], dtype=torch.float64)

    def decide(self, own: CarState, others: dict[str, CarState]) -> tuple[float, float]:
        cfg, scene = self.env, self.env.scene
        seen = [others[c] for c in self.cars if c in others and (c != ROBOT or self.cfg.env.robot_visible)]
        agents = [own, *seen]
        pos = torch.tensor([[a.x, a.y] for a in agents], dtype=torch.float64)
        vel = torch.tensor([[a.vx, a.vy] for a in agents], dtype=torch.float64)
        radius = torch.tensor(
            [(scene.robot_radius if a.car_id == ROBOT else scene.human_radius) + cfg.orca.radius_margin for a in agents]
        )
        pref = torch.zeros_like(pos)
        pref[0] = preferred_velocity(pos[0], self.goal)
        speed = torch.full((len(agents),), scene.human_v_pref)
        new = orca_velocities(
            pos.float(),
            vel.float(),
            radius.float(),
            pref.float(),
            speed.float(),
            time_step=cfg.time_step,
            time_horizon=cfg.orca.time_horizon,
            neighbor_dist=cfg.orca.neighbor_dist,
            max_neighbors=cfg.orca.max_neighbors,
        )
        return float(new[0, 0]), float(new[0, 1])
