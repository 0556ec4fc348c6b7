"""``role=recorder``: every state, command, subgoal and e-stop on the bus, to a ROS 2 bag in MCAP
(``out/recording/``, :mod:`sgnav.bridge.recording`), a JSON-lines log and a figure."""

from __future__ import annotations

import json
import time

import numpy as np
import zenoh
from omegaconf import DictConfig

from sgnav.bridge.commands import command_format
from sgnav.bridge.messages import BOOL, ODOMETRY, CarState, decode_state
from sgnav.bridge.node import ROBOT, StateListener
from sgnav.bridge.recording import BagWriter
from sgnav.sim.config import crowdnav_config


class RecorderNode(StateListener):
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
        }
        self.bag = BagWriter(self.out / "recording", episode)
        self.paths: dict[str, list[tuple[float, float]]] = {}
        self.formats = {c: command_format(cfg, c) for c in self.cars}

    def write(self, row: dict) -> None:
        with self.lock:
            self.file.write(json.dumps(row) + "\n")

    def record(self, sample: zenoh.Sample, ros_type: str, stamp: float | None = None) -> None:
        """An accepted sample's bytes to the bag (``stamp``: its header's, s)."""
        with self.lock:
            self.bag.write(
                str(sample.key_expr),
                ros_type,
                sample.payload.to_bytes(),
                time.time_ns(),
                None if stamp is None else round(stamp * 1e9),
            )

    def on_state(self, sample: zenoh.Sample) -> None:
        got = self.accept(sample, "state", lambda p, e, car: decode_state(p, e, car, self.known))
        if got is not None:
            self.record(sample, ODOMETRY, got[1].stamp)
            self.keep_state(*got, self.clock.now())

    def on_subgoal(self, sample: zenoh.Sample) -> None:
        got = self.accept(sample, "subgoal", lambda p, e, car: decode_state(p, e, car, self.known))
        if got is not None:
            self.record(sample, ODOMETRY, got[1].stamp)

    def on_estop(self, sample: zenoh.Sample) -> None:
        if self.estop_sample(sample) is not None:
            self.record(sample, BOOL)

    def keep_state(self, car: str, state: CarState, now: float) -> None:
        super().keep_state(car, state, now)
        self.write({"t": now, "kind": "state", "car": car, "x": state.x, "y": state.y, "vx": state.vx, "vy": state.vy})
        with self.lock:
            self.paths.setdefault(car, []).append((state.x, state.y))

    def on_command(self, sample: zenoh.Sample) -> None:
        now = self.clock.now()
        got = self.accept(sample, "cmd", lambda p, e, car: self.formats[car].decode(p, e, car, self.yaw(car), now))
        if got is not None:
            car, cmd = got
            stamped = self.formats[car].message != "twist"  # a plain Twist has no stamp of its own
            self.record(sample, self.formats[car].ros_type, cmd.stamp if stamped else None)
            self.write({"t": now, "kind": "cmd_vel", "car": car, "vx": cmd.vx, "vy": cmd.vy})

    def yaw(self, car: str) -> float:
        """The car's last known yaw (rad), to read a base_link command in the world frame."""
        with self.lock:
            return self.states[car][0].yaw if car in self.states else 0.0

    def setup(self) -> None:
        super().setup()
        self.session.declare_subscriber("sgnav/*/cmd_vel", self.on_command)
        self.session.declare_subscriber("sgnav/*/subgoal", self.on_subgoal)
        self.declare_estop_subscribers(self.on_estop, "*")

    def shutdown(self) -> None:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        with self.lock:
            self.file.close()
            self.bag.close()
            paths = {c: np.array(p) for c, p in self.paths.items() if p}
        fig, ax = plt.subplots(figsize=(5, 5))
        for car, p in sorted(paths.items()):
            ax.plot(p[:, 0], p[:, 1], lw=2 if car == ROBOT else 1, label=car)
        ax.set_aspect("equal")
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
        ax.legend(fontsize=7)
        fig.savefig(self.out / "recorder.png", dpi=100)
        plt.close(fig)
