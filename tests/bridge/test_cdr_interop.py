"""Interop of the bridge's CDR with an independent implementation (cyclonedds-idl) and with byte tables
built from the specification (DDS-XTypes 1.3, 7.4 and 7.6.3.1.2): every valid XCDR1 form of the three
message types decodes, in both byte orders, and everything else is rejected with its reason."""

from __future__ import annotations

import math
import random
import struct

import pytest
from cyclonedds_idl import Endianness

from sgnav.bridge.messages import (
    BOOL,
    ODOMETRY,
    TWIST_STAMPED,
    CarState,
    Rejected,
    VelocityCommand,
    decode_bool,
    decode_command,
    decode_state,
    encode_bool,
    encode_command,
    encode_state,
    encoding,
)

from . import cdr_idl as idl

ORDERS = {"little": Endianness.Little, "big": Endianness.Big}


def odometry(car: str, stamp: float, x: float, y: float, yaw: float, vx_body: float, vy_body: float) -> idl.Odometry:
    sec = int(stamp)
    cov = [0.0] * 36
    return idl.Odometry(
        idl.Header(idl.Time(sec, round((stamp - sec) * 1e9)), "map"),
        f"{car}/base_link",
        idl.PoseWithCovariance(
            idl.Pose(idl.Point(x, y, 0.0), idl.Quaternion(0.0, 0.0, math.sin(yaw / 2), math.cos(yaw / 2))), cov
        ),
        idl.TwistWithCovariance(idl.Twist(idl.Vector3(vx_body, vy_body, 0.0), idl.Vector3(0.0, 0.0, 0.0)), cov),
    )


def twist_stamped(stamp: float, vx: float, vy: float) -> idl.TwistStamped:
    sec = int(stamp)
    header = idl.Header(idl.Time(sec, round((stamp - sec) * 1e9)), "map")
    return idl.TwistStamped(header, idl.Twist(idl.Vector3(vx, vy, 0.0), idl.Vector3(0.0, 0.0, 0.0)))


def samples(n: int = 20):
    rng = random.Random(7)
    for _ in range(n):
        yield (
            rng.choice(["robot", "car_0", "car_12"]),
            rng.uniform(0, 1e5),
            rng.uniform(-50, 50),
            rng.uniform(-50, 50),
            rng.uniform(-math.pi, math.pi),
            rng.uniform(-2, 2),
            rng.uniform(-2, 2),
        )


@pytest.mark.parametrize("order", ORDERS)
def test_cyclone_bytes_decode_in_sgnav(order):
    for car, stamp, x, y, yaw, bx, by in samples():
        raw = odometry(car, stamp, x, y, yaw, bx, by).serialize(endianness=ORDERS[order])
        assert raw[:2] == (b"\x00\x01" if order == "little" else b"\x00\x00")
        state = decode_state(raw, encoding(ODOMETRY), car)
        c, s = math.cos(yaw), math.sin(yaw)
        assert (state.x, state.y) == (x, y) and state.yaw == pytest.approx(yaw, abs=1e-12)
        assert (state.vx, state.vy) == pytest.approx((c * bx - s * by, s * bx + c * by), abs=1e-12)
        assert state.stamp == pytest.approx(stamp, abs=1e-9)
        cmd = decode_command(twist_stamped(stamp, bx, by).serialize(endianness=ORDERS[order]), None, car)
        assert (cmd.vx, cmd.vy) == (bx, by)
    for value in (True, False):
        assert decode_bool(idl.Bool(value).serialize(endianness=ORDERS[order]), encoding(BOOL)) is value


@pytest.mark.parametrize("order", ORDERS)
def test_sgnav_bytes_decode_in_cyclone(order):
    little = order == "little"
    for car, stamp, x, y, yaw, vx, vy in samples():
        raw = encode_state(CarState(car, stamp, x, y, vx, vy, yaw), little_endian=little)
        assert raw[:4] == (b"\x00\x01\x00\x00" if little else b"\x00\x00\x00\x00")
        msg = idl.Odometry.deserialize(raw)
        assert (msg.header.frame_id, msg.child_frame_id) == ("map", f"{car}/base_link")
        assert (msg.pose.pose.position.x, msg.pose.pose.position.y) == (x, y)
        c, s = math.cos(yaw), math.sin(yaw)
        assert msg.twist.twist.linear.x == pytest.approx(c * vx + s * vy, abs=1e-12)
        # and the bytes are the ones cyclone writes for the same message
        assert msg.serialize(endianness=ORDERS[order]) == raw
        raw = encode_command(VelocityCommand(car, stamp, vx, vy), little_endian=little)
        cmd = idl.TwistStamped.deserialize(raw)
        assert (cmd.twist.linear.x, cmd.twist.linear.y, cmd.header.frame_id) == (vx, vy, "map")
        assert cmd.serialize(endianness=ORDERS[order]) == raw
    for value in (True, False):
        assert idl.Bool.deserialize(encode_bool(value, little_endian=little)).data is value


def reason(decode, payload: bytes, *args) -> str:
    with pytest.raises(Rejected) as err:
        decode(payload, *args)
    return err.value.reason


def bool_table() -> list[tuple[bytes, bool]]:
    """std_msgs/Bool forms a DDS writer may send: header (representation, options), body, padding."""
    return [
        (b"\x00\x01\x00\x00\x01", True),  # CDR_LE, no padding (ROS 2, cyclone)
        (b"\x00\x00\x00\x00\x01", True),  # CDR_BE
        (b"\x00\x01\x00\x03\x01\x00\x00\x00", True),  # options announce 3 padding octets
        (b"\x00\x00\x00\x03\x00\xaa\xbb\xcc", False),  # BE, announced padding of any value
        (b"\x00\x01\x00\x00\x01\x00\x00\x00", True),  # padding to 4 octets without announcing it
        (b"\x00\x01\x40\x00\x01", True),  # reserved option bits: ignored, as the receiver must
    ]


def test_bool_byte_table():
    for payload, value in bool_table():
        assert decode_bool(payload, encoding(BOOL)) is value, payload.hex()


def test_command_byte_table_in_both_orders():
    for fmt, rep in (("<", b"\x00\x01"), (">", b"\x00\x00")):
        # TwistStamped: Time (int32, uint32), frame_id (uint32 length incl. NUL, chars), 6 float64 aligned to 8
        body = (
            struct.pack(f"{fmt}iII", 12, 500_000_000, 4) + b"map\x00" + struct.pack(f"{fmt}6d", 0.5, -0.25, 0, 0, 0, 0)
        )
        cmd = decode_command(rep + b"\x00\x00" + body, encoding(TWIST_STAMPED), "robot")
        assert cmd == VelocityCommand("robot", 12.5, 0.5, -0.25)


def test_odometry_with_any_alignment_padding_value():
    # child_frame_id "robot/base_link" ends at body offset 36; the pose's float64s start at 40: 4 octets of
    # alignment padding whose value CDR leaves undefined (some writers do not clear their buffers).
    raw = bytearray(encode_state(CarState("robot", 2.0, 1.0, -1.0, 0.2, 0.1, 0.3)))
    assert raw[4 + 36 : 4 + 40] == b"\x00\x00\x00\x00"
    raw[4 + 36 : 4 + 40] = b"\xde\xad\xbe\xef"
    state = decode_state(bytes(raw), encoding(ODOMETRY), "robot")
    assert (state.x, state.y) == (1.0, -1.0)


def test_every_other_form_is_rejected_with_its_reason():
    enc = encoding(BOOL)
    assert reason(decode_bool, b"\x00\x03\x00\x00\x01", enc) == "encapsulation"  # PL_CDR_LE
    assert reason(decode_bool, b"\x00\x07\x00\x00\x01", enc) == "encapsulation"  # PLAIN_CDR2 LE
    assert reason(decode_bool, b"\x00\x01\x00\x02\x01\x00\x00\x00", enc) == "size"  # announces 2, has 3
    assert reason(decode_bool, b"\x00\x01\x00\x01\x01", enc) == "size"  # announces 1, has 0
    assert reason(decode_bool, b"\x00\x01\x00\x00\x01\x00\x00\x00\x00", enc) == "size"  # 4 octets after the body
    assert reason(decode_bool, b"\x00\x01\x00\x00\x02", enc) == "non_canonical"  # a bool is 0 or 1
    assert reason(decode_bool, b"\x00\x01", enc) == "size"
    cmd = bytearray(encode_command(VelocityCommand("robot", 1.0, 0.5, 0.0)))
    cmd[4 + 15] = ord("x")  # frame_id "map" without its NUL
    assert reason(decode_command, bytes(cmd), encoding(TWIST_STAMPED), "robot") == "decode"
    big_as_little = encode_command(VelocityCommand("robot", 1.0, 0.5, 0.0), little_endian=False)
    relabelled = b"\x00\x01" + big_as_little[2:]
    assert reason(decode_command, relabelled, encoding(TWIST_STAMPED), "robot") in ("decode", "size")
