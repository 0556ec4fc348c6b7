"""A car's decision maker, the base of the robot and ORCA cars: at 1/dt a new target velocity from the
states it sees, at ``output_hz`` its safety checks, and the command it streams on ``sgnav/<car>/cmd_vel``."""

from __future__ import annotations

import math

import zenoh
from omegaconf import DictConfig

from sgnav.bridge.commands import command_format
from sgnav.bridge.messages import CarState, NodeStatus, check_car_id
from sgnav.bridge.node import StateListener, key, safety_config, safety_health, status_values
from sgnav.bridge.safety import CarSafety
from sgnav.sim.config import crowdnav_config


class CarNode(StateListener):
    """A car's decision maker: at 1/dt a new target velocity, at ``output_hz`` the safety checks on
    the states it sees, and the command it streams on ``sgnav/<car>/cmd_vel``."""

    def __init__(self, cfg: DictConfig, car_id: str) -> None:
        super().__init__(cfg, check_car_id(car_id))
        if car_id not in self.known:
            raise ValueError(f"car_id {car_id!r} is not in the fleet {self.cars}")
        self.car_id = car_id
        self.cmd_format = command_format(cfg, car_id)
        self.env = crowdnav_config(cfg.env)
        self.safety = CarSafety(safety_config(cfg, driver=False), needs_neighbours=True)
        self.safety.neighbour_times = dict.fromkeys((c for c in self.cars if c != car_id), -math.inf)
        self.commands_sent = 0
        self.decisions = 0

    def on_estop(self, sample: zenoh.Sample) -> None:
        """E-stops latch here too, so the car commands zero while stopped and a release is accepted."""
        got = self.estop_sample(sample)
        if got is None:
            return
        car, value = got
        with self.lock:
            self.estop_events.append((car is None, value))
        self.wake.set()

    def setup(self) -> None:
        super().setup()
        self.estop_events: list[tuple[bool, bool]] = []
        self.declare_estop_subscribers(self.on_estop, self.car_id)
        self.cmd = self.publisher(key(self.car_id, "cmd_vel"), self.cmd_format.ros_type, control=True)
        self.warm_up()

    def warm_up(self) -> None:
        """One decision on a made-up scene before going live: the first call of torch ops is slow."""
        cars = [CarState(c, 0.0, float(i), 0.0, 0.0, 0.0) for i, c in enumerate(self.cars)]
        self.decide(cars[self.cars.index(self.car_id)], {c.car_id: c for c in cars if c.car_id != self.car_id})

    def decide(self, own: CarState, others: dict[str, CarState]) -> tuple[float, float]:
        """The target velocity (m/s, world frame) for this step."""
        raise NotImplementedError

    def send(self, vx: float, vy: float, now: float) -> None:
        with self.lock:
            own = self.states.get(self.car_id)
        yaw = own[0].yaw if own is not None else 0.0
        self.cmd.put(self.cmd_format.encode(self.car_id, max(now, 0.0), vx, vy, yaw))
        self.commands_sent += 1

    def loop(self) -> None:
        """Decide when the states' stamps reach the next multiple of dt (the motion capture's clock
        paces every car, as the simulator's steps do); stream the safe command on every state received,
        at least at ``output_hz``, and at each watchdog deadline."""
        period = 1.0 / float(self.cfg.clock.output_hz) / self.clock.scale
        dt = self.env.time_step
        next_stamp, wait = 0.0, period
        while not self.stop.is_set():
            self.wake.wait(wait)
            self.wake.clear()
            now = self.clock.now()
            with self.lock:
                states = dict(self.states)
                events, self.estop_events = self.estop_events, []
            for fleet_wide, value in events:
                if not value:
                    self.safety.on_command(0.0, 0.0, now)  # a release starts from standstill
                self.apply_estop(self.safety, fleet_wide, value, now)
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
            # Wake at the next watchdog deadline if it comes before the next period: a stop is sent when due.
            deadline = self.safety.next_deadline(now)
            due = period if deadline is None else (deadline - self.clock.now()) / self.clock.scale
            wait = min(period, max(due, 0.0))

    def shutdown(self) -> None:
        self.send(0.0, 0.0, self.clock.now())

    def status(self) -> dict:
        out = super().status()
        out.update(commands_sent=self.commands_sent, decisions=self.decisions, stops=dict(self.safety.stops))
        return out

    def health(self) -> NodeStatus:
        """Its watchdog's verdict on the last command it streamed (:func:`safety_health`) and its status."""
        return NodeStatus(self.name, *safety_health(self.safety), status_values(self.status()))
