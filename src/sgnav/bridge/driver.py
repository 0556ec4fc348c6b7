"""``role=driver``: the last metre on the car. Subscribes to the car's ``cmd_vel``, its own state (for the
state watchdog and its yaw), the ground-station heartbeat and the e-stops; runs the driver-side
:class:`~sgnav.bridge.safety.CarSafety` (command watchdog, speed clamp, acceleration limit, latched
e-stop, heartbeat, state age); and streams the safe velocity at ``driver.rate_hz`` to its output:

- ``mavlink``: velocity setpoints to PX4 / ArduPilot (:class:`~sgnav.bridge.mavlink.MavlinkOutput`);
- ``ros2``: the car's own ROS 2 cmd_vel (``driver.ros2.key``, a Twist or TwistStamped in base_link),
  for a base controller behind zenoh-bridge-ros2dds (the key as it is) or rmw_zenoh (``ros2.transport``:
  the typed key, an attachment per sample, and the liveliness tokens of a node and its publisher).

Every stop streams zero setpoints, at the same rate, until the cause clears.
"""

from __future__ import annotations

import math
import time

import zenoh
from omegaconf import DictConfig

from sgnav.bridge.commands import CommandFormat, command_format
from sgnav.bridge.messages import NodeStatus, check_car_id, decode_bool, decode_state
from sgnav.bridge.node import HEARTBEAT_KEY, Node, control_publisher, key, safety_config, safety_health, status_values
from sgnav.bridge.rmw_zenoh import RmwPublisher
from sgnav.bridge.safety import CarSafety


class Ros2Output:
    """The safe velocity republished on the car's ROS 2 cmd_vel key, in its base_link."""

    def __init__(
        self, session: zenoh.Session, car_id: str, key_expr: str, message: str, ros2: DictConfig | None = None
    ) -> None:
        """``ros2``: the config's ``ros2`` group; with ``transport: rmw_zenoh`` ``key_expr`` is the ROS topic."""
        self.car_id = car_id
        self.format = CommandFormat(frame="base_link", message=message)
        if ros2 is not None and ros2.transport == "rmw_zenoh":
            node = f"{ros2.node}_{car_id}"
            self.pub = RmwPublisher(session, int(ros2.domain), "/" + key_expr, self.format.ros_type, node)
        else:
            self.pub = control_publisher(session, key_expr, self.format.ros_type)
        self.clock_start = time.monotonic()
        self.sent = 0

    def send(self, vx: float, vy: float, yaw: float) -> None:
        self.pub.put(self.format.encode(self.car_id, time.monotonic() - self.clock_start, vx, vy, yaw))
        self.sent += 1

    def close(self) -> None:
        self.pub.undeclare()


class DriverNode(Node):
    """The driver of car ``car_id`` (its Zenoh name is ``<car>_driver``)."""

    def __init__(self, cfg: DictConfig, car_id: str) -> None:
        super().__init__(cfg, f"{check_car_id(car_id)}_driver")
        if car_id not in self.known:
            raise ValueError(f"car_id {car_id!r} is not in the fleet {self.cars}")
        self.car_id = car_id
        self.cmd_format = command_format(cfg, car_id)
        self.safety = CarSafety(safety_config(cfg, driver=True))
        self.yaw = 0.0
        self.estop_events: list[tuple[bool, bool]] = []
        self.setpoints = 0
        self.zero_setpoints = 0

    def on_command(self, sample: zenoh.Sample) -> None:
        now = self.clock.now()
        with self.lock:
            yaw = self.yaw
        got = self.accept(sample, "cmd", lambda p, e, car: self.cmd_format.decode(p, e, car, yaw, now))
        if got is not None:
            with self.lock:
                self.safety.on_command(got[1].vx, got[1].vy, now)
            self.count("commands")

    def on_state(self, sample: zenoh.Sample) -> None:
        got = self.accept(sample, "state", lambda p, e, car: decode_state(p, e, car, self.known))
        if got is not None:
            with self.lock:
                self.safety.on_own_state(self.clock.now())
                self.yaw = got[1].yaw

    def on_heartbeat(self, sample: zenoh.Sample) -> None:
        got = self.accept(sample, "heartbeat", lambda p, e, _: decode_bool(p, e))
        if got is not None and got[1]:
            with self.lock:
                self.safety.on_heartbeat(self.clock.now())

    def on_estop(self, sample: zenoh.Sample) -> None:
        got = self.estop_sample(sample)
        if got is None:
            return
        target, value = got
        now = self.clock.now()
        with self.lock:
            self.apply_estop(self.safety, target is None, value, now)

    def setup(self) -> None:
        s, car = self.session, self.car_id
        s.declare_subscriber(key(car, "cmd_vel"), self.on_command)
        s.declare_subscriber(key(car, "state"), self.on_state)
        s.declare_subscriber(HEARTBEAT_KEY, self.on_heartbeat)
        self.declare_estop_subscribers(self.on_estop, car)
        d = self.cfg.driver
        if d.output == "mavlink":
            from sgnav.bridge.mavlink import MavlinkOutput

            m = d.mavlink
            self.output = MavlinkOutput(
                str(m.url),
                baud=int(m.baud),
                frame=str(m.frame),
                target=(int(m.target_system), int(m.target_component)),
                source=(int(m.source_system), int(m.source_component)),
            )
        else:
            self.output = Ros2Output(s, car, str(d.ros2.key).format(car=car), str(d.ros2.message), self.cfg.ros2)

    def loop(self) -> None:
        """Stream the safe velocity at ``driver.rate_hz`` (wall clock), whatever the inputs do, and once
        more whenever a watchdog's deadline falls between two periods, so every stop is sent when due."""
        period = 1.0 / float(self.cfg.driver.rate_hz)
        next_t, tick = time.monotonic(), True
        while not self.stop.is_set():
            with self.lock:
                now = self.clock.now()
                vx, vy = self.safety.output(now)
                deadline = self.safety.next_deadline(now)
                yaw = self.yaw
            self.output.send(vx, vy, yaw)
            self.setpoints += 1
            self.zero_setpoints += vx == 0.0 and vy == 0.0
            if tick:
                next_t += period
            wall = time.monotonic()
            due = None if deadline is None else wall + (deadline - self.clock.now()) / self.clock.scale
            tick = due is None or due >= next_t
            self.stop.wait(max((next_t if tick else due) - wall, 0.0))

    def shutdown(self) -> None:
        for _ in range(3):  # a last zero; the autopilot's own failsafe covers a lost link after that
            self.output.send(0.0, 0.0, self.yaw)
        self.output.close()

    def status(self) -> dict:
        out = super().status()
        with self.lock:
            speed = math.hypot(*self.safety.velocity)
            out.update(
                car=self.car_id,
                output=str(self.cfg.driver.output),
                setpoints=self.setpoints,
                zero_setpoints=self.zero_setpoints,
                stops=dict(self.safety.stops),
                last_speed=speed,
            )
        return out

    def health(self) -> NodeStatus:
        """Its watchdog's verdict on the last setpoint it streamed (:func:`safety_health`) and its status."""
        with self.lock:
            level, message = safety_health(self.safety)
        return NodeStatus(self.name, level, message, status_values(self.status()))
