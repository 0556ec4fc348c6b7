"""The bridge's processes: ground-station router, world (motion-capture stand-in in simulation), robot
car, ORCA car, recorder, and a one-shot e-stop sender. Each is one Zenoh session.

Zenoh callbacks only decode and store (Zenoh forbids blocking calls in them); a control loop per node
reads what they stored, decides, and publishes. Ages are measured with the receiving node's clock
(monotonic, times ``clock.time_scale``), never with the sender's stamps.
"""

from __future__ import annotations

import json
import logging
import math
import signal
import threading
import time
from collections import Counter
from collections.abc import Callable
from pathlib import Path
from typing import TypeVar

import numpy as np
import torch
import zenoh
from omegaconf import DictConfig

from sgnav.bridge.messages import (
    BOOL,
    ODOMETRY,
    TWIST_STAMPED,
    CarState,
    Rejected,
    VelocityCommand,
    check_car_id,
    decode_bool,
    decode_command,
    decode_state,
    encode_bool,
    encode_command,
    encode_state,
    encoding,
)
from sgnav.bridge.safety import CarSafety, SafetyConfig
from sgnav.envs.factory import crowdnav_config
from sgnav.sim.kinematics import preferred_velocity
from sgnav.sim.orca import orca_velocities
from sgnav.sim.scenarios import generate_scenes

log = logging.getLogger("sgnav.bridge")
T = TypeVar("T")

ROBOT = "robot"
HEARTBEAT_KEY = "sgnav/heartbeat"
FLEET_ESTOP_KEY = "sgnav/estop"


def fleet(num_humans: int) -> list[str]:
    """Car ids: the robot, then one ORCA car per simulated human (``car_0`` ...)."""
    return [ROBOT, *(f"car_{j}" for j in range(num_humans))]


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


def zenoh_config(cfg: DictConfig, mode: str) -> zenoh.Config:
    """``zenoh.config_file`` if set (multicast scouting forced off), else: the router listens on
    ``zenoh.endpoint``, everyone else connects to it, multicast scouting off."""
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
    return conf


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
    """The car driver's limits (watchdog, heartbeat, acceleration) or a policy node's (state ages)."""
    s = cfg.safety
    return SafetyConfig(
        cmd_timeout=float(s.cmd_timeout),
        state_timeout=float(s.state_timeout),
        neighbour_timeout=float(s.neighbour_timeout),
        heartbeat_timeout=float(s.heartbeat_timeout) if driver and s.heartbeat_timeout is not None else None,
        max_speed=float(s.max_speed),
        max_accel=float(s.max_accel) if driver else 1e9,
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

    def accept(self, sample: zenoh.Sample, kind: str, decode: Callable[[bytes, str | None, str | None], T]):
        """``(car, decode(payload, encoding, car))`` for a valid sample of ``sgnav/<car>/<topic>`` (car
        None for fleet keys such as ``sgnav/estop``), else None with ``rejected_<kind>_<reason>`` counted.
        A car chunk must name a car of the fleet."""
        parts = str(sample.key_expr).split("/")
        car = parts[1] if len(parts) == 3 else None
        try:
            if car is not None and car not in self.known:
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


class CarNode(StateListener):
    """A car's decision maker: at 1/dt a new target velocity, at ``output_hz`` the safety checks on
    the states it sees, and the command it streams on ``sgnav/<car>/cmd_vel``."""

    def __init__(self, cfg: DictConfig, car_id: str) -> None:
        super().__init__(cfg, check_car_id(car_id))
        if car_id not in self.known:
            raise ValueError(f"car_id {car_id!r} is not in the fleet {self.cars}")
        self.car_id = car_id
        self.env = crowdnav_config(cfg.env)
        self.safety = CarSafety(safety_config(cfg, driver=False), needs_neighbours=True)
        self.safety.neighbour_times = dict.fromkeys((c for c in self.cars if c != car_id), -math.inf)
        self.commands_sent = 0
        self.decisions = 0

    def on_estop(self, sample: zenoh.Sample) -> None:
        """E-stops latch here too, so the car commands zero while stopped and a release is accepted."""
        got = self.accept(sample, "estop", lambda p, e, _: decode_bool(p, e))
        if got is None:
            return
        car, value = got
        with self.lock:
            self.estop_events.append((car is None, value))
        self.wake.set()

    def setup(self) -> None:
        super().setup()
        self.estop_events: list[tuple[bool, bool]] = []
        self.session.declare_subscriber(FLEET_ESTOP_KEY, self.on_estop)
        self.session.declare_subscriber(key(self.car_id, "estop"), self.on_estop)
        self.cmd = self.publisher(key(self.car_id, "cmd_vel"), TWIST_STAMPED, control=True)
        self.warm_up()

    def warm_up(self) -> None:
        """One decision on a made-up scene before going live: the first call of torch ops is slow."""
        cars = [CarState(c, 0.0, float(i), 0.0, 0.0, 0.0) for i, c in enumerate(self.cars)]
        self.decide(cars[self.cars.index(self.car_id)], {c.car_id: c for c in cars if c.car_id != self.car_id})

    def decide(self, own: CarState, others: dict[str, CarState]) -> tuple[float, float]:
        """The target velocity (m/s, world frame) for this step."""
        raise NotImplementedError

    def send(self, vx: float, vy: float, now: float) -> None:
        self.cmd.put(encode_command(VelocityCommand(self.car_id, max(now, 0.0), vx, vy)))
        self.commands_sent += 1

    def loop(self) -> None:
        """Decide when the states' stamps reach the next multiple of dt (the motion capture's clock
        paces every car, as the simulator's steps do); stream the safe command on every state received
        and at least at ``output_hz``."""
        period = 1.0 / float(self.cfg.clock.output_hz) / self.clock.scale
        dt = self.env.time_step
        next_stamp = 0.0
        while not self.stop.is_set():
            self.wake.wait(period)
            self.wake.clear()
            now = self.clock.now()
            with self.lock:
                states = dict(self.states)
                events, self.estop_events = self.estop_events, []
            for fleet_wide, value in events:
                if not value:
                    self.safety.on_command(0.0, 0.0, now)  # a release starts from standstill
                applied = self.safety.on_estop(fleet_wide, value, now)
                self.count(("estop_engaged" if value else "estop_released") if applied else "estop_release_refused")
            if self.car_id in states:
                self.safety.own_state_time = states[self.car_id][1]
            for car, (_, received) in states.items():
                if car != self.car_id:
                    self.safety.neighbour_times[car] = received
            own = states.get(self.car_id)
            # Decide once every car's state of this step is in (or half a step late, with what is in).
            complete = all(c in states and states[c][0].stamp + 1e-6 >= next_stamp for c in self.cars)
            if own is not None and (complete or own[0].stamp + 1e-6 >= next_stamp + dt / 2):
                next_stamp = (math.floor(own[0].stamp / dt + 1e-6) + 1) * dt
                reason = self.safety.stop_reason(now)
                if reason is None:
                    others = {c: s for c, (s, _) in states.items() if c != self.car_id}
                    self.safety.on_command(*self.decide(own[0], others), now)
                    self.decisions += 1
                else:
                    self.count(f"skipped_decision_{reason}")
            self.send(*self.safety.output(now), now)

    def shutdown(self) -> None:
        self.send(0.0, 0.0, self.clock.now())

    def status(self) -> dict:
        out = super().status()
        out.update(commands_sent=self.commands_sent, decisions=self.decisions, stops=dict(self.safety.stops))
        return out


class RobotNode(CarNode):
    """The robot car: runs a registered policy (SG-HDRL from a checkpoint, or e.g. ``orca``) with its
    own T+1 history, and publishes its current subgoal on ``sgnav/robot/subgoal`` (Odometry pose)."""

    def __init__(self, cfg: DictConfig, car_id: str = ROBOT) -> None:
        from sgnav.bridge.policy_step import PolicyStepper

        super().__init__(cfg, car_id)
        torch.set_num_threads(1)
        self.stepper = PolicyStepper(cfg.policy, cfg.env, cfg.checkpoint)
        self.goal = np.array(self.env.scene.robot_goal)

    def setup(self) -> None:
        self.subgoal_pub = self.publisher(key(self.car_id, "subgoal"), ODOMETRY, control=False)
        super().setup()

    def warm_up(self) -> None:
        super().warm_up()
        self.stepper.reset()

    def decide(self, own: CarState, others: dict[str, CarState]) -> tuple[float, float]:
        cfg = self.env
        robot = [*self.goal, cfg.robot_v_pref, own.x, own.y, own.vx, own.vy, cfg.scene.robot_radius]
        humans = [[others[c].x, others[c].y, others[c].vx, others[c].vy, cfg.scene.human_radius] for c in self.cars[1:]]
        vel = self.stepper.step(np.array(robot), np.array(humans).reshape(-1, 5))
        if self.stepper.subgoal is not None:
            sx, sy = self.stepper.subgoal
            self.subgoal_pub.put(encode_state(CarState(self.car_id, max(self.clock.now(), 0.0), sx, sy, 0.0, 0.0)))
        return vel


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


class WorldNode(StateListener):
    """Simulation's stand-in for the cars and the motion capture: applies each car's commands through
    the car driver's safety (watchdog, heartbeat, e-stop, speed and acceleration limits), integrates
    them at ``physics_hz``, publishes every car's Odometry at ``state_hz`` (optional noise and
    latency), ends the episode as CrowdNav does (goal, collision, time limit) and writes ``world.json``."""

    def __init__(self, cfg: DictConfig) -> None:
        super().__init__(cfg, "world")
        self.env = crowdnav_config(cfg.env)
        scene = self.env.scene
        scenes = generate_scenes(cfg.env.scenario, [int(cfg.seed)], int(cfg.env.num_humans), scene)
        self.pos = np.concatenate(([scene.robot_start], scenes.human_pos[0])).astype(np.float64)
        self.vel = np.zeros_like(self.pos)
        self.radius = np.array([scene.robot_radius] + [scene.human_radius] * int(cfg.env.num_humans))
        self.drivers = {c: CarSafety(safety_config(cfg, driver=True)) for c in self.cars}
        self.commands = Counter()
        self.rng = np.random.default_rng(int(cfg.seed))
        self.record: dict[str, list] = {"t": [], "pos": [], "vel": [], "cmd": []}
        self.outcome: dict = {"outcome": "not_started", "time": 0.0}

    def on_command(self, sample: zenoh.Sample) -> None:
        got = self.accept(sample, "cmd", decode_command)
        if got is None:
            return
        car, cmd = got
        now = self.clock.now()
        with self.lock:
            self.drivers[car].on_command(cmd.vx, cmd.vy, now)
            self.commands[car] += 1

    def on_heartbeat(self, sample: zenoh.Sample) -> None:
        got = self.accept(sample, "heartbeat", lambda p, e, _: decode_bool(p, e))
        if got is not None and got[1]:
            now = self.clock.now()
            with self.lock:
                for d in self.drivers.values():
                    d.on_heartbeat(now)

    def on_estop(self, sample: zenoh.Sample) -> None:
        got = self.accept(sample, "estop", lambda p, e, _: decode_bool(p, e))
        if got is None:
            return
        target, value = got
        now = self.clock.now()
        with self.lock:
            for car in self.cars if target is None else [target]:
                applied = self.drivers[car].on_estop(target is None, value, now)
                self.count(("estop_engaged" if value else "estop_released") if applied else "estop_release_refused")

    def setup(self) -> None:
        s = self.session
        s.declare_subscriber("sgnav/*/cmd_vel", self.on_command)
        s.declare_subscriber(HEARTBEAT_KEY, self.on_heartbeat)
        s.declare_subscriber(FLEET_ESTOP_KEY, self.on_estop)
        s.declare_subscriber("sgnav/*/estop", self.on_estop)
        self.pubs = {c: self.publisher(key(c, "state"), ODOMETRY, control=False) for c in self.cars}

    def wait_for_cars(self) -> bool:
        """Block until every car of the fleet has a liveliness token (or the start timeout passes)."""
        deadline = time.monotonic() + float(self.cfg.clock.start_timeout)
        while not self.stop.is_set() and time.monotonic() < deadline:
            alive = {
                str(r.ok.key_expr).split("/")[1]
                for r in self.session.liveliness().get("sgnav/*/alive", timeout=1)
                if r.ok
            }
            if alive >= set(self.cars):
                return True
            self.stop.wait(0.1)
        return False

    def publish_states(self, t: float) -> None:
        w = self.cfg.world
        lag = float(w.latency)
        k = int(np.searchsorted(self.record["t"], t - lag, side="right")) - 1 if lag > 0 else len(self.record["t"]) - 1
        if k < 0:
            return
        pos, vel = self.record["pos"][k], self.record["vel"][k]
        for i, car in enumerate(self.cars):
            if w.freeze_car == car and w.freeze_at is not None and t >= float(w.freeze_at):
                continue
            noise = self.rng.normal(0.0, float(w.noise_std), 2) if w.noise_std else np.zeros(2)
            x, y = pos[i] + noise
            self.pubs[car].put(encode_state(CarState(car, max(t, 0.0), float(x), float(y), *map(float, vel[i]))))

    def loop(self) -> None:
        if not self.wait_for_cars():
            log.error("world: not every car of %s came alive", self.cars)
            return
        self.clock = Clock(float(self.cfg.clock.time_scale))  # t = 0 when every car is there
        with self.lock:
            for d in self.drivers.values():
                d.on_heartbeat(0.0)
        cfg, scene = self.env, self.env.scene
        dt_phys = 1.0 / float(self.cfg.clock.physics_hz)
        state_every = max(int(round(float(self.cfg.clock.physics_hz) / float(self.cfg.clock.state_hz))), 1)
        goal = np.array(scene.robot_goal)
        min_sep, outcome, k = math.inf, None, 0
        while outcome is None:
            t = k * dt_phys
            if not self.clock.sleep_until(t, self.stop):
                outcome = "stopped"
                break
            with self.lock:
                for d in self.drivers.values():
                    d.on_own_state(t)
                outputs = [self.drivers[c].output(t) for c in self.cars]
            self.vel = np.array(outputs, dtype=np.float64)
            self.record["t"].append(t)
            self.record["pos"].append(self.pos.copy())
            self.record["vel"].append(self.vel.copy())
            self.record["cmd"].append(outputs)
            if k % state_every == 0:
                self.publish_states(t)
            sep = np.linalg.norm(self.pos[1:] - self.pos[0], axis=-1) - self.radius[1:] - self.radius[0]
            min_sep = min(min_sep, float(sep.min())) if sep.size else min_sep
            if sep.size and sep.min() < 0:
                outcome = "collision"
            elif np.linalg.norm(self.pos[0] - goal) < scene.robot_radius:
                outcome = "success"
            elif t >= cfg.time_limit:
                outcome = "timeout"
            self.pos = self.pos + self.vel * dt_phys
            k += 1
        self.outcome = {"outcome": outcome, "time": round(k * dt_phys - dt_phys, 6), "min_separation": min_sep}
        log.info("world: %s at %.2f s (min separation %.3f m)", outcome, self.outcome["time"], min_sep)

    def status(self) -> dict:
        out = super().status()
        with self.lock:
            out.update(
                self.outcome,
                cars=self.cars,
                commands_received=dict(self.commands),
                driver_stops={c: dict(d.stops) for c, d in self.drivers.items()},
                trajectory={
                    "t": self.record["t"],
                    "pos": np.asarray(self.record["pos"]).tolist(),
                    "cmd": np.asarray(self.record["cmd"]).tolist(),
                },
            )
        return out


class RecorderNode(StateListener):
    """Writes every state and command it hears to ``recorder.jsonl``; plots the trajectories at exit."""

    def __init__(self, cfg: DictConfig) -> None:
        super().__init__(cfg, "recorder")
        self.out.mkdir(parents=True, exist_ok=True)
        self.file = (self.out / "recorder.jsonl").open("w")
        self.paths: dict[str, list[tuple[float, float]]] = {}

    def write(self, row: dict) -> None:
        with self.lock:
            self.file.write(json.dumps(row) + "\n")

    def keep_state(self, car: str, state: CarState, now: float) -> None:
        self.write({"t": now, "kind": "state", "car": car, "x": state.x, "y": state.y, "vx": state.vx, "vy": state.vy})
        with self.lock:
            self.paths.setdefault(car, []).append((state.x, state.y))

    def on_command(self, sample: zenoh.Sample) -> None:
        got = self.accept(sample, "cmd", decode_command)
        if got is not None:
            car, cmd = got
            self.write({"t": self.clock.now(), "kind": "cmd_vel", "car": car, "vx": cmd.vx, "vy": cmd.vy})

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


def send_estop(cfg: DictConfig) -> dict:
    """Publish one e-stop message (``estop.value``; fleet-wide or for ``car_id``) and return."""
    conf = zenoh_config(cfg, "client")
    target = FLEET_ESTOP_KEY if cfg.estop.fleet else key(cfg.car_id, "estop")
    with zenoh.open(conf) as session:
        pub = control_publisher(session, target, BOOL)
        wait_for_subscriber(pub, 5.0)
        pub.put(encode_bool(bool(cfg.estop.value)))
        time.sleep(0.1)
    return {"key": target, "value": bool(cfg.estop.value)}


ROLES = {
    "router": RouterNode,
    "world": WorldNode,
    "recorder": RecorderNode,
    "robot": lambda cfg: RobotNode(cfg, cfg.car_id),
    "orca": lambda cfg: OrcaNode(cfg, cfg.car_id),
}
