"""What every bridge process shares: the fleet's names and keys, the node clock, the Zenoh session
(configuration, QoS of the publishers, liveliness token), strict acceptance of samples with counted
rejections, the safety limits from the config, and a node that keeps the latest state of every car.

Zenoh callbacks only decode and store (Zenoh forbids blocking calls in them); a control loop per node
reads what they stored, decides, and publishes. Ages are measured with the receiving node's clock
(monotonic, times ``clock.time_scale``), never with the sender's stamps.

Every node but the router publishes its health on ``sgnav/<node>/status`` (a DiagnosticStatus: level,
the reason it is not ok, its counters and stops) every ``1 / clock.status_hz`` wall seconds, from a
thread of its own, so that the ground station shows what each car itself reports.
"""

from __future__ import annotations

import json
import signal
import threading
import time
from collections import Counter
from collections.abc import Callable
from pathlib import Path
from typing import TypeVar

import zenoh
from omegaconf import DictConfig

from sgnav.bridge.access import fleet_acl, role_identity
from sgnav.bridge.certs import Identity, identity_files
from sgnav.bridge.messages import (
    DIAGNOSTIC_STATUS,
    CarState,
    NodeStatus,
    Rejected,
    check_car_id,
    decode_bool,
    decode_engage,
    decode_state,
    encode_status,
    encoding,
)
from sgnav.bridge.safety import CarSafety, SafetyConfig

T = TypeVar("T")

ROBOT = "robot"
HEARTBEAT_KEY = "sgnav/heartbeat"
FLEET_ESTOP_KEY = "sgnav/estop"
FLEET_ENGAGE_KEY = "sgnav/engage_estop"
"""E-stop keys: ``estop`` (true engages, false releases; the ground station's under TLS) and
``engage_estop`` (engage only, every node's), fleet-wide here or per car as ``sgnav/<car>/...``."""


def fleet(num_humans: int) -> list[str]:
    """Car ids: the robot, then one ORCA car per simulated human (``car_0`` ...)."""
    return [ROBOT, *(f"car_{j}" for j in range(num_humans))]


def fleet_nodes(cars: list[str]) -> frozenset[str]:
    """Every node name that may publish a status in a fleet of ``cars``: each car's decision maker and
    driver, and the fleet's services."""
    return frozenset([*cars, *(f"{c}_driver" for c in cars), *SERVICE_NODES])


SERVICE_NODES = ("world", "mocap", "recorder", "gcs")
"""The nodes of a fleet that are not a car's."""


def status_values(status: dict, prefix: str = "") -> dict[str, str]:
    """A node's ``status()`` as DiagnosticStatus values: nested keys joined by dots, numbers to 6
    significant digits, everything else as ``str``."""
    out: dict[str, str] = {}
    for k, v in status.items():
        name = f"{prefix}{k}"
        if isinstance(v, dict):
            out |= status_values(v, f"{name}.")
        elif isinstance(v, float):
            out[name] = format(v, ".6g")
        else:
            out[name] = str(v)
    return out


def safety_health(safety: CarSafety) -> tuple[str, str]:
    """A car's level and message from the reason of its last output: ``error`` under an e-stop, ``warn``
    while a watchdog holds it at standstill (the reason), ``ok`` while it follows its commands."""
    reason = safety.reason
    if reason is None:
        return "ok", ""
    return ("error" if reason == "estop" else "warn"), reason


def key(car_id: str, topic: str) -> str:
    return f"sgnav/{check_car_id(car_id)}/{topic}"


class Clock:
    """Simulation time (s) = wall time since creation x ``scale``; sleeps wake early on ``stop``."""

    def __init__(self, scale: float = 1.0) -> None:
        if not scale > 0:
            raise ValueError(f"time_scale must be > 0, got {scale}")
        self.scale, self.t0 = float(scale), time.monotonic()

    def now(self) -> float:
        return (time.monotonic() - self.t0) * self.scale

    def sleep_until(self, t: float, stop: threading.Event) -> bool:
        """Sleep to simulation time ``t``; False if ``stop`` was set meanwhile."""
        return not stop.wait(max(t - self.now(), 0.0) / self.scale)


def polygon_lists(polygons: tuple) -> list[list[list[float]]]:
    """The scene's obstacles (``env.scene.obstacles``: polygons of (x, y) vertices, m) as JSON-ready lists."""
    return [[list(v) for v in polygon] for polygon in polygons]


def zenoh_config(cfg: DictConfig, mode: str, identity: str | None = None) -> zenoh.Config:
    """``zenoh.config_file`` if set (multicast scouting forced off), else: the router listens on
    ``zenoh.endpoint``, everyone else connects to it, multicast scouting off. With ``zenoh.tls.enabled``
    every link is mutual TLS with the certificate of ``identity`` (default: ``zenoh.tls.identity``, else
    the role's, :func:`sgnav.bridge.access.role_identity`), and the router enforces the fleet's
    access-control list (:func:`sgnav.bridge.access.fleet_acl`)."""
    if cfg.zenoh.config_file is not None:
        conf = zenoh.Config.from_file(str(cfg.zenoh.config_file))
        conf.insert_json5("scouting/multicast/enabled", "false")
        return conf
    conf = zenoh.Config()
    conf.insert_json5("mode", json.dumps(mode))
    endpoints = json.dumps([cfg.zenoh.endpoint])
    conf.insert_json5("listen/endpoints", endpoints if mode == "router" else "[]")
    conf.insert_json5("connect/endpoints", "[]" if mode == "router" else endpoints)
    conf.insert_json5("connect/timeout_ms", str(int(cfg.zenoh.connect_timeout_ms)))
    conf.insert_json5("scouting/multicast/enabled", "false")
    conf.insert_json5("transport/link/tx/lease", str(int(cfg.zenoh.lease_ms)))
    if cfg.zenoh.tls.enabled:
        who = identity or cfg.zenoh.tls.identity or role_identity(cfg.role, cfg.car_id)
        insert_tls(conf, identity_files(cfg.zenoh.tls.certs, who))
        if mode == "router":
            rmw = int(cfg.ros2.domain) if cfg.ros2.transport == "rmw_zenoh" else None
            acl = fleet_acl(fleet(int(cfg.env.num_humans)), str(cfg.driver.ros2.key), str(cfg.mocap.pose_key), rmw)
            conf.insert_json5("access_control", json.dumps(acl))
    return conf


def insert_tls(conf: zenoh.Config, files: Identity) -> None:
    """Mutual TLS on every link of ``conf``, and no other link protocol (zenoh.md, fleet_security.md)."""
    for path in (files.ca, files.key, files.cert):
        if not path.is_file():
            raise FileNotFoundError(f"{path}: issue the fleet's certificates first (make certs)")
    conf.insert_json5("transport/link/protocols", json.dumps(["tls"]))
    tls = {"root_ca_certificate": str(files.ca), "enable_mtls": True}
    for side in ("listen", "connect"):
        tls |= {f"{side}_private_key": str(files.key), f"{side}_certificate": str(files.cert)}
    conf.insert_json5("transport/link/tls", json.dumps(tls))


def control_publisher(session: zenoh.Session, key_expr: str, ros_type: str) -> zenoh.Publisher:
    """A publisher for commands, e-stops and heartbeats: BLOCK + REAL_TIME + express (zenoh.md §0)."""
    return session.declare_publisher(
        key_expr,
        encoding=zenoh.Encoding(encoding(ros_type)),
        congestion_control=zenoh.CongestionControl.BLOCK,
        priority=zenoh.Priority.REAL_TIME,
        express=True,
    )


def wait_for_subscriber(pub: zenoh.Publisher, timeout: float) -> bool:
    """Block until ``pub`` has a matching subscriber (or ``timeout`` s pass); returns whether it has."""
    deadline = time.monotonic() + timeout
    while not pub.matching_status.matching:
        if time.monotonic() > deadline:
            return False
        time.sleep(0.01)
    return True


def safety_config(cfg: DictConfig, *, driver: bool) -> SafetyConfig:
    """The car driver's limits (watchdog, heartbeat, acceleration) or a policy node's (state ages, the
    hold after an e-stop release)."""
    s = cfg.safety
    return SafetyConfig(
        cmd_timeout=float(s.cmd_timeout),
        state_timeout=float(s.state_timeout),
        neighbour_timeout=float(s.neighbour_timeout),
        heartbeat_timeout=float(s.heartbeat_timeout) if driver and s.heartbeat_timeout is not None else None,
        max_speed=float(s.max_speed),
        max_accel=float(s.max_accel) if driver else 1e9,
        release_hold=0.0 if driver else float(s.release_hold),
    )


class Node:
    """One Zenoh session with a liveliness token, rejection counters and a status file at exit.

    ``run()`` blocks until SIGTERM/SIGINT (or ``stop``), then calls ``shutdown`` and closes the session.
    """

    mode = "client"

    def __init__(self, cfg: DictConfig, name: str) -> None:
        self.cfg, self.name = cfg, name
        self.clock = Clock(float(cfg.clock.time_scale))
        self.stop = threading.Event()
        self.lock = threading.RLock()  # callbacks count while holding it
        self.counters: Counter[str] = Counter()
        self.out = Path(cfg.out)
        self.session: zenoh.Session | None = None
        self.cars = fleet(int(cfg.env.num_humans))
        self.known = frozenset(self.cars)

    def count(self, what: str, n: int = 1) -> None:
        with self.lock:
            self.counters[what] += n

    def apply_estop(self, safety: CarSafety, fleet_wide: bool, value: bool, now: float) -> None:
        """An e-stop message to ``safety``, counted as engaged, released or (a release) refused."""
        applied = safety.on_estop(fleet_wide, value, now)
        self.count(("estop_engaged" if value else "estop_released") if applied else "estop_release_refused")

    def estop_sample(self, sample: zenoh.Sample) -> tuple[str | None, bool] | None:
        """``(car, value)`` of a valid e-stop sample (car None when fleet-wide), else None, counted; a
        release on an ``engage_estop`` key is refused (``rejected_estop_engage_only``)."""
        engage_only = str(sample.key_expr).endswith("/engage_estop")
        decode = decode_engage if engage_only else decode_bool
        return self.accept(sample, "estop", lambda p, e, _: decode(p, e))

    def declare_estop_subscribers(self, callback: Callable[[zenoh.Sample], None], car: str) -> None:
        """Subscribe ``callback`` to the fleet's e-stop keys and those of ``car`` (``*``: every car)."""
        cars = car if car == "*" else check_car_id(car)
        for k in (FLEET_ESTOP_KEY, FLEET_ENGAGE_KEY, f"sgnav/{cars}/estop", f"sgnav/{cars}/engage_estop"):
            self.session.declare_subscriber(k, callback)

    def encoding_of(self, sample: zenoh.Sample) -> str | None:
        """The sample's encoding for strict decoding; None (unchecked) for untyped ones if configured."""
        enc = str(sample.encoding)
        if self.cfg.zenoh.accept_untyped and enc in ("zenoh/bytes", "application/cdr"):
            return None
        return enc

    def publisher(self, key_expr: str, ros_type: str, *, control: bool) -> zenoh.Publisher:
        """Commands and e-stops: :func:`control_publisher`; states: DROP + DATA (zenoh.md §0)."""
        if control:
            return control_publisher(self.session, key_expr, ros_type)
        return self.session.declare_publisher(key_expr, encoding=zenoh.Encoding(encoding(ros_type)))

    def accept(
        self,
        sample: zenoh.Sample,
        kind: str,
        decode: Callable[[bytes, str | None, str | None], T],
        names: frozenset[str] | None = None,
    ):
        """``(car, decode(payload, encoding, car))`` for a valid sample of ``sgnav/<car>/<topic>`` (car
        None for fleet keys such as ``sgnav/estop``), else None with ``rejected_<kind>_<reason>`` counted.
        A car chunk must name a car of the fleet (or one of ``names``)."""
        parts = str(sample.key_expr).split("/")
        car = parts[1] if len(parts) == 3 else None
        try:
            if car is not None and car not in (self.known if names is None else names):
                raise Rejected("unknown_car", str(sample.key_expr))
            return car, decode(sample.payload.to_bytes(), self.encoding_of(sample), car)
        except Rejected as e:
            self.count(f"rejected_{kind}_{e.reason}")
            return None

    def setup(self) -> None:
        """Declare subscribers and publishers (the session is open)."""

    def loop(self) -> None:
        """The control loop; returns when done or when ``self.stop`` is set."""
        self.stop.wait()

    def shutdown(self) -> None:
        """Last words before the session closes (e.g. a zero command)."""

    def status(self) -> dict:
        with self.lock:
            return {"node": self.name, "counters": dict(self.counters)}

    def health(self) -> NodeStatus:
        """What this node publishes on ``sgnav/<name>/status``: ok, with its ``status()`` values."""
        return NodeStatus(self.name, "ok", "", status_values(self.status()))

    def publish_status(self) -> None:
        """Publish :meth:`health` every ``1 / clock.status_hz`` wall seconds until the node stops (a thread)."""
        pub = self.publisher(key(self.name, "status"), DIAGNOSTIC_STATUS, control=False)
        period = 1.0 / float(self.cfg.clock.status_hz)
        while not self.stop.wait(period):
            pub.put(encode_status(self.health()))

    def run(self) -> dict:
        for sig in (signal.SIGTERM, signal.SIGINT):
            if threading.current_thread() is threading.main_thread():
                signal.signal(sig, lambda *_: self.stop.set())
        self.session = zenoh.open(zenoh_config(self.cfg, self.mode))
        token = None
        try:
            self.setup()
            if self.name != "router":
                token = self.session.liveliness().declare_token(f"sgnav/{self.name}/alive")
                if float(self.cfg.clock.status_hz) > 0:
                    threading.Thread(target=self.publish_status, name=f"{self.name}-status", daemon=True).start()
            self.loop()
        finally:
            try:
                self.shutdown()
            finally:
                if token is not None:
                    token.undeclare()
                self.session.close()
                status = self.status()
                self.out.mkdir(parents=True, exist_ok=True)
                (self.out / f"status_{self.name}.json").write_text(json.dumps(status, indent=1) + "\n")
        return status


class StateListener(Node):
    """A node that keeps the latest decoded state of every car, with its local receive time."""

    def __init__(self, cfg: DictConfig, name: str) -> None:
        super().__init__(cfg, name)
        self.states: dict[str, tuple[CarState, float]] = {}
        self.wake = threading.Event()

    def on_state(self, sample: zenoh.Sample) -> None:
        got = self.accept(sample, "state", lambda p, e, car: decode_state(p, e, car, self.known))
        if got is not None:
            self.keep_state(*got, self.clock.now())

    def keep_state(self, car: str, state: CarState, now: float) -> None:
        """A valid state of ``car`` received at ``now`` (the node's clock)."""
        with self.lock:
            self.states[car] = (state, now)
        self.wake.set()

    def setup(self) -> None:
        self.session.declare_subscriber("sgnav/*/state", self.on_state)
