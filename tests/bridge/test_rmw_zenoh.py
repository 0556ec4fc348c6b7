"""rmw_zenoh's wire format (sgnav.bridge.rmw_zenoh): type hashes computed from the message definitions
against the ones ROS 2 publishes, data keys, the 33-byte attachment against zenoh's own serializer,
liveliness tokens by hand, and a publisher and a subscriber on 127.0.0.1."""

from __future__ import annotations

import time
from types import SimpleNamespace

import pytest
import zenoh
import zenoh.ext
from hydra import compose, initialize_config_dir

from sgnav._conf import CONF_DIR
from sgnav.bridge.driver import Ros2Output
from sgnav.bridge.messages import TWIST, Pose2D, Rejected, decode_twist, encode_pose
from sgnav.bridge.mocap import MocapNode
from sgnav.bridge.node import zenoh_config
from sgnav.bridge.rmw_zenoh import (
    ATTACHMENT_SIZE,
    Attachment,
    data_key,
    declare_subscriber_tokens,
    decode_attachment,
    entity_token,
    node_token,
    qos_keyexpr,
    type_description,
    type_hash,
)
from sgnav.bridge.sil import free_port, wait_for_port

PUBLISHED = {  # REP 2011 hashes as ROS 2 Jazzy publishes them (fleet_security.md)
    "geometry_msgs/msg/Twist": "RIHS01_9c45bf16fe0983d80e3cfe750d6835843d265a9a6c46bd2e609fcddde6fb8d2a",
    "geometry_msgs/msg/TwistStamped": "RIHS01_5f0fcd4f81d5d06ad9b4c4c63e3ea51b82d6ae4d0558f1d475229b1121db6f64",
    "nav_msgs/msg/Odometry": "RIHS01_3cc97dc7fb7502f8714462c526d369e35b603cfc34d946e3f2eda2766dfec6e0",
    "std_msgs/msg/Bool": "RIHS01_feb91e995ff9ebd09c0cb3d2aed18b11077585839fb5db80193b62d74528f6c9",
}
PLAIN = {"capacity": 0, "string_capacity": 0, "nested_type_name": ""}


@pytest.mark.parametrize("ros_type", sorted(PUBLISHED))
def test_type_hashes_are_the_published_ones(ros_type):
    assert type_hash(ros_type) == PUBLISHED[ros_type]


def test_type_descriptions_by_hand():
    bool_field = {"name": "data", "type": {"type_id": 15, **PLAIN}}
    assert type_description("std_msgs/msg/Bool") == {
        "type_description": {"type_name": "std_msgs/msg/Bool", "fields": [bool_field]},
        "referenced_type_descriptions": [],
    }
    refs = type_description("nav_msgs/msg/Odometry")["referenced_type_descriptions"]
    names = [t["type_name"] for t in refs]
    assert names == sorted(names) and "std_msgs/msg/Header" in names and "builtin_interfaces/msg/Time" in names
    pose = next(t for t in refs if t["type_name"] == "geometry_msgs/msg/PoseWithCovariance")
    # double[36]: a float64 (11) as a fixed array (+48) of capacity 36
    assert pose["fields"][1] == {"name": "covariance", "type": {**PLAIN, "type_id": 11 + 48, "capacity": 36}}
    header = next(t for t in refs if t["type_name"] == "std_msgs/msg/Header")
    assert [f["type"]["type_id"] for f in header["fields"]] == [1, 17]  # a nested Time, a string


def test_data_keys():
    key = data_key(0, "/car1/cmd_vel", "geometry_msgs/msg/Twist")
    assert key == "0/car1/cmd_vel/geometry_msgs::msg::dds_::Twist_/" + PUBLISHED["geometry_msgs/msg/Twist"]
    assert data_key(7, "robot/odom/", "nav_msgs/msg/Odometry").startswith(
        "7/robot/odom/nav_msgs::msg::dds_::Odometry_/"
    )
    with pytest.raises(ValueError, match="domain"):
        data_key(233, "/a", "std_msgs/msg/Bool")
    with pytest.raises(ValueError, match="topic"):
        data_key(0, "/", "std_msgs/msg/Bool")


def test_the_attachment_is_what_zenohs_serializer_writes():
    gid, stamp = bytes(range(16)), 1_700_000_000_123_456_789
    raw = Attachment(5, stamp, gid).encode()
    assert len(raw) == ATTACHMENT_SIZE == 33
    assert raw[:8] == (5).to_bytes(8, "little") and raw[8:16] == stamp.to_bytes(8, "little")
    assert raw[16] == 0x10 and raw[17:] == gid
    theirs = zenoh.ext.z_serialize((zenoh.ext.Int64(5), zenoh.ext.Int64(stamp), gid))
    assert raw == theirs.to_bytes()
    assert decode_attachment(raw) == Attachment(5, stamp, gid)


@pytest.mark.parametrize(
    "raw, why",
    [
        (None, "no attachment"),
        (b"\x01" * 32, "32 octets"),
        (Attachment(1, 0, bytes(16)).encode()[:16] + b"\x0f" + bytes(16), "GID length 15"),
        (Attachment(0, 5, bytes(16)).encode(), "sequence number 0"),
        (Attachment(1, -1, bytes(16)).encode(), "timestamp -1"),
    ],
)
def test_malformed_attachments_are_rejected(raw, why):
    with pytest.raises(Rejected, match=why) as e:
        decode_attachment(raw)
    assert e.value.reason == "attachment"


def test_liveliness_tokens_by_hand():
    zid = "aac3178e146ba6f1fc6e6a4085e77f21"
    assert node_token(0, zid, 0, "", "sgnav_bridge_car_0") == f"@ros2_lv/0/{zid}/0/0/NN/%/%/sgnav_bridge_car_0"
    assert qos_keyexpr() == "::,:,:,:,,"  # every field the default
    assert qos_keyexpr(reliability=2, depth=5) == "2::,5:,:,:,,"
    token = entity_token(0, zid, 0, 1, "MP", "/fleet", "drv", "/car_0/cmd_vel", "geometry_msgs/msg/Twist")
    assert token == (
        f"@ros2_lv/0/{zid}/0/1/MP/%/%fleet/drv/%car_0%cmd_vel/geometry_msgs::msg::dds_::Twist_/"
        f"{PUBLISHED['geometry_msgs/msg/Twist']}/::,:,:,:,,"
    )
    with pytest.raises(ValueError, match="entity kind"):
        entity_token(0, zid, 0, 1, "NN", "", "n", "/t", "std_msgs/msg/Bool")


def bridge_config(port: int, *extra: str):
    with initialize_config_dir(str(CONF_DIR), version_base="1.3"):
        return compose("bridge", [f"zenoh.endpoint=tcp/127.0.0.1:{port}", "ros2.transport=rmw_zenoh", *extra])


def test_a_car_command_reaches_a_ros2_node_as_rmw_zenoh_sends_it():
    port = free_port()
    cfg = bridge_config(port)
    got, tokens = [], []
    with zenoh.open(zenoh_config(cfg, "router")):
        wait_for_port(port)
        with zenoh.open(zenoh_config(cfg, "client")) as ros, zenoh.open(zenoh_config(cfg, "client")) as car:
            key = data_key(0, "/car_0/cmd_vel", TWIST)
            ros.declare_subscriber(key, lambda s: got.append((s.payload.to_bytes(), s.attachment.to_bytes())))
            out = Ros2Output(car, "car_0", "car_0/cmd_vel", "twist", cfg.ros2)
            deadline = time.monotonic() + 5
            while not got and time.monotonic() < deadline:
                out.send(0.5, 0.0, 0.0)
                time.sleep(0.05)
            tokens = [str(r.ok.key_expr) for r in ros.liveliness().get("@ros2_lv/0/**", timeout=2) if r.ok]
            out.close()
    assert got, "no sample on rmw_zenoh's key"
    payload, raw = got[0]
    assert decode_twist(payload, None) == (0.5, 0.0)
    first = decode_attachment(raw)
    assert first.sequence >= 1 and abs(first.timestamp - time.time_ns()) < 30e9
    assert [decode_attachment(a).sequence for _, a in got] == list(range(first.sequence, first.sequence + len(got)))
    assert any(t.endswith("/NN/%/%/sgnav_bridge_car_0") for t in tokens)
    assert any("/MP/%/%/sgnav_bridge_car_0/%car_0%cmd_vel/geometry_msgs::msg::dds_::Twist_/" in t for t in tokens)


def test_the_mocap_takes_rmw_zenoh_poses_and_counts_malformed_attachments():
    node = MocapNode(bridge_config(free_port(), "env.num_humans=1"))
    pose = encode_pose(Pose2D(1.0, 0.5, 0.5, 0.0))

    def sample(attachment: bytes | None) -> SimpleNamespace:
        att = None if attachment is None else SimpleNamespace(to_bytes=lambda: attachment)
        enc = "application/cdr;geometry_msgs/msg/PoseStamped"
        return SimpleNamespace(payload=SimpleNamespace(to_bytes=lambda: pose), encoding=enc, attachment=att)

    node.on_pose("robot", sample(Attachment(1, 10, bytes(16)).encode()))
    node.on_pose("robot", sample(None))
    node.on_pose("robot", sample(b"\x00" * 5))
    assert node.counters["poses"] == 1 and node.counters["rejected_pose_attachment"] == 2


def test_a_subscribing_node_announces_its_subscriptions():
    port = free_port()
    cfg = bridge_config(port)
    with zenoh.open(zenoh_config(cfg, "router")):
        wait_for_port(port)
        with zenoh.open(zenoh_config(cfg, "client")) as ros, zenoh.open(zenoh_config(cfg, "client")) as mocap:
            topics = ["/vrpn_mocap/robot/pose", "/vrpn_mocap/car_0/pose"]
            tokens = declare_subscriber_tokens(mocap, 0, topics, "geometry_msgs/msg/PoseStamped", "sgnav_bridge_mocap")
            time.sleep(0.2)
            seen = sorted(str(r.ok.key_expr) for r in ros.liveliness().get("@ros2_lv/0/**", timeout=2) if r.ok)
            for token in tokens:
                token.undeclare()
    zid = str(mocap.zid())
    assert seen == sorted(
        [
            node_token(0, zid, 0, "", "sgnav_bridge_mocap"),
            *(
                entity_token(0, zid, 0, i + 1, "MS", "", "sgnav_bridge_mocap", t, "geometry_msgs/msg/PoseStamped")
                for i, t in enumerate(topics)
            ),
        ]
    )
