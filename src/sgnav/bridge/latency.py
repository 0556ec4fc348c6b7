"""One-way command latency over the bridge on loopback: encode, put through the router, decode; over
plain TCP or, with ``zenoh.tls.enabled``, mutual TLS with the router's access-control list."""

from __future__ import annotations

import threading
import time

import numpy as np
import zenoh
from omegaconf import DictConfig

from sgnav.bridge.access import COMMANDER, ROUTER
from sgnav.bridge.certs import ensure
from sgnav.bridge.messages import TWIST_STAMPED, VelocityCommand, decode_command, encode_command
from sgnav.bridge.node import ROBOT, control_publisher, wait_for_subscriber, zenoh_config
from sgnav.bridge.sil import free_port, wait_for_port


def command_latency_ms(cfg: DictConfig, messages: int = 500, rate_hz: float = 200.0) -> dict[str, float]:
    """Send ``messages`` TwistStamped commands (stamped with the sender's monotonic clock) from one
    client to another through a router, all in this process on 127.0.0.1, with the bridge's command
    QoS; returns the one-way latency's median, p90, p99 and max (ms) and the share received. Over TLS
    the router, the car and the commander present their own certificates (``zenoh.tls.certs``, issued
    there if missing)."""
    cfg = cfg.copy()
    tls = bool(cfg.zenoh.tls.enabled)
    cfg.zenoh.endpoint = f"{'tls' if tls else 'tcp'}/127.0.0.1:{free_port()}"
    if tls:
        ensure(cfg.zenoh.tls.certs, [ROUTER, ROBOT, COMMANDER])
    received: list[float] = []
    done = threading.Event()

    def on_cmd(sample: zenoh.Sample) -> None:
        cmd = decode_command(sample.payload.to_bytes(), str(sample.encoding), "robot")
        received.append(time.monotonic() - cmd.stamp)
        if len(received) >= messages:
            done.set()

    with zenoh.open(zenoh_config(cfg, "router", ROUTER)):
        wait_for_port(int(cfg.zenoh.endpoint.rsplit(":", 1)[1]))
        rx_conf, tx_conf = zenoh_config(cfg, "client", ROBOT), zenoh_config(cfg, "client", COMMANDER)
        with zenoh.open(rx_conf) as rx, zenoh.open(tx_conf) as tx:
            rx.declare_subscriber("sgnav/robot/cmd_vel", on_cmd)
            pub = control_publisher(tx, "sgnav/robot/cmd_vel", TWIST_STAMPED)
            wait_for_subscriber(pub, 10.0)
            for _ in range(messages):
                pub.put(encode_command(VelocityCommand("robot", time.monotonic(), 0.5, 0.0)))
                time.sleep(1.0 / rate_hz)
            done.wait(5)
    ms = np.asarray(received) * 1e3
    return {
        "median": float(np.median(ms)),
        "p90": float(np.percentile(ms, 90)),
        "p99": float(np.percentile(ms, 99)),
        "max": float(ms.max()),
        "received": len(received) / messages,
    }
