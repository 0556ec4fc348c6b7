"""Velocity setpoints to PX4 or ArduPilot over MAVLink (pymavlink), and an autopilot stand-in that
receives them (the world's MAVLink end in SIL, the tests' recording peer).

A setpoint is ``SET_POSITION_TARGET_LOCAL_NED`` with a velocity-only type mask (position, acceleration,
yaw and yaw rate ignored), in ``MAV_FRAME_LOCAL_NED`` (the world velocity as north-east-down: REP 103's
map is east-north-up, so north = y and east = x) or ``MAV_FRAME_BODY_NED`` (the car's forward-right-down:
base_link's x forward, -y). Both autopilots take it for a ground vehicle: PX4 in Offboard mode (it needs
the stream at > 2 Hz before and while in Offboard, and fails safe when it stops), ArduPilot Rover in
Guided mode (it stops when setpoints stop). Arming and the mode switch are the operator's (a ground
station or the RC), not sgnav's: the driver only streams, and streams zeros whenever it must stop.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from dataclasses import dataclass

from pymavlink import mavutil

from sgnav.bridge.messages import to_body, to_world

MAV = mavutil.mavlink
FRAMES = {"local_ned": MAV.MAV_FRAME_LOCAL_NED, "body_ned": MAV.MAV_FRAME_BODY_NED}
VELOCITY_ONLY = (
    MAV.POSITION_TARGET_TYPEMASK_X_IGNORE
    | MAV.POSITION_TARGET_TYPEMASK_Y_IGNORE
    | MAV.POSITION_TARGET_TYPEMASK_Z_IGNORE
    | MAV.POSITION_TARGET_TYPEMASK_AX_IGNORE
    | MAV.POSITION_TARGET_TYPEMASK_AY_IGNORE
    | MAV.POSITION_TARGET_TYPEMASK_AZ_IGNORE
    | MAV.POSITION_TARGET_TYPEMASK_YAW_IGNORE
    | MAV.POSITION_TARGET_TYPEMASK_YAW_RATE_IGNORE
)
"""Type mask 0x0DC7: only vx, vy, vz are used."""
HEARTBEAT_PERIOD = 1.0
"""s between our HEARTBEATs (MAVLink's 1 Hz), so the autopilot sees its companion computer."""


def to_setpoint(vx: float, vy: float, yaw: float, frame: str) -> tuple[float, float]:
    """A world-frame (map, ENU) velocity (m/s) of a car at ``yaw`` as the (vx, vy) of a setpoint in
    ``frame`` (``local_ned``: north, east; ``body_ned``: forward, right)."""
    if frame == "local_ned":
        return vy, vx
    fwd, left = to_body(vx, vy, yaw)
    return fwd, -left


def from_setpoint(sx: float, sy: float, yaw: float, mav_frame: int) -> tuple[float, float]:
    """The world-frame velocity (m/s) of a setpoint's (vx, vy) in ``mav_frame``, for a car at ``yaw``."""
    if mav_frame == MAV.MAV_FRAME_LOCAL_NED:
        return sy, sx
    if mav_frame == MAV.MAV_FRAME_BODY_NED:
        return to_world(sx, -sy, yaw)
    raise ValueError(f"unsupported MAVLink frame {mav_frame}")


class MavlinkOutput:
    """The driver's MAVLink link: velocity setpoints (``send``) and our 1 Hz HEARTBEAT."""

    def __init__(self, url: str, *, baud: int, frame: str, target: tuple[int, int], source: tuple[int, int]) -> None:
        if frame not in FRAMES:
            raise ValueError(f"MAVLink frame must be one of {', '.join(FRAMES)}, got {frame!r}")
        self.frame, self.target = frame, target
        self.link = mavutil.mavlink_connection(url, baud=baud, source_system=source[0], source_component=source[1])
        self.start = time.monotonic()
        self.last_heartbeat = -HEARTBEAT_PERIOD
        self.sent = 0

    def send(self, vx: float, vy: float, yaw: float) -> None:
        """One setpoint of the world-frame velocity (m/s) for a car at ``yaw`` (rad)."""
        now = time.monotonic() - self.start
        if now - self.last_heartbeat >= HEARTBEAT_PERIOD:
            self.link.mav.heartbeat_send(
                MAV.MAV_TYPE_ONBOARD_CONTROLLER, MAV.MAV_AUTOPILOT_INVALID, 0, 0, MAV.MAV_STATE_ACTIVE
            )
            self.last_heartbeat = now
        sx, sy = to_setpoint(vx, vy, yaw, self.frame)
        self.link.mav.set_position_target_local_ned_send(
            int(now * 1000), *self.target, FRAMES[self.frame], VELOCITY_ONLY,
            0.0, 0.0, 0.0, sx, sy, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
        )  # fmt: skip
        self.sent += 1

    def close(self) -> None:
        self.link.close()


@dataclass(frozen=True)
class Setpoint:
    """A received setpoint: when (the receiver's clock, s), its frame and mask, and its (vx, vy, vz)."""

    t: float
    frame: int
    type_mask: int
    vx: float
    vy: float
    vz: float


class Autopilot:
    """An autopilot's MAVLink end, for SIL and tests: receives setpoints on ``url`` (e.g.
    ``udpin:127.0.0.1:14540``), keeps every one (``setpoints``) and, like PX4's offboard failsafe, gives
    zero velocity once the last one is ``timeout`` old. ``clock`` gives the receiver's time (s)."""

    def __init__(self, url: str, timeout: float, clock: Callable[[], float] = time.monotonic) -> None:
        self.link = mavutil.mavlink_connection(url, source_system=1, source_component=1)
        self.timeout, self.clock = timeout, clock
        self.setpoints: list[Setpoint] = []
        self.heartbeats = 0
        self.lock = threading.Lock()
        self.stop = threading.Event()
        self.thread = threading.Thread(target=self._receive, daemon=True)
        self.thread.start()

    def _receive(self) -> None:
        while not self.stop.is_set():
            msg = self.link.recv_match(type=["SET_POSITION_TARGET_LOCAL_NED", "HEARTBEAT"], blocking=True, timeout=0.05)
            if msg is None:
                continue
            with self.lock:
                if msg.get_type() == "HEARTBEAT":
                    self.heartbeats += 1
                else:
                    self.setpoints.append(
                        Setpoint(self.clock(), msg.coordinate_frame, msg.type_mask, msg.vx, msg.vy, msg.vz)
                    )

    def velocity(self, yaw: float = 0.0) -> tuple[float, float]:
        """The world-frame velocity (m/s) the autopilot drives now: its last setpoint, or zero once stale."""
        with self.lock:
            last = self.setpoints[-1] if self.setpoints else None
        if last is None or self.clock() - last.t > self.timeout or last.type_mask != VELOCITY_ONLY:
            return 0.0, 0.0
        return from_setpoint(last.vx, last.vy, yaw, last.frame)

    def close(self) -> None:
        self.stop.set()
        self.thread.join(timeout=1.0)
        self.link.close()
