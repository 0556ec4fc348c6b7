"""``role=estop``: one e-stop message, fleet-wide or for one car: an engagement on the ``engage_estop``
key (every node may engage), a release on the ``estop`` key (under TLS, the ground station's alone)."""

from __future__ import annotations

import time

import zenoh
from omegaconf import DictConfig

from sgnav.bridge.messages import BOOL, encode_bool
from sgnav.bridge.node import control_publisher, key, wait_for_subscriber, zenoh_config


def send_estop(cfg: DictConfig) -> dict:
    """Publish one e-stop message (``estop.value``; fleet-wide or for ``car_id``) and return."""
    conf = zenoh_config(cfg, "client")
    topic = "estop" if not cfg.estop.value else "engage_estop"
    target = f"sgnav/{topic}" if cfg.estop.fleet else key(cfg.car_id, topic)
    with zenoh.open(conf) as session:
        pub = control_publisher(session, target, BOOL)
        wait_for_subscriber(pub, 5.0)
        pub.put(encode_bool(bool(cfg.estop.value)))
        time.sleep(0.1)
    return {"key": target, "value": bool(cfg.estop.value)}
