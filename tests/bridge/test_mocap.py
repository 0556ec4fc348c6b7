"""role=mocap: PoseStamped streams with noise, dropouts, out-of-order stamps and jumps become states
whose velocity error is bounded, whose rejections are counted, and that are never older than the limit;
and the node does it on the bus (127.0.0.1)."""

from __future__ import annotations

import json
import math
import threading
import time

import numpy as np
import pytest
import zenoh
from hydra import compose, initialize_config_dir

from sgnav._conf import CONF_DIR
from sgnav.bridge.messages import ODOMETRY, POSE_STAMPED, Pose2D, decode_state, encode_pose, encoding
from sgnav.bridge.mocap import MocapNode, PoseTracker, TrackerConfig
from sgnav.bridge.node import zenoh_config
from sgnav.bridge.sil import free_port, wait_for_port

from .tables import MOCAP_TABLE, append_row

RATE = 100.0  # Hz, a typical NOKOV / OptiTrack / Vicon stream
NOISE = 0.001  # m, marker noise of a calibrated system


def circle_stream(seconds: float, rng: np.random.Generator, speed: float = 1.0, radius: float = 2.0):
    """(t, true position, true velocity, measured pose) of a car on a circle at ``speed`` m/s."""
    for k in range(int(seconds * RATE)):
        t = k / RATE
        a = speed * t / radius
        pos = np.array([radius * math.cos(a), radius * math.sin(a)])
        vel = speed * np.array([-math.sin(a), math.cos(a)])
        meas = pos + rng.normal(0.0, NOISE, 2)
        yield t, pos, vel, Pose2D(t, float(meas[0]), float(meas[1]), a + math.pi / 2)


def test_velocity_error_is_bounded_on_a_noisy_stream():
    tracker, rng = PoseTracker(TrackerConfig()), np.random.default_rng(0)
    errors = []
    for t, _, vel, pose in circle_stream(6.0, rng):
        assert tracker.update(pose, t) is None
        state = tracker.state("robot", t)
        if t >= 1.0:  # after the filter settles
            errors.append(math.hypot(state.vx - vel[0], state.vy - vel[1]))
    errors = np.array(errors)
    rms, worst = float(np.sqrt((errors**2).mean())), float(errors.max())
    append_row(MOCAP_TABLE, {"case": "1 m/s circle, 100 Hz, 1 mm noise", "rms_m_s": rms, "max_m_s": worst})
    # A 4 Hz low-pass lags a turning car by ~40 ms (0.02 m/s here) and passes ~0.06 m/s of noise.
    assert rms < 0.1 and worst < 0.25


def test_dropouts_are_never_published_stale_and_the_velocity_recovers():
    cfg = TrackerConfig(stale_timeout=0.2)
    tracker, rng = PoseTracker(cfg), np.random.default_rng(1)
    ages, errors, hidden = [], [], []
    for t, _, vel, pose in circle_stream(6.0, rng):
        if not (2.0 <= t < 2.6 or 4.0 <= t < 4.1):  # a 0.6 s occlusion and a 0.1 s one
            tracker.update(pose, t)
        for now in (t, t + 0.005):  # the node publishes between poses too
            state = tracker.state("robot", now)
            if state is None:
                assert now - tracker.received > cfg.stale_timeout
                hidden.append(now)
                continue
            ages.append(now - tracker.received)
            if t > 2.9:
                errors.append(math.hypot(state.vx - vel[0], state.vy - vel[1]))
    assert max(ages) <= cfg.stale_timeout  # never older than its limit
    # Hidden: the long occlusion once its last pose is 0.2 s old (2.19 s) until a pose comes (2.6 s); the
    # short occlusion never outlives the limit.
    assert len(hidden) > 70 and 2.19 < min(hidden) and max(hidden) < 2.6
    assert max(errors) < 0.3
    row = {"case": "occlusions of 0.6 s and 0.1 s", "max_age_s": max(ages), "max_error_after_m_s": max(errors)}
    append_row(MOCAP_TABLE, row)


def test_out_of_order_and_jumping_poses_are_rejected_and_counted():
    tracker = PoseTracker(TrackerConfig(max_speed=3.0, reacquire_after=3))
    verdicts = [tracker.update(Pose2D(k * 0.01, 0.01 * k, 0.0, 0.0), k * 0.01) for k in range(10)]
    assert verdicts == [None] * 10
    assert tracker.update(Pose2D(0.05, 0.05, 0.0, 0.0), 0.1) == "out_of_order"  # an older stamp
    assert tracker.update(Pose2D(0.09, 0.09, 0.0, 0.0), 0.1) == "out_of_order"  # a repeated one
    before = tracker.state("robot", 0.1)
    assert tracker.update(Pose2D(0.10, 1.5, 0.0, 0.0), 0.1) == "jump"  # a reflection 1.4 m away
    assert tracker.state("robot", 0.1) == before  # unused
    assert tracker.update(Pose2D(0.11, 0.11, 0.0, 0.0), 0.11) is None  # the stream goes on
    # The car was carried 2 m away: after reacquire_after jumps in a row the new place is taken.
    assert [tracker.update(Pose2D(0.12 + 0.01 * k, 2.1, 0.0, 0.0), 0.12 + 0.01 * k) for k in range(3)] == [
        "jump", "jump", "reacquired",
    ]  # fmt: skip
    state = tracker.state("robot", 0.14)
    assert (state.x, state.vx, state.vy) == (2.1, 0.0, 0.0)


@pytest.mark.realtime
def test_mocap_node_on_the_bus(tmp_path):
    port = free_port()
    with initialize_config_dir(str(CONF_DIR), version_base="1.3"):
        cfg = compose("bridge", [f"zenoh.endpoint=tcp/127.0.0.1:{port}", f"out={tmp_path}", "env.num_humans=1"])
    ground = zenoh.open(zenoh_config(cfg, "router"))
    wait_for_port(port)
    got: list = []
    ground.declare_subscriber(
        "sgnav/robot/state", lambda s: got.append(decode_state(s.payload.to_bytes(), str(s.encoding), "robot"))
    )
    node = MocapNode(cfg)
    thread = threading.Thread(target=node.run, daemon=True)
    thread.start()
    pub = ground.declare_publisher("vrpn_mocap/robot/pose", encoding=zenoh.Encoding(encoding(POSE_STAMPED)))
    bad = ground.declare_publisher("vrpn_mocap/car_0/pose", encoding=zenoh.Encoding(encoding(ODOMETRY)))
    time.sleep(1.0)  # the node's session is up
    start = time.monotonic()
    for k in range(150):  # 1.5 s at 100 Hz, moving +x at 0.8 m/s
        pub.put(encode_pose(Pose2D(100.0 + k / RATE, 0.8 * k / RATE, 1.0, 0.0)))
        bad.put(encode_pose(Pose2D(k / RATE, 0.0, 0.0, 0.0)))
        time.sleep(max(start + (k + 1) / RATE - time.monotonic(), 0.0))
    time.sleep(0.5)  # the car goes stale: nothing more is published for it
    count = len(got)
    time.sleep(0.3)
    node.stop.set()
    thread.join(timeout=10)
    ground.close()
    status = json.loads((tmp_path / "status_mocap.json").read_text())
    assert status["counters"]["rejected_pose_wrong_type"] > 100  # a mistyped stream is never used
    assert status["published"]["robot"] > 20 and status["published"]["car_0"] == 0
    assert len(got) == count, "a stale car's state kept being published"
    late = [s for s in got if s.stamp > 100.5]
    assert late and all(s.vx == pytest.approx(0.8, abs=0.05) and abs(s.vy) < 0.05 for s in late)
    assert got[-1].x == pytest.approx(0.8 * 1.49, abs=0.02) and got[-1].y == 1.0
