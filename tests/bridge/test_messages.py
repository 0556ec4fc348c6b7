"""CDR codecs: round trips, interop bytes, and every rejection path."""

from __future__ import annotations

import math
import struct

import pytest
from rosbags.typesys import Stores, get_typestore

from sgnav.bridge.messages import (
    BOOL,
    DIAGNOSTIC_STATUS,
    FLOAT32_ARRAY,
    ODOMETRY,
    TWIST_STAMPED,
    CarState,
    NodeStatus,
    Rejected,
    VelocityCommand,
    check_car_id,
    decode_attention,
    decode_bool,
    decode_command,
    decode_engage,
    decode_state,
    decode_status,
    encode_attention,
    encode_bool,
    encode_command,
    encode_state,
    encode_status,
    encoding,
)

TS = get_typestore(Stores.ROS2_HUMBLE)


def reason(fn, *args) -> str:
    with pytest.raises(Rejected) as info:
        fn(*args)
    return info.value.reason


def test_state_round_trip_with_yaw_and_body_frame_twist():
    state = CarState("car_1", 12.5, 1.25, -3.5, 0.4, -0.7, yaw=0.8)
    raw = encode_state(state)
    back = decode_state(raw, encoding(ODOMETRY), "car_1", frozenset({"car_1", "robot"}))
    assert back.car_id == "car_1" and back.stamp == pytest.approx(12.5)
    for k in ("x", "y", "vx", "vy", "yaw"):
        assert getattr(back, k) == pytest.approx(getattr(state, k), abs=1e-12)
    # What a ROS 2 node sees: Odometry with frames map / car_1/base_link and the twist in the body frame.
    msg = TS.deserialize_cdr(raw, ODOMETRY)
    assert (msg.header.frame_id, msg.child_frame_id) == ("map", "car_1/base_link")
    c, s = math.cos(0.8), math.sin(0.8)
    assert msg.twist.twist.linear.x == pytest.approx(c * 0.4 + s * -0.7)


def test_command_and_bool_round_trip():
    raw = encode_command(VelocityCommand("robot", 3.0, 0.5, -0.25))
    assert decode_command(raw, encoding(TWIST_STAMPED), "robot") == VelocityCommand("robot", 3.0, 0.5, -0.25)
    assert decode_command(raw, None, "robot").vx == 0.5  # encoding is optional metadata
    assert decode_bool(encode_bool(True), encoding(BOOL)) is True
    assert decode_bool(encode_bool(False), encoding(BOOL)) is False
    # DDS writers may pad the message to 4 bytes; padding octets carry no data (CDR leaves them undefined).
    assert decode_bool(encode_bool(True) + b"\0\0\0", encoding(BOOL)) is True
    assert decode_bool(encode_bool(True) + b"\x07\0\0", encoding(BOOL)) is True


def test_rejections():
    cmd = encode_command(VelocityCommand("robot", 1.0, 0.5, 0.0))
    enc = encoding(TWIST_STAMPED)
    assert reason(decode_command, cmd, encoding(ODOMETRY), "robot") == "wrong_type"
    assert reason(decode_command, b"", enc, "robot") == "size"
    assert reason(decode_command, b"garbage garbage garbage", enc, "robot") == "encapsulation"
    assert reason(decode_command, b"\x00\x01\x00\x00garbage garbage", enc, "robot") == "decode"
    assert reason(decode_command, cmd[:-4], enc, "robot") == "decode"
    assert reason(decode_command, cmd + b"\0\0\0\0", enc, "robot") == "size"
    assert reason(decode_bool, encode_bool(True) + b"\0", encoding(BOOL)) == "size"  # 6 bytes: not aligned
    assert reason(decode_bool, b"\x00\x01\x00\x00\x02", encoding(BOOL)) == "non_canonical"
    nan = bytearray(cmd)
    nan[-48:-40] = struct.pack("<d", math.nan)  # twist.linear.x
    assert reason(decode_command, bytes(nan), enc, "robot") == "non_finite"
    inf = bytearray(cmd)
    inf[-8:] = struct.pack("<d", math.inf)  # twist.angular.z
    assert reason(decode_command, bytes(inf), enc, "robot") == "non_finite"
    other_frame = TS.serialize_cdr(TS.deserialize_cdr(cmd, TWIST_STAMPED), TWIST_STAMPED)
    msg = TS.deserialize_cdr(bytes(other_frame), TWIST_STAMPED)
    msg.header.frame_id = "odom"
    assert reason(decode_command, bytes(TS.serialize_cdr(msg, TWIST_STAMPED)), enc, "robot") == "frame"
    state = encode_state(CarState("car_1", 1.0, 0.0, 0.0, 0.0, 0.0))
    assert reason(decode_state, state, encoding(ODOMETRY), "car_2") == "frame"  # child frame names car_1
    assert reason(decode_state, state, encoding(ODOMETRY), "car_9", frozenset({"car_1"})) == "unknown_car"
    bad_q = TS.deserialize_cdr(state, ODOMETRY)
    bad_q.pose.pose.orientation.w = 2.0
    assert reason(decode_state, bytes(TS.serialize_cdr(bad_q, ODOMETRY)), None, "car_1") == "non_finite"
    bad_cov = TS.deserialize_cdr(state, ODOMETRY)
    bad_cov.twist.covariance = bad_cov.twist.covariance.copy()
    bad_cov.twist.covariance[7] = math.nan
    assert reason(decode_state, bytes(TS.serialize_cdr(bad_cov, ODOMETRY)), None, "car_1") == "non_finite"


def test_car_ids_and_stamps_are_checked():
    assert check_car_id("car_1") == "car_1"
    for bad in ("Car1", "car 1", "a/b", "", "car*"):
        with pytest.raises(ValueError, match="car id"):
            check_car_id(bad)
    with pytest.raises(ValueError, match="stamp"):
        encode_command(VelocityCommand("robot", math.nan, 0.0, 0.0))


def test_an_engage_only_estop_refuses_a_release():
    assert decode_engage(encode_bool(True), None) is True
    with pytest.raises(Rejected, match="engage-only") as e:
        decode_engage(encode_bool(False), None)
    assert e.value.reason == "engage_only"


def test_a_status_round_trips_as_a_ros_diagnostic_status():
    status = NodeStatus(
        "robot_driver", "warn", "no_command", {"stops.no_command": "1", "counters.rejected_cmd_size": "3"}
    )
    payload = encode_status(status)
    assert decode_status(payload, encoding(DIAGNOSTIC_STATUS), "robot_driver") == status
    msg = TS.deserialize_cdr(payload, DIAGNOSTIC_STATUS)  # what ROS 2 tools read
    assert (msg.level, msg.name, msg.hardware_id, msg.message) == (1, "robot_driver", "robot_driver", "no_command")
    assert [(kv.key, kv.value) for kv in msg.values] == list(status.values.items())


def test_a_status_of_another_node_an_unknown_level_or_a_repeated_key_is_rejected():
    ok = NodeStatus("car_0", "ok", "", {"a": "1"})
    assert reason(decode_status, encode_status(ok), None, "car_1") == "name"
    kv = TS.types["diagnostic_msgs/msg/KeyValue"]
    for level, values in ((4, [kv(key="a", value="1")]), (0, [kv(key="a", value="1"), kv(key="a", value="2")])):
        msg = TS.types[DIAGNOSTIC_STATUS](level=level, name="car_0", message="", hardware_id="car_0", values=values)
        assert reason(decode_status, bytes(TS.serialize_cdr(msg, DIAGNOSTIC_STATUS)), None, "car_0") == "decode"
    big = NodeStatus("car_0", "ok", "", {f"k{i}": "x" * 100 for i in range(200)})
    assert reason(decode_status, encode_status(big), None, "car_0") == "size"
    with pytest.raises(ValueError, match="level"):
        encode_status(NodeStatus("car_0", "fine", "", {}))


def test_attention_round_trips_and_must_be_shares_of_one():
    payload = encode_attention([0.5, 0.25, 0.125])
    assert decode_attention(payload, encoding(FLOAT32_ARRAY), 3) == (0.5, 0.25, 0.125)
    msg = TS.deserialize_cdr(payload, FLOAT32_ARRAY)
    assert [(d.label, d.size, d.stride) for d in msg.layout.dim] == [("humans", 3, 3)]
    assert reason(decode_attention, payload, None, 4) == "size"
    assert reason(decode_attention, encode_attention([0.7, 0.6]), None, 2) == "decode"
    assert reason(decode_attention, encode_attention([-0.1, 0.6]), None, 2) == "decode"
    assert reason(decode_attention, encode_attention([math.nan, 0.1]), None, 2) == "non_finite"
