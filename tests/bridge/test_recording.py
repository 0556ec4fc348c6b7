"""Fleet recordings as ROS 2 bags in MCAP (sgnav.bridge.recording): written, read back with the mcap
packages and with rosbags, and drawn as an episode."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from rosbags.highlevel import AnyReader
from rosbags.typesys import Stores, get_typestore

from sgnav.bridge.messages import (
    BOOL,
    DIAGNOSTIC_STATUS,
    FLOAT32_ARRAY,
    ODOMETRY,
    TWIST_STAMPED,
    CarState,
    NodeStatus,
    VelocityCommand,
    encode_attention,
    encode_bool,
    encode_command,
    encode_state,
    encode_status,
)
from sgnav.bridge.recording import BagWriter, read_trajectories, recording_trace
from sgnav.report import main
from sgnav.sim.rewards import Outcome

EPISODE = {"policy": "sg_hdrl", "seed": 1000, "time_step": 0.25, "robot_radius": 0.3, "human_radius": 0.3}


def write_episode(folder: Path, *, collide: bool = False, states: int = 161, obstacles: str | None = None) -> None:
    """The robot drives from (0, -4) to the goal (0, 4) at 1 m/s, states at 20 Hz; a human stands at
    (2, 0) (or, with ``collide``, at (0, 0), in its way); ``obstacles``: the scene's, as the recorder
    writes them (JSON), or none recorded (recordings made before they were)."""
    extra = {} if obstacles is None else {"obstacles": obstacles}
    bag = BagWriter(folder, EPISODE | {"goal_x": 0.0, "goal_y": 4.0} | extra)
    for k in range(states):
        t = k * 0.05
        yaw = math.pi / 2  # heading +y: the body-frame twist is (1, 0)
        robot = CarState("robot", t, 0.0, -4.0 + t, 0.0, 1.0, yaw)
        human = CarState("car_0", t, 0.0 if collide else 2.0, 0.0, 0.0, 0.0)
        for state in (robot, human):
            bag.write(f"sgnav/{state.car_id}/state", ODOMETRY, encode_state(state), 10**18 + round(t * 1e9))
        bag.write(
            "sgnav/robot/cmd_vel", TWIST_STAMPED, encode_command(VelocityCommand("robot", t, 0.0, 1.0)), 10**18 + k
        )
    bag.write("sgnav/estop", BOOL, encode_bool(True), 10**18 + 9 * 10**9)
    status = NodeStatus("robot", "error", "estop", {"stops.estop": "1"})
    bag.write("sgnav/robot/status", DIAGNOSTIC_STATUS, encode_status(status), 10**18 + 9 * 10**9 + 1)
    bag.write("sgnav/robot/attention", FLOAT32_ARRAY, encode_attention([0.25]), 10**18 + 9 * 10**9 + 2)
    bag.close()


def test_the_recording_reads_back_with_mcap_ros2_and_rosbags(tmp_path):
    write_episode(tmp_path)
    with (tmp_path / "recording_0.mcap").open("rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        summary = reader.get_summary()
        schemas = {s.name: s.encoding for s in summary.schemas.values()}
        types = (ODOMETRY, TWIST_STAMPED, BOOL, DIAGNOSTIC_STATUS, FLOAT32_ARRAY)
        assert schemas == dict.fromkeys(types, "ros2msg")
        assert {c.topic: c.message_encoding for c in summary.channels.values()} == {
            "/sgnav/robot/state": "cdr",
            "/sgnav/car_0/state": "cdr",
            "/sgnav/robot/cmd_vel": "cdr",
            "/sgnav/estop": "cdr",
            "/sgnav/robot/status": "cdr",
            "/sgnav/robot/attention": "cdr",
        }
        decoded = {c.topic: m for _, c, _, m in reader.iter_decoded_messages()}  # the last of each topic
        cmd = decoded["/sgnav/robot/cmd_vel"]
        assert (cmd.twist.linear.x, cmd.twist.linear.y, cmd.header.frame_id) == (0.0, 1.0, "map")
        status = decoded["/sgnav/robot/status"]
        assert (status.level, status.message, status.values[0].key) == (2, "estop", "stops.estop")
        assert list(decoded["/sgnav/robot/attention"].data) == [0.25]
    with AnyReader([tmp_path], default_typestore=get_typestore(Stores.ROS2_HUMBLE)) as bag:
        counts = {c.topic: c.msgcount for c in bag.connections}
        assert counts == {
            "/sgnav/robot/state": 161,
            "/sgnav/car_0/state": 161,
            "/sgnav/robot/cmd_vel": 161,
            "/sgnav/estop": 1,
            "/sgnav/robot/status": 1,
            "/sgnav/robot/attention": 1,
        }
        conn = next(c for c in bag.connections if c.topic == "/sgnav/robot/state")
        last = [bag.deserialize(raw, conn.msgtype) for _, _, raw in bag.messages(connections=[conn])][-1]
        assert last.pose.pose.position.y == pytest.approx(4.0) and last.child_frame_id == "robot/base_link"
    robot = read_trajectories(tmp_path)["robot"]
    # stamp, x, y and the world-frame velocity (the body twist (1, 0) turned by the yaw pi/2)
    np.testing.assert_allclose(robot[-1], [8.0, 0.0, 4.0, 0.0, 1.0], atol=1e-9)


def test_a_recording_is_an_episode_judged_by_crowdnavs_rules(tmp_path):
    write_episode(tmp_path / "ok")
    trace = recording_trace(tmp_path / "ok")
    assert trace.outcome == Outcome.SUCCESS and trace.time_step == 0.25
    # within its radius of the goal at 7.7 s (the states come every 0.05 s): the trace ends at step 31, 7.75 s
    assert trace.robot_pos.shape == (32, 2) and trace.human_pos.shape == (32, 1, 2)
    np.testing.assert_allclose(trace.robot_pos[4], [0.0, -3.0], atol=1e-9)
    # The world ends the episode at its arrival, 7.7 s, between two steps: success all the same.
    write_episode(tmp_path / "arrived", states=155)
    arrived = recording_trace(tmp_path / "arrived")
    assert arrived.outcome == Outcome.SUCCESS and arrived.steps == 31
    write_episode(tmp_path / "hit", collide=True)
    hit = recording_trace(tmp_path / "hit")
    # the robot's disc first overlaps the human's (less than 0.6 m between centres) at 3.4 s: step 14 ends it
    assert hit.outcome == Outcome.COLLISION and hit.steps == 14
    # A wall across its way at y = 1 m: the robot's disc (0.3 m) first touches it after 4.7 s, step 19.
    write_episode(tmp_path / "wall", obstacles="[[[-2.0, 1.0], [2.0, 1.0]]]")
    wall = recording_trace(tmp_path / "wall")
    assert wall.outcome == Outcome.COLLISION and wall.steps == 19 and wall.obstacles == (((-2.0, 1.0), (2.0, 1.0)),)


def test_report_draws_a_recording(tmp_path):
    write_episode(tmp_path / "bag")
    main(["recording", str(tmp_path / "bag"), "--out", str(tmp_path / "fig.png")])
    assert (tmp_path / "fig.png").stat().st_size > 5_000


def test_a_key_keeps_its_type(tmp_path):
    bag = BagWriter(tmp_path)
    bag.write("sgnav/estop", BOOL, encode_bool(True), 1)
    with pytest.raises(ValueError, match="carries std_msgs/msg/Bool"):
        bag.write("sgnav/estop", ODOMETRY, encode_state(CarState("robot", 0, 0, 0, 0, 0)), 2)
    bag.close()
    with pytest.raises(ValueError, match="no sgnav metadata"):
        recording_trace(tmp_path)
