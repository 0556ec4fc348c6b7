"""ROS 2 messages on the bridge: CDR of ``nav_msgs/msg/Odometry`` (car state), ``geometry_msgs/msg/
TwistStamped`` (velocity command), ``std_msgs/msg/Bool`` (e-stop), ``diagnostic_msgs/msg/DiagnosticStatus``
(a node's health) and ``std_msgs/msg/Float32MultiArray`` (the robot's attention), serialised with rosbags.

Decoding accepts every valid XCDR1 (plain CDR) form a DDS writer or bridge sends, and nothing else:

- the encapsulation header (DDS-XTypes 1.3, 7.6.3.1.2) is CDR_BE (``00 00``) or CDR_LE (``00 01``);
  other representations (PL_CDR, XCDR2) are rejected as ``encapsulation``. Of its two options octets
  the two low bits give the number of padding octets at the end of the payload; the other bits are
  reserved and ignored, as the specification tells receivers;
- the body is the message in that byte order: every octet that carries data is exactly what the
  message it decodes to serialises to (so a bool is 0 or 1, a string ends with its NUL), while the
  alignment padding octets inside it may hold anything (CDR leaves their value undefined);
- after the body come the padding octets the options announce, or, when they announce none, at most
  the 3 octets that bring the payload to a multiple of 4 (as writers that leave the options at 0 do);
- every number is finite, a stamp's seconds are >= 0 and its nanoseconds below 1e9, and the car and
  frames are the expected ones.

Anything else raises :class:`Rejected` with a short reason that callers count (``make fuzz`` tries
millions of mutated payloads on every decoder, :mod:`sgnav.bridge.fuzz`). Encoding writes what
ROS 2 writes: CDR_LE, options 0, no final padding (``little_endian=False`` gives CDR_BE).
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass

import numpy as np
from rosbags.serde import SerdeError
from rosbags.typesys import Stores, get_typestore

ODOMETRY = "nav_msgs/msg/Odometry"
TWIST_STAMPED = "geometry_msgs/msg/TwistStamped"
TWIST = "geometry_msgs/msg/Twist"
POSE_STAMPED = "geometry_msgs/msg/PoseStamped"
BOOL = "std_msgs/msg/Bool"
DIAGNOSTIC_STATUS = "diagnostic_msgs/msg/DiagnosticStatus"
FLOAT32_ARRAY = "std_msgs/msg/Float32MultiArray"
CMD_FRAMES = ("map", "base_link")
"""Frames of a velocity command: the world (``map``) or the car's body (``<car>/base_link``, REP 103/105:
x forward, y left), where a ROS 2 base controller takes cmd_vel."""
CAR_ID = re.compile(r"[a-z0-9_]+")
WORLD_FRAME = "map"

_TS = get_typestore(Stores.ROS2_HUMBLE)
_T = _TS.types


REASONS = (
    "wrong_type",
    "size",
    "encapsulation",
    "decode",
    "non_canonical",
    "non_finite",
    "stamp",
    "frame",
    "unknown_car",
    "engage_only",
    "attachment",
    "name",
)
"""Every reason a decoder gives: the counters a subscriber keeps."""


class Rejected(ValueError):
    """A payload that must not be used; ``reason`` is one of :data:`REASONS` (a counter name)."""

    def __init__(self, reason: str, detail: str = "") -> None:
        if reason not in REASONS:
            raise ValueError(f"unknown rejection reason {reason!r}; expected one of {', '.join(REASONS)}")
        super().__init__(f"{reason}: {detail}" if detail else reason)
        self.reason = reason


def encoding(ros_type: str) -> str:
    """The Zenoh encoding string of a ROS type, as zenoh-bridge-ros2dds and rmw_zenoh users expect."""
    return f"application/cdr;{ros_type}"


def check_car_id(car_id: str) -> str:
    """``car_id`` if it is a valid key chunk and ROS name ([a-z0-9_]+), else ValueError."""
    if not isinstance(car_id, str) or not CAR_ID.fullmatch(car_id):
        raise ValueError(f"car id must match [a-z0-9_]+, got {car_id!r}")
    return car_id


def base_frame(car_id: str) -> str:
    return f"{car_id}/base_link"


@dataclass(frozen=True)
class CarState:
    """A car's state in the world frame: stamp (s), position (m), yaw (rad), velocity (m/s)."""

    car_id: str
    stamp: float
    x: float
    y: float
    vx: float
    vy: float
    yaw: float = 0.0


@dataclass(frozen=True)
class VelocityCommand:
    """A velocity command in the world frame (m/s) for one omnidirectional car; stamp in s."""

    car_id: str
    stamp: float
    vx: float
    vy: float


def to_body(vx: float, vy: float, yaw: float) -> tuple[float, float]:
    """A world-frame velocity (m/s) in the body frame of a car at ``yaw`` (rad): rotated by -yaw."""
    c, s = math.cos(yaw), math.sin(yaw)
    return c * vx + s * vy, -s * vx + c * vy


def to_world(vx: float, vy: float, yaw: float) -> tuple[float, float]:
    """A body-frame velocity (m/s) of a car at ``yaw`` (rad) in the world frame: rotated by +yaw."""
    c, s = math.cos(yaw), math.sin(yaw)
    return c * vx - s * vy, s * vx + c * vy


def _time(stamp: float):
    if not math.isfinite(stamp) or not 0 <= stamp < 2**31:  # builtin_interfaces/Time.sec is an int32
        raise ValueError(f"stamp must be a time in [0, 2^31) s, got {stamp}")
    sec = int(stamp)
    return _T["builtin_interfaces/msg/Time"](sec=sec, nanosec=min(int(round((stamp - sec) * 1e9)), 999_999_999))


def _header(stamp: float, frame_id: str):
    return _T["std_msgs/msg/Header"](stamp=_time(stamp), frame_id=frame_id)


def _yaw_quaternion(yaw: float):
    return _T["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=math.sin(yaw / 2), w=math.cos(yaw / 2))


def _yaw(q) -> float:
    """The yaw (rad) of a unit quaternion; Rejected when it is not one."""
    norm = math.hypot(q.x, q.y, q.z, q.w)  # squares of components near 1e300 would overflow
    if abs(norm - 1.0) > 1e-3:
        raise Rejected("non_finite", f"orientation is not a unit quaternion (norm {norm:.4f})")
    return math.atan2(2 * (q.w * q.z + q.x * q.y), 1 - 2 * (q.y**2 + q.z**2))


def _vec(x: float, y: float, z: float = 0.0):
    return _T["geometry_msgs/msg/Vector3"](x=float(x), y=float(y), z=float(z))


CDR_BE, CDR_LE = b"\x00\x00", b"\x00\x01"
"""The XCDR1 representation identifiers of a final type's payload (DDS-XTypes 1.3, Table 60)."""


def _serialize(msg, ros_type: str, little_endian: bool = True) -> bytes:
    return bytes(_TS.serialize_cdr(msg, ros_type, little_endian=little_endian))


def _body_layout(msg, ros_type: str, little_endian: bool) -> tuple[bytes, bytes]:
    """The CDR body of ``msg`` (after the 4-octet header) and a mask of its alignment padding octets: the
    body serialised into a buffer of 0x00 and one of 0xFF differs exactly where nothing is written."""
    msgdef = _TS.get_msgdef(ros_type)
    size = msgdef.getsize_cdr(0, msg, _TS)
    write = msgdef.serialize_cdr_le if little_endian else msgdef.serialize_cdr_be
    bodies = []
    for fill in (0x00, 0xFF):
        raw = memoryview(bytearray([fill]) * size)
        write(raw, 0, msg, _TS)
        bodies.append(bytes(raw))
    return bodies[0], bytes(int(a != b) for a, b in zip(*bodies, strict=True))


def _deserialize(payload: bytes, enc: str | None, ros_type: str):
    if enc is not None and enc != encoding(ros_type):
        raise Rejected("wrong_type", f"encoding {enc!r}, expected {encoding(ros_type)!r}")
    payload = bytes(payload)
    if len(payload) < 4:
        raise Rejected("size", f"{len(payload)} bytes cannot hold a CDR header")
    if payload[:2] not in (CDR_BE, CDR_LE):
        raise Rejected("encapsulation", f"representation {payload[:2].hex()} is not CDR_BE or CDR_LE")
    little = payload[:2] == CDR_LE
    declared = payload[3] & 0b11
    try:
        msg = _TS.deserialize_cdr(payload, ros_type)
    except (SerdeError, ValueError, IndexError, UnicodeDecodeError) as e:
        raise Rejected("size" if "size mismatch" in str(e) else "decode", f"{ros_type}: {e}") from None
    body, padding = _body_layout(msg, ros_type, little)
    tail = len(payload) - 4 - len(body)
    if declared:
        if tail != declared:
            raise Rejected("size", f"{tail} octets after the {ros_type} body, the header announces {declared}")
    elif tail != 0 and not (0 < tail <= 3 and len(payload) % 4 == 0):
        raise Rejected("size", f"{len(payload)} bytes for a {4 + len(body)}-byte {ros_type}")
    got = payload[4 : 4 + len(body)]
    if any(g != b and not pad for g, b, pad in zip(got, body, padding, strict=True)):
        raise Rejected("non_canonical", f"{ros_type} bytes differ from the message they decode to")
    return msg


def _stamp(header) -> float:
    """A header's stamp in s; Rejected when it is before 1970 (a negative int32 sec, which our clocks never
    send) or its nanoseconds are not below 1e9 (builtin_interfaces/Time)."""
    if header.stamp.sec < 0 or header.stamp.nanosec >= 1_000_000_000:
        raise Rejected("stamp", f"sec {header.stamp.sec}, nanosec {header.stamp.nanosec}")
    return header.stamp.sec + header.stamp.nanosec * 1e-9


def _finite(**values: float) -> None:
    bad = [k for k, v in values.items() if not math.isfinite(v)]
    if bad:
        raise Rejected("non_finite", ", ".join(bad))


def encode_state(state: CarState, *, little_endian: bool = True) -> bytes:
    """CDR Odometry: pose in ``map``, twist in ``<car>/base_link`` (the world velocity rotated by -yaw)."""
    check_car_id(state.car_id)
    pose = _T["geometry_msgs/msg/Pose"](
        position=_T["geometry_msgs/msg/Point"](x=float(state.x), y=float(state.y), z=0.0),
        orientation=_yaw_quaternion(state.yaw),
    )
    twist = _T[TWIST](linear=_vec(*to_body(state.vx, state.vy, state.yaw)), angular=_vec(0.0, 0.0, 0.0))
    cov = np.zeros(36, dtype=np.float64)
    msg = _T[ODOMETRY](
        header=_header(state.stamp, WORLD_FRAME),
        child_frame_id=base_frame(state.car_id),
        pose=_T["geometry_msgs/msg/PoseWithCovariance"](pose=pose, covariance=cov),
        twist=_T["geometry_msgs/msg/TwistWithCovariance"](twist=twist, covariance=cov.copy()),
    )
    return _serialize(msg, ODOMETRY, little_endian)


def decode_state(payload: bytes, enc: str | None, car_id: str, known: frozenset[str] | None = None) -> CarState:
    """The CarState of ``car_id`` (the car named by the key) from an Odometry payload; Rejected otherwise.

    ``known``: the fleet's car ids; a state of any other car is rejected as ``unknown_car``.
    """
    if known is not None and car_id not in known:
        raise Rejected("unknown_car", car_id)
    msg = _deserialize(payload, enc, ODOMETRY)
    if msg.header.frame_id != WORLD_FRAME or msg.child_frame_id != base_frame(car_id):
        raise Rejected("frame", f"frames {msg.header.frame_id!r}/{msg.child_frame_id!r} for car {car_id!r}")
    p, q, t, w = msg.pose.pose.position, msg.pose.pose.orientation, msg.twist.twist.linear, msg.twist.twist.angular
    _finite(x=p.x, y=p.y, z=p.z, qx=q.x, qy=q.y, qz=q.z, qw=q.w, vx=t.x, vy=t.y, vz=t.z, wx=w.x, wy=w.y, wz=w.z)
    if not (np.isfinite(msg.pose.covariance).all() and np.isfinite(msg.twist.covariance).all()):
        raise Rejected("non_finite", "covariance")
    yaw = _yaw(q)
    vx, vy = to_world(t.x, t.y, yaw)
    _finite(world_vx=vx, world_vy=vy)  # finite body components near the float limit can sum past it
    return CarState(car_id, _stamp(msg.header), p.x, p.y, vx, vy, yaw)


def cmd_frame_id(car_id: str, frame: str) -> str:
    """The ``frame_id`` of a command in ``frame`` (``map`` or ``base_link``, see :data:`CMD_FRAMES`)."""
    if frame not in CMD_FRAMES:
        raise ValueError(f"command frame must be one of {', '.join(CMD_FRAMES)}, got {frame!r}")
    return WORLD_FRAME if frame == "map" else base_frame(car_id)


def encode_command(cmd: VelocityCommand, *, frame: str = "map", little_endian: bool = True) -> bytes:
    """CDR TwistStamped of ``cmd``'s velocity, which is already in ``frame`` (``header.frame_id`` is
    ``map`` or ``<car>/base_link``)."""
    check_car_id(cmd.car_id)
    twist = _T[TWIST](linear=_vec(cmd.vx, cmd.vy), angular=_vec(0.0, 0.0, 0.0))
    msg = _T[TWIST_STAMPED](header=_header(cmd.stamp, cmd_frame_id(cmd.car_id, frame)), twist=twist)
    return _serialize(msg, TWIST_STAMPED, little_endian)


def decode_command(payload: bytes, enc: str | None, car_id: str, frame: str = "map") -> VelocityCommand:
    """The command for ``car_id`` (the car named by the key) from a TwistStamped payload in ``frame``
    (its velocity stays in that frame); Rejected otherwise."""
    msg = _deserialize(payload, enc, TWIST_STAMPED)
    expected = cmd_frame_id(car_id, frame)
    if msg.header.frame_id != expected:
        raise Rejected("frame", f"command frame {msg.header.frame_id!r}, expected {expected!r}")
    lin, ang = msg.twist.linear, msg.twist.angular
    _finite(vx=lin.x, vy=lin.y, vz=lin.z, wx=ang.x, wy=ang.y, wz=ang.z)
    return VelocityCommand(car_id, _stamp(msg.header), lin.x, lin.y)


def encode_twist(vx: float, vy: float, *, little_endian: bool = True) -> bytes:
    """CDR ``geometry_msgs/Twist`` (no header: a base controller reads it in the car's base_link)."""
    return _serialize(_T[TWIST](linear=_vec(vx, vy), angular=_vec(0.0, 0.0, 0.0)), TWIST, little_endian)


def decode_twist(payload: bytes, enc: str | None) -> tuple[float, float]:
    """(vx, vy) of a plain Twist payload (m/s, the receiver's base_link); Rejected otherwise."""
    msg = _deserialize(payload, enc, TWIST)
    lin, ang = msg.linear, msg.angular
    _finite(vx=lin.x, vy=lin.y, vz=lin.z, wx=ang.x, wy=ang.y, wz=ang.z)
    return lin.x, lin.y


@dataclass(frozen=True)
class Pose2D:
    """A planar pose from motion capture: stamp (s, the capture system's clock), position (m), yaw (rad)."""

    stamp: float
    x: float
    y: float
    yaw: float


def encode_pose(pose: Pose2D, frame_id: str = WORLD_FRAME, *, z: float = 0.0, little_endian: bool = True) -> bytes:
    """CDR ``geometry_msgs/PoseStamped`` (what vrpn_mocap and mocap4r2 publish per rigid body)."""
    body = _T["geometry_msgs/msg/Pose"](
        position=_T["geometry_msgs/msg/Point"](x=float(pose.x), y=float(pose.y), z=float(z)),
        orientation=_yaw_quaternion(pose.yaw),
    )
    msg = _T[POSE_STAMPED](header=_header(pose.stamp, frame_id), pose=body)
    return _serialize(msg, POSE_STAMPED, little_endian)


def decode_pose(payload: bytes, enc: str | None, frame_id: str) -> Pose2D:
    """The planar pose of a PoseStamped payload in ``frame_id`` (yaw from the quaternion, which must be a
    unit one); Rejected otherwise."""
    msg = _deserialize(payload, enc, POSE_STAMPED)
    if msg.header.frame_id != frame_id:
        raise Rejected("frame", f"pose frame {msg.header.frame_id!r}, expected {frame_id!r}")
    p, q = msg.pose.position, msg.pose.orientation
    _finite(x=p.x, y=p.y, z=p.z, qx=q.x, qy=q.y, qz=q.z, qw=q.w)
    yaw = _yaw(q)
    return Pose2D(_stamp(msg.header), p.x, p.y, yaw)


def encode_bool(value: bool, *, little_endian: bool = True) -> bytes:
    return _serialize(_T[BOOL](data=bool(value)), BOOL, little_endian)


def decode_bool(payload: bytes, enc: str | None) -> bool:
    """A std_msgs/Bool payload (data byte exactly 0 or 1); Rejected otherwise."""
    return bool(_deserialize(payload, enc, BOOL).data)


def decode_engage(payload: bytes, enc: str | None) -> bool:
    """An engage-only e-stop: a std_msgs/Bool that is true; a release (false) is Rejected as ``engage_only``."""
    if not decode_bool(payload, enc):
        raise Rejected("engage_only", "a release on an engage-only e-stop key")
    return True


STATUS_LEVELS = ("ok", "warn", "error", "stale")
"""A node's health, as DiagnosticStatus's level byte 0 .. 3 (OK, WARN, ERROR, STALE)."""
MAX_STATUS_BYTES = 16384
"""The largest status payload a receiver decodes: a node's counters fit in a few hundred bytes."""


@dataclass(frozen=True)
class NodeStatus:
    """A node's health: its name, a level of :data:`STATUS_LEVELS`, a one-line message (the reason it is
    not ok), and named values (its counters, stops and settings) as strings."""

    node: str
    level: str
    message: str
    values: dict[str, str]


def encode_status(status: NodeStatus, *, little_endian: bool = True) -> bytes:
    """CDR DiagnosticStatus: name and hardware_id the node's name, level byte, message, key-value pairs."""
    check_car_id(status.node)
    if status.level not in STATUS_LEVELS:
        raise ValueError(f"status level must be one of {', '.join(STATUS_LEVELS)}, got {status.level!r}")
    pairs = [_T["diagnostic_msgs/msg/KeyValue"](key=str(k), value=str(v)) for k, v in status.values.items()]
    msg = _T[DIAGNOSTIC_STATUS](
        level=STATUS_LEVELS.index(status.level),
        name=status.node,
        message=status.message,
        hardware_id=status.node,
        values=pairs,
    )
    return _serialize(msg, DIAGNOSTIC_STATUS, little_endian)


def decode_status(payload: bytes, enc: str | None, node: str) -> NodeStatus:
    """The status of ``node`` (the node named by the key) from a DiagnosticStatus payload; Rejected when it
    is larger than :data:`MAX_STATUS_BYTES`, names another node, has an unknown level or repeats a key."""
    if len(payload) > MAX_STATUS_BYTES:
        raise Rejected("size", f"{len(payload)} bytes, at most {MAX_STATUS_BYTES} for a status")
    msg = _deserialize(payload, enc, DIAGNOSTIC_STATUS)
    if msg.name != node or msg.hardware_id != node:
        raise Rejected("name", f"status of {msg.name!r} ({msg.hardware_id!r}) on the key of {node!r}")
    level = int(msg.level)
    if not 0 <= level < len(STATUS_LEVELS):
        raise Rejected("decode", f"status level {level}, expected 0 .. {len(STATUS_LEVELS) - 1}")
    values = {kv.key: kv.value for kv in msg.values}
    if len(values) != len(msg.values):
        raise Rejected("decode", "a status key appears twice")
    return NodeStatus(node, STATUS_LEVELS[level], msg.message, values)


def encode_attention(weights: list[float] | np.ndarray, label: str = "humans", *, little_endian: bool = True) -> bytes:
    """CDR Float32MultiArray: one weight per human in the fleet's order (``car_0`` ..), one dimension."""
    data = np.asarray(weights, dtype=np.float32).reshape(-1)
    dim = _T["std_msgs/msg/MultiArrayDimension"](label=label, size=data.size, stride=data.size)
    msg = _T[FLOAT32_ARRAY](layout=_T["std_msgs/msg/MultiArrayLayout"](dim=[dim], data_offset=0), data=data)
    return _serialize(msg, FLOAT32_ARRAY, little_endian)


def decode_attention(payload: bytes, enc: str | None, humans: int) -> tuple[float, ...]:
    """The robot's attention over ``humans`` humans (weights in [0, 1], summing to at most 1: the rest is
    the robot's attention to itself) from a Float32MultiArray payload; Rejected otherwise."""
    if len(payload) > 64 + 4 * humans + 256:  # header, layout with a short label, the weights
        raise Rejected("size", f"{len(payload)} bytes for {humans} weights")
    msg = _deserialize(payload, enc, FLOAT32_ARRAY)
    dims = msg.layout.dim
    if len(dims) != 1 or dims[0].size != humans or msg.layout.data_offset != 0 or len(msg.data) != humans:
        raise Rejected(
            "size", f"{len(msg.data)} weights in layout {[(d.label, d.size) for d in dims]}, expected {humans}"
        )
    with np.errstate(invalid="ignore"):  # a signalling NaN warns when cast
        w = np.asarray(msg.data, dtype=np.float64)
    if not np.isfinite(w).all():
        raise Rejected("non_finite", "attention weight")
    if (w < 0).any() or w.sum() > 1 + 1e-4:
        raise Rejected("decode", "attention weights must be >= 0 and sum to at most 1")
    return tuple(float(x) for x in w)
