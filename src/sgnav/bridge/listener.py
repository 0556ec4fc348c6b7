"""A node that hears everything the fleet says, the base of the recorder and the ground station: every
car's state and command, the robot's subgoal and attention, every node's status and every e-stop, each
decoded as strictly as the cars decode them (rejections counted) and handed to :meth:`FleetListener.heard`."""

from __future__ import annotations

from typing import Any

import zenoh
from omegaconf import DictConfig

from sgnav.bridge.commands import command_format
from sgnav.bridge.messages import (
    BOOL,
    DIAGNOSTIC_STATUS,
    FLOAT32_ARRAY,
    ODOMETRY,
    decode_attention,
    decode_state,
    decode_status,
)
from sgnav.bridge.node import StateListener, fleet_nodes

TOPICS = ("state", "cmd_vel", "subgoal", "attention", "status", "estop")
"""What :meth:`FleetListener.heard` is told about (its ``topic``)."""


class FleetListener(StateListener):
    """Subscribes to every fleet topic; a subclass says what to do with each valid sample in ``heard``."""

    def __init__(self, cfg: DictConfig, name: str) -> None:
        super().__init__(cfg, name)
        self.formats = {c: command_format(cfg, c) for c in self.cars}
        self.nodes = fleet_nodes(self.cars)

    def heard(
        self, topic: str, who: str | None, value: Any, sample: zenoh.Sample, ros_type: str, stamp: float | None
    ) -> None:
        """A valid sample of ``topic`` (:data:`TOPICS`) from ``who`` (a car, a node, None for fleet-wide
        e-stops): its decoded ``value``, its ROS type and its header's stamp (s; None without a header)."""

    def yaw(self, car: str) -> float:
        """The car's last known yaw (rad), to read a base_link command in the world frame."""
        with self.lock:
            return self.states[car][0].yaw if car in self.states else 0.0

    def on_state(self, sample: zenoh.Sample) -> None:
        got = self.accept(sample, "state", lambda p, e, car: decode_state(p, e, car, self.known))
        if got is not None:
            self.heard("state", *got, sample, ODOMETRY, got[1].stamp)
            self.keep_state(*got, self.clock.now())

    def on_command(self, sample: zenoh.Sample) -> None:
        now = self.clock.now()
        got = self.accept(sample, "cmd", lambda p, e, car: self.formats[car].decode(p, e, car, self.yaw(car), now))
        if got is not None:
            fmt = self.formats[got[0]]
            stamped = fmt.message != "twist"  # a plain Twist has no stamp of its own
            self.heard("cmd_vel", *got, sample, fmt.ros_type, got[1].stamp if stamped else None)

    def on_subgoal(self, sample: zenoh.Sample) -> None:
        got = self.accept(sample, "subgoal", lambda p, e, car: decode_state(p, e, car, self.known))
        if got is not None:
            self.heard("subgoal", *got, sample, ODOMETRY, got[1].stamp)

    def on_attention(self, sample: zenoh.Sample) -> None:
        humans = len(self.cars) - 1
        got = self.accept(sample, "attention", lambda p, e, _: decode_attention(p, e, humans))
        if got is not None:
            self.heard("attention", *got, sample, FLOAT32_ARRAY, None)

    def on_status(self, sample: zenoh.Sample) -> None:
        got = self.accept(sample, "status", lambda p, e, node: decode_status(p, e, node), self.nodes)
        if got is not None:
            self.heard("status", *got, sample, DIAGNOSTIC_STATUS, None)

    def on_estop(self, sample: zenoh.Sample) -> None:
        got = self.estop_sample(sample)
        if got is not None:
            self.heard("estop", *got, sample, BOOL, None)

    def setup(self) -> None:
        super().setup()
        s = self.session
        s.declare_subscriber("sgnav/*/cmd_vel", self.on_command)
        s.declare_subscriber("sgnav/*/subgoal", self.on_subgoal)
        s.declare_subscriber("sgnav/*/attention", self.on_attention)
        s.declare_subscriber("sgnav/*/status", self.on_status)
        self.declare_estop_subscribers(self.on_estop, "*")
