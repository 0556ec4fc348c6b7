"""Fail-safe logic of a car on the bridge, as pure functions of the inputs and an injected clock.

A car must stop whatever goes wrong on the network. Every function here takes ``now`` (s, the car's
monotonic clock) instead of reading a clock, so the tests drive time by hand.

- command watchdog: the car stands still once its last valid command is ``cmd_timeout`` old: it
  decelerates at ``max_accel`` from the moment it must to be at zero then, is zero from then on
  whatever the output times were, and streams zeros after;
- own state older than ``state_timeout``, a neighbour's state older than the policy's history window,
  a latched e-stop (fleet-wide or this car's) or a missing ground-station heartbeat -> zero at once;
- speed clamp to ``max_speed`` keeping the direction, and an acceleration limit on every output;
- after an e-stop release a policy node commands zero for ``release_hold``: the drivers refuse a release
  while a non-zero command is in force, and the release reaches each driver and each node by its own
  path, so a node that resumed at once could reach a driver first and have the release refused there.

Output loops ask :meth:`CarSafety.next_deadline` when the output next changes on its own and wake then,
so a stop is sent at its deadline, not at the next period of the loop.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field


@dataclass(frozen=True)
class SafetyConfig:
    """Limits and timeouts (s, m/s, m/s^2); the defaults follow the reference checklist."""

    cmd_timeout: float = 0.6
    state_timeout: float = 0.3
    neighbour_timeout: float = 0.75
    heartbeat_timeout: float | None = 0.5
    max_speed: float = 1.5
    max_accel: float = 4.0
    release_hold: float = 0.0

    def __post_init__(self) -> None:
        for name in ("cmd_timeout", "state_timeout", "neighbour_timeout", "max_speed", "max_accel"):
            if not getattr(self, name) > 0:
                raise ValueError(f"{name} must be > 0, got {getattr(self, name)}")
        if not self.release_hold >= 0:
            raise ValueError(f"release_hold must be >= 0, got {self.release_hold}")
        if self.heartbeat_timeout is not None and not self.heartbeat_timeout > 0:
            raise ValueError(f"heartbeat_timeout must be > 0 or None, got {self.heartbeat_timeout}")


def is_fresh(last: float | None, now: float, timeout: float) -> bool:
    """Whether an event at ``last`` (None: never) is less than ``timeout`` old at ``now``: at
    ``last + timeout``, its deadline, it is stale."""
    return last is not None and now - last < timeout


def clamp_speed(vx: float, vy: float, max_speed: float) -> tuple[float, float]:
    """Scale (vx, vy) down to ``max_speed`` if faster, keeping its direction; non-finite -> zero."""
    if not (math.isfinite(vx) and math.isfinite(vy)):
        return 0.0, 0.0
    speed = math.hypot(vx, vy)
    if speed <= max_speed:
        return vx, vy
    return vx * max_speed / speed, vy * max_speed / speed


def limit_accel(
    prev: tuple[float, float], target: tuple[float, float], max_accel: float, dt: float
) -> tuple[float, float]:
    """Move from ``prev`` towards ``target`` by at most ``max_accel * dt`` (m/s) in velocity space."""
    dx, dy = target[0] - prev[0], target[1] - prev[1]
    change = math.hypot(dx, dy)
    step = max_accel * max(dt, 0.0)
    if change <= step:
        return target
    return prev[0] + dx * step / change, prev[1] + dy * step / change


@dataclass
class EStop:
    """Latched e-stops: once engaged (fleet-wide or for this car) it holds until released explicitly,
    and a release is refused while a non-zero velocity is being commanded."""

    fleet: bool = False
    car: bool = False

    @property
    def engaged(self) -> bool:
        return self.fleet or self.car

    def set(self, fleet: bool, value: bool, commanded_speed: float) -> bool:
        """Apply an e-stop message (``True`` engages, ``False`` asks to release); returns whether applied."""
        if value:
            if fleet:
                self.fleet = True
            else:
                self.car = True
            return True
        if commanded_speed > 0.0:
            return False
        if fleet:
            self.fleet = False
        else:
            self.car = False
        return True


@dataclass
class CarSafety:
    """The safety state of one car. Feed it events (``on_command``, ``on_own_state``, ...) and ask it
    for the velocity to send (``output``) at the output rate; ``stops`` counts why it stopped."""

    config: SafetyConfig = field(default_factory=SafetyConfig)
    needs_neighbours: bool = False
    last_command: tuple[float, float] = (0.0, 0.0)
    last_command_time: float | None = None
    own_state_time: float | None = None
    neighbour_times: dict[str, float] = field(default_factory=dict)
    heartbeat_time: float | None = None
    estop: EStop = field(default_factory=EStop)
    velocity: tuple[float, float] = (0.0, 0.0)
    output_time: float | None = None
    braked_command: float | None = None  # the time of the command whose braking has begun
    release_time: float | None = None  # the last e-stop release applied
    stops: dict[str, int] = field(default_factory=dict)
    reason: str | None = "no_command"

    def on_command(self, vx: float, vy: float, now: float) -> None:
        """A command that decoded and validated (rejected ones must not be passed here)."""
        self.last_command = clamp_speed(vx, vy, self.config.max_speed)
        self.last_command_time = now

    def on_own_state(self, now: float) -> None:
        self.own_state_time = now

    def on_neighbour_state(self, car_id: str, now: float) -> None:
        self.neighbour_times[car_id] = now

    def on_heartbeat(self, now: float) -> None:
        self.heartbeat_time = now

    def on_estop(self, fleet: bool, value: bool, now: float) -> bool:
        """An e-stop message; a release is refused while a fresh non-zero command is in force (the car
        would jump) or the car still moves; an applied release starts the ``release_hold``."""
        commanded = (
            math.hypot(*self.last_command) if is_fresh(self.last_command_time, now, self.config.cmd_timeout) else 0.0
        )
        applied = self.estop.set(fleet, value, max(commanded, math.hypot(*self.velocity)))
        if applied and not value:
            self.release_time = now
        return applied

    def stop_reason(self, now: float) -> str | None:
        """Why the car must stop at once now (None: it may follow its command)."""
        c = self.config
        if self.estop.engaged:
            return "estop"
        if is_fresh(self.release_time, now, c.release_hold):
            return "estop_release_hold"
        if c.heartbeat_timeout is not None and not is_fresh(self.heartbeat_time, now, c.heartbeat_timeout):
            return "heartbeat"
        if not is_fresh(self.own_state_time, now, c.state_timeout):
            return "own_state_stale"
        if self.needs_neighbours and any(now - t > c.neighbour_timeout for t in self.neighbour_times.values()):
            return "neighbour_stale"
        return None

    def output(self, now: float) -> tuple[float, float]:
        """The velocity (m/s, world frame) to send at ``now``."""
        c = self.config
        reason = self.stop_reason(now)
        dt = 0.0 if self.output_time is None else now - self.output_time
        self.output_time = now
        if reason is None and not is_fresh(self.last_command_time, now, c.cmd_timeout):
            reason = "no_command"  # at standstill by the timeout, however late this output comes
        if reason is not None:
            velocity = (0.0, 0.0)
        else:
            # Start braking early enough to stand still when the command is cmd_timeout old.
            # Once begun, braking goes on until a new command: the slower the car, the later braking
            # would have to start, which must not let the old command drive it again.
            brake = math.hypot(*self.velocity) / c.max_accel
            braking = self.reason == "no_command" and self.braked_command == self.last_command_time
            if not braking and is_fresh(self.last_command_time, now, max(c.cmd_timeout - brake, 0.0)):
                target = self.last_command
            else:
                target, reason = (0.0, 0.0), "no_command"
                self.braked_command = self.last_command_time
            velocity = clamp_speed(*limit_accel(self.velocity, target, c.max_accel, dt), c.max_speed)
        if reason is not None and reason != self.reason:
            self.stops[reason] = self.stops.get(reason, 0) + 1
        self.reason = reason
        self.velocity = velocity
        return velocity

    def next_deadline(self, now: float) -> float | None:
        """The earliest time after ``now`` (s) at which :meth:`output` changes with no new input: a
        timeout of the own state, the heartbeat, a neighbour's state or the command, the end of the hold
        after a release, or the start of the braking before the command's timeout; None when none is
        pending."""
        c = self.config
        times = []
        if self.own_state_time is not None:
            times.append(self.own_state_time + c.state_timeout)
        if c.heartbeat_timeout is not None and self.heartbeat_time is not None:
            times.append(self.heartbeat_time + c.heartbeat_timeout)
        if self.needs_neighbours:
            times += [t + c.neighbour_timeout for t in self.neighbour_times.values()]
        if self.release_time is not None:
            times.append(self.release_time + c.release_hold)
        if self.last_command_time is not None:
            end = self.last_command_time + c.cmd_timeout
            times.append(end)
            if self.reason != "no_command":  # not braking yet: it starts when the speed needs it
                times.append(end - math.hypot(*self.velocity) / c.max_accel)
        pending = [t for t in times if t > now]
        return min(pending) if pending else None
