"""``role=router``: the ground station, the Zenoh router and the fleet heartbeat."""

from __future__ import annotations

from omegaconf import DictConfig

from sgnav.bridge.messages import BOOL, encode_bool
from sgnav.bridge.node import HEARTBEAT_KEY, Node


class RouterNode(Node):
    """The ground station: the Zenoh router, and the fleet heartbeat on ``sgnav/heartbeat``."""

    mode = "router"

    def __init__(self, cfg: DictConfig) -> None:
        super().__init__(cfg, "router")

    def setup(self) -> None:
        self.heartbeat = self.publisher(HEARTBEAT_KEY, BOOL, control=True)

    def loop(self) -> None:
        period = 1.0 / float(self.cfg.clock.heartbeat_hz)
        t = self.clock.now()
        while self.clock.sleep_until(t, self.stop):
            self.heartbeat.put(encode_bool(True))
            self.count("heartbeats")
            t += period
