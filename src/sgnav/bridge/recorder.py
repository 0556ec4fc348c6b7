"""``role=recorder``: every state, command, subgoal, attention, status and e-stop on the bus, to a ROS 2
bag in MCAP (``out/recording/``, :mod:`sgnav.bridge.recording`), a JSON-lines log and a figure."""

from __future__ import annotations

import json
import time
from typing import Any

import numpy as np
import zenoh
from omegaconf import DictConfig

from sgnav.bridge.listener import FleetListener
from sgnav.bridge.messages import CarState
from sgnav.bridge.node import ROBOT, polygon_lists
from sgnav.bridge.recording import BagWriter
from sgnav.sim.config import crowdnav_config


class RecorderNode(FleetListener):
    """Records every valid sample it hears in ``out/recording/`` (their CDR bytes) and the states and
    commands in ``recorder.jsonl``; plots the trajectories at exit."""

    def __init__(self, cfg: DictConfig) -> None:
        super().__init__(cfg, "recorder")
        self.out.mkdir(parents=True, exist_ok=True)
        self.file = (self.out / "recorder.jsonl").open("w")
        env = crowdnav_config(cfg.env)
        scene = env.scene
        episode = {
            "policy": cfg.policy.name,
            "seed": int(cfg.seed),
            "time_step": env.time_step,
            "robot_radius": scene.robot_radius,
            "human_radius": scene.human_radius,
            "goal_x": scene.robot_goal[0],
            "goal_y": scene.robot_goal[1],
            "obstacles": json.dumps(polygon_lists(scene.obstacles)),
        }
        self.obstacles = scene.obstacles
        self.bag = BagWriter(self.out / "recording", episode)
        self.paths: dict[str, list[tuple[float, float]]] = {}

    def write(self, row: dict) -> None:
        with self.lock:
            self.file.write(json.dumps(row) + "\n")

    def heard(
        self, topic: str, who: str | None, value: Any, sample: zenoh.Sample, ros_type: str, stamp: float | None
    ) -> None:
        """Every valid sample's bytes to the bag (with its header's stamp), each command to the log."""
        with self.lock:
            self.bag.write(
                str(sample.key_expr),
                ros_type,
                sample.payload.to_bytes(),
                time.time_ns(),
                None if stamp is None else round(stamp * 1e9),
            )
        if topic == "cmd_vel":
            self.write({"t": self.clock.now(), "kind": "cmd_vel", "car": who, "vx": value.vx, "vy": value.vy})

    def keep_state(self, car: str, state: CarState, now: float) -> None:
        super().keep_state(car, state, now)
        self.write({"t": now, "kind": "state", "car": car, "x": state.x, "y": state.y, "vx": state.vx, "vy": state.vy})
        with self.lock:
            self.paths.setdefault(car, []).append((state.x, state.y))

    def shutdown(self) -> None:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        with self.lock:
            self.file.close()
            self.bag.close()
            paths = {c: np.array(p) for c, p in self.paths.items() if p}
        from sgnav.eval.plots import draw_obstacles

        fig, ax = plt.subplots(figsize=(5, 5))
        draw_obstacles(ax, self.obstacles)
        for car, p in sorted(paths.items()):
            ax.plot(p[:, 0], p[:, 1], lw=2 if car == ROBOT else 1, label=car)
        ax.set_aspect("equal")
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
        ax.legend(fontsize=7)
        fig.savefig(self.out / "recorder.png", dpi=100)
        plt.close(fig)
