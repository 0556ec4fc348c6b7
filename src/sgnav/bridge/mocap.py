"""``role=mocap``: motion capture in, the cars' states out. Subscribes to one ``geometry_msgs/PoseStamped``
per car (what vrpn_mocap and mocap4r2 publish per rigid body, through the ROS 2 bridge), keeps a
:class:`PoseTracker` per car, and publishes each car's ``nav_msgs/Odometry`` on ``sgnav/<car>/state`` at
``clock.state_hz`` while its pose is fresh.

The tracker rejects, and the node counts, poses that are stale (a car whose last accepted pose is older
than ``mocap.stale_timeout`` on the node's clock is not published at all, so every car's own watchdog
stops it), out of order or repeated (stamp not after the last accepted one), or that jump (imply a speed
above ``mocap.max_speed``: a marker swap or a reflection; after ``mocap.reacquire_after`` of them in a
row the new position is taken, the car having been moved). Velocity is the finite difference of
accepted poses over their capture stamps, through a first-order low-pass at ``velocity_cutoff_hz``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import zenoh
from omegaconf import DictConfig

from sgnav.bridge.messages import ODOMETRY, POSE_STAMPED, CarState, Pose2D, Rejected, decode_pose, encode_state
from sgnav.bridge.node import Node, key
from sgnav.bridge.rmw_zenoh import data_key, declare_subscriber_tokens, sample_attachment


@dataclass(frozen=True)
class TrackerConfig:
    """Limits of a pose stream (s, m/s, Hz)."""

    stale_timeout: float = 0.2
    max_speed: float = 3.0
    reacquire_after: int = 10
    velocity_cutoff_hz: float = 4.0

    def __post_init__(self) -> None:
        for name in ("stale_timeout", "max_speed", "velocity_cutoff_hz"):
            if not getattr(self, name) > 0:
                raise ValueError(f"{name} must be > 0, got {getattr(self, name)}")
        if self.reacquire_after < 1:
            raise ValueError(f"reacquire_after must be >= 1, got {self.reacquire_after}")


class PoseTracker:
    """One rigid body's accepted poses and filtered velocity. ``update`` returns None for an accepted
    pose, ``"reacquired"`` for a jump taken after too many in a row, else the rejection reason."""

    def __init__(self, config: TrackerConfig = TrackerConfig()) -> None:
        self.config = config
        self.pose: Pose2D | None = None
        self.received: float | None = None
        self.velocity = (0.0, 0.0)
        self.jumps = 0

    def update(self, pose: Pose2D, received: float) -> str | None:
        """Feed a pose received at ``received`` (the node's clock, s)."""
        c, last = self.config, self.pose
        if last is not None:
            dt = pose.stamp - last.stamp
            if dt <= 0:
                return "out_of_order"
            dx, dy = pose.x - last.x, pose.y - last.y
            if math.hypot(dx, dy) > c.max_speed * dt:
                self.jumps += 1
                if self.jumps < c.reacquire_after:
                    return "jump"
                self._take(pose, received, (0.0, 0.0))
                return "reacquired"
            alpha = 1.0 - math.exp(-2.0 * math.pi * c.velocity_cutoff_hz * dt)
            vx, vy = self.velocity
            self._take(pose, received, (vx + alpha * (dx / dt - vx), vy + alpha * (dy / dt - vy)))
            return None
        self._take(pose, received, (0.0, 0.0))
        return None

    def _take(self, pose: Pose2D, received: float, velocity: tuple[float, float]) -> None:
        self.pose, self.received, self.velocity, self.jumps = pose, received, velocity, 0

    def state(self, car_id: str, now: float) -> CarState | None:
        """The car's state at ``now`` (node clock), or None when its last accepted pose is stale."""
        if self.pose is None or now - self.received > self.config.stale_timeout:
            return None
        p = self.pose
        return CarState(car_id, p.stamp, p.x, p.y, *self.velocity, p.yaw)


class MocapNode(Node):
    """The motion-capture bridge of the whole fleet."""

    def __init__(self, cfg: DictConfig) -> None:
        super().__init__(cfg, "mocap")
        m = cfg.mocap
        config = TrackerConfig(
            float(m.stale_timeout), float(m.max_speed), int(m.reacquire_after), float(m.velocity_cutoff_hz)
        )
        self.trackers = {c: PoseTracker(config) for c in self.cars}
        self.frame_id = str(m.frame_id)
        self.published = dict.fromkeys(self.cars, 0)
        self.rmw = cfg.ros2.transport == "rmw_zenoh"  # poses from a ROS 2 node on rmw_zenoh: typed keys, attachments

    def on_pose(self, car: str, sample: zenoh.Sample) -> None:
        now = self.clock.now()
        try:
            if self.rmw:
                sample_attachment(sample)
            pose = decode_pose(sample.payload.to_bytes(), self.encoding_of(sample), self.frame_id)
        except Rejected as e:
            self.count(f"rejected_pose_{e.reason}")
            return
        with self.lock:
            verdict = self.trackers[car].update(pose, now)
        self.count("poses" if verdict is None else verdict if verdict == "reacquired" else f"rejected_pose_{verdict}")

    def setup(self) -> None:
        ros2 = self.cfg.ros2
        if self.rmw:
            topics = ["/" + str(self.cfg.mocap.pose_key).format(car=c) for c in self.cars]
            self.tokens = declare_subscriber_tokens(
                self.session, int(ros2.domain), topics, POSE_STAMPED, f"{ros2.node}_mocap"
            )
        for car in self.cars:
            keyexpr = str(self.cfg.mocap.pose_key).format(car=car)
            if self.rmw:
                keyexpr = data_key(int(ros2.domain), "/" + keyexpr, POSE_STAMPED)
            self.session.declare_subscriber(keyexpr, lambda sample, car=car: self.on_pose(car, sample))
        self.pubs = {c: self.publisher(key(c, "state"), ODOMETRY, control=False) for c in self.cars}

    def loop(self) -> None:
        period = 1.0 / float(self.cfg.clock.state_hz)
        t = self.clock.now()
        while self.clock.sleep_until(t, self.stop):
            now = self.clock.now()
            with self.lock:
                states = {c: tr.state(c, now) for c, tr in self.trackers.items()}
            for car, state in states.items():
                if state is None:
                    self.count(f"stale_{car}")
                    continue
                self.pubs[car].put(encode_state(state))
                self.published[car] += 1
            t += period

    def status(self) -> dict:
        out = super().status()
        out["published"] = dict(self.published)
        return out
