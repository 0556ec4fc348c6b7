"""One-way command latency over the bridge on loopback: encode, put through the router, decode."""

from __future__ import annotations

import threading
import time

import numpy as np
import zenoh
from omegaconf import DictConfig

from sgnav.bridge.messages import TWIST_STAMPED, VelocityCommand, decode_command, encode_command
from sgnav.bridge.node import control_publisher, wait_for_subscriber, zenoh_config
from sgnav.bridge.sil import free_port, wait_for_port


def command_latency_ms(cfg: DictConfig, messages: int = 500, rate_hz: float = 200.0) -> dict[str, float]:
    """Send ``messages`` TwistStamped commands (stamped with the sender's monotonic clock) from one
    client to another through a router, all in this process on 127.0.0.1, with the bridge's command
    QoS; returns the one-way latency's median, p90, p99 and max (ms) and the share received."""
    cfg = cfg.copy()
    cfg.zenoh.endpoint = f"tcp/127.0.0.1:{free_port()}"
    received: list[float] = []
    done = threading.Event()

    def on_cmd(sample: zenoh.Sample) -> None:
        cmd = decode_command(sample.payload.to_bytes(), str(sample.encoding), "robot")
        received.append(time.monotonic() - cmd.stamp)
        if len(received) >= messages:
            done.set()

    with zenoh.open(zenoh_config(cfg, "router")):
        wait_for_port(int(cfg.zenoh.endpoint.rsplit(":", 1)[1]))
        with zenoh.open(zenoh_config(cfg, "client")) as rx, zenoh.open(zenoh_config(cfg, "client")) as tx:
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
