"""``role=recorder``: every state and command on the bus, to a file and a figure."""

from __future__ import annotations

import json

import numpy as np
import zenoh
from omegaconf import DictConfig

from sgnav.bridge.commands import command_format
from sgnav.bridge.messages import CarState
from sgnav.bridge.node import ROBOT, StateListener


class RecorderNode(StateListener):
    """Writes every state and command it hears to ``recorder.jsonl``; plots the trajectories at exit."""

    def __init__(self, cfg: DictConfig) -> None:
        super().__init__(cfg, "recorder")
        self.out.mkdir(parents=True, exist_ok=True)
        self.file = (self.out / "recorder.jsonl").open("w")
        self.paths: dict[str, list[tuple[float, float]]] = {}
        self.formats = {c: command_format(cfg, c) for c in self.cars}

    def write(self, row: dict) -> None:
        with self.lock:
            self.file.write(json.dumps(row) + "\n")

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
            self.write({"t": now, "kind": "cmd_vel", "car": car, "vx": cmd.vx, "vy": cmd.vy})

    def yaw(self, car: str) -> float:
        """The car's last known yaw (rad), to read a base_link command in the world frame."""
        with self.lock:
            return self.states[car][0].yaw if car in self.states else 0.0

    def setup(self) -> None:
        super().setup()
        self.session.declare_subscriber("sgnav/*/cmd_vel", self.on_command)

    def shutdown(self) -> None:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        with self.lock:
            self.file.close()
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
