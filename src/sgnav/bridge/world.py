"""``role=world``: the cars and the motion capture in simulation."""

from __future__ import annotations

import logging
import math
import time
from collections import Counter

import numpy as np
import zenoh
from omegaconf import DictConfig

from sgnav.bridge.commands import command_format
from sgnav.bridge.messages import ODOMETRY, CarState, NodeStatus, decode_bool, encode_state
from sgnav.bridge.node import (
    HEARTBEAT_KEY,
    Clock,
    StateListener,
    key,
    polygon_lists,
    safety_config,
    status_values,
)
from sgnav.bridge.safety import CarSafety
from sgnav.sim.config import crowdnav_config
from sgnav.sim.obstacles import clearance
from sgnav.sim.scenarios import generate_scenes

log = logging.getLogger("sgnav.bridge")


class WorldNode(StateListener):
    """Simulation's stand-in for the cars and the motion capture: applies each car's commands through
    the car driver's safety (watchdog, heartbeat, e-stop, speed and acceleration limits), integrates
    them at ``physics_hz``, publishes every car's Odometry at ``state_hz`` (optional noise and
    latency), ends the episode as CrowdNav does (goal, collision with a car or with the scene's obstacles,
    time limit) and writes ``world.json``."""

    def __init__(self, cfg: DictConfig) -> None:
        super().__init__(cfg, "world")
        self.env = crowdnav_config(cfg.env)
        scene = self.env.scene
        scenes = generate_scenes(cfg.env.scenario, [int(cfg.seed)], int(cfg.env.num_humans), scene)
        self.pos = np.concatenate(([scene.robot_start], scenes.human_pos[0])).astype(np.float64)
        self.vel = np.zeros_like(self.pos)
        self.radius = np.array([scene.robot_radius] + [scene.human_radius] * int(cfg.env.num_humans))
        self.drivers = {c: CarSafety(safety_config(cfg, driver=True)) for c in self.cars}
        self.formats = {c: command_format(cfg, c) for c in self.cars}
        self.autopilot_car = cfg.world.autopilot_car
        if self.autopilot_car is not None and self.autopilot_car not in self.cars:
            raise ValueError(f"world.autopilot_car {self.autopilot_car!r} is not in the fleet {self.cars}")
        self.autopilot = None
        self.commands = Counter()
        self.rng = np.random.default_rng(int(cfg.seed))
        self.record: dict[str, list] = {"t": [], "pos": [], "vel": [], "cmd": []}
        self.outcome: dict = {"outcome": "not_started", "time": 0.0}

    def gaps(self) -> tuple[float, float]:
        """The robot's smallest gap (m) now to a car and to the scene's obstacles (walls included),
        negative in contact; inf where there is none."""
        sep = np.linalg.norm(self.pos[1:] - self.pos[0], axis=-1) - self.radius[1:] - self.radius[0]
        obstacles = self.env.scene.obstacles
        wall = float(clearance(self.pos[:1], obstacles)[0]) - self.radius[0] if obstacles else math.inf
        return (float(sep.min()) if sep.size else math.inf), wall

    def on_command(self, sample: zenoh.Sample) -> None:
        now = self.clock.now()
        # The simulated cars are omnidirectional and never turn: yaw 0, base_link parallel to map.
        got = self.accept(sample, "cmd", lambda p, e, car: self.formats[car].decode(p, e, car, 0.0, now))
        if got is None:
            return
        car, cmd = got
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
        got = self.estop_sample(sample)
        if got is None:
            return
        target, value = got
        now = self.clock.now()
        with self.lock:
            for car in self.cars if target is None else [target]:
                self.apply_estop(self.drivers[car], target is None, value, now)

    def setup(self) -> None:
        s = self.session
        s.declare_subscriber("sgnav/*/cmd_vel", self.on_command)
        s.declare_subscriber(HEARTBEAT_KEY, self.on_heartbeat)
        self.declare_estop_subscribers(self.on_estop, "*")
        self.pubs = {c: self.publisher(key(c, "state"), ODOMETRY, control=False) for c in self.cars}
        if self.autopilot_car is not None:
            from sgnav.bridge.mavlink import Autopilot

            w = self.cfg.world
            self.autopilot = Autopilot(str(w.autopilot_url), float(w.autopilot_timeout), lambda: self.clock.now())

    def wait_for_cars(self) -> bool:
        """Block until every car of the fleet has a liveliness token (or the start timeout passes)."""
        deadline = time.monotonic() + float(self.cfg.clock.start_timeout)
        while not self.stop.is_set() and time.monotonic() < deadline:
            alive = {
                str(r.ok.key_expr).split("/")[1]
                for r in self.session.liveliness().get("sgnav/*/alive", timeout=1)
                if r.ok
            }
            needed = set(self.cars) | ({f"{self.autopilot_car}_driver"} if self.autopilot_car else set())
            if alive >= needed:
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
        min_sep, outcome, collided_with, k = math.inf, None, None, 0
        while outcome is None:
            t = k * dt_phys
            if not self.clock.sleep_until(t, self.stop):
                outcome = "stopped"
                break
            with self.lock:
                for d in self.drivers.values():
                    d.on_own_state(t)
                outputs = [self.drivers[c].output(t) if c != self.autopilot_car else None for c in self.cars]
            if self.autopilot is not None:  # that car moves as its autopilot drives it (yaw 0: it never turns)
                outputs[self.cars.index(self.autopilot_car)] = self.autopilot.velocity(0.0)
            self.vel = np.array(outputs, dtype=np.float64)
            self.record["t"].append(t)
            self.record["pos"].append(self.pos.copy())
            self.record["vel"].append(self.vel.copy())
            self.record["cmd"].append(outputs)
            if k % state_every == 0:
                self.publish_states(t)
            car_gap, wall_gap = self.gaps()
            min_sep = min(min_sep, car_gap, wall_gap)
            if min(car_gap, wall_gap) < 0:
                # As the simulator's collision_obstacle: a collision that touches an obstacle is the obstacle's.
                outcome, collided_with = "collision", "obstacle" if wall_gap < 0 else "human"
            elif np.linalg.norm(self.pos[0] - goal) < scene.robot_radius:
                outcome = "success"
            elif t >= cfg.time_limit:
                outcome = "timeout"
            self.pos = self.pos + self.vel * dt_phys
            k += 1
        self.outcome = {
            "outcome": outcome,
            "time": round(k * dt_phys - dt_phys, 6),
            "min_separation": min_sep,
            "collided_with": collided_with,
        }
        log.info("world: %s at %.2f s (min separation %.3f m)", outcome, self.outcome["time"], min_sep)

    def shutdown(self) -> None:
        if self.autopilot is not None:
            self.autopilot.close()

    def counts(self) -> dict:
        """Its status without the recorded trajectory: what it reports on ``sgnav/world/status``."""
        out = super().status()
        if self.autopilot is not None:
            out["autopilot"] = {"car": self.autopilot_car, "setpoints": len(self.autopilot.setpoints)}
        with self.lock:
            out.update(
                self.outcome,
                commands_received=dict(self.commands),
                driver_stops={c: dict(d.stops) for c, d in self.drivers.items()},
            )
        return out

    def status(self) -> dict:
        out = self.counts()
        with self.lock:
            out.update(
                cars=self.cars,
                obstacles=polygon_lists(self.env.scene.obstacles),
                trajectory={
                    "t": self.record["t"],
                    "pos": np.asarray(self.record["pos"]).tolist(),
                    "cmd": np.asarray(self.record["cmd"]).tolist(),
                },
            )
        return out

    def health(self) -> NodeStatus:
        return NodeStatus(self.name, "ok", "", status_values(self.counts()))
