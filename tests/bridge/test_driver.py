"""role=driver against a MAVLink peer built on pymavlink that records every setpoint it receives, on
127.0.0.1: the fault table's faults reach the autopilot as zero setpoints within the same bounds, and the
setpoint stream keeps its rate while the machine is loaded. Times are the test's monotonic clock."""

from __future__ import annotations

import math
import os
import socket
import subprocess
import sys
import threading
import time

import numpy as np
import pytest
import zenoh
from hydra import compose, initialize_config_dir
from pymavlink import mavutil

from sgnav._conf import CONF_DIR
from sgnav.bridge.driver import DriverNode
from sgnav.bridge.mavlink import VELOCITY_ONLY, Autopilot, from_setpoint, to_setpoint
from sgnav.bridge.messages import (
    BOOL,
    ODOMETRY,
    TWIST_STAMPED,
    CarState,
    VelocityCommand,
    decode_twist,
    encode_bool,
    encode_command,
    encode_state,
    encoding,
)
from sgnav.bridge.node import control_publisher, zenoh_config
from sgnav.bridge.sil import Fleet, collect, free_port, wait_for_port

from .proxy import Proxy
from .tables import report_fault

RATE = 20.0
PERIOD = 1.0 / RATE
MARGIN = 0.1  # delivery and scheduling on a loaded 2-core box
SPEED = 0.5
CAR = "robot (driver, MAVLink)"  # the fault table's car column


def test_setpoint_frames():
    # map is east-north-up; LOCAL_NED is north-east-down; base_link is forward-left, BODY_NED forward-right.
    assert to_setpoint(1.0, 2.0, 0.7, "local_ned") == (2.0, 1.0)
    fwd, right = to_setpoint(0.0, 1.0, math.pi / 2, "body_ned")  # heading north, moving north
    assert (fwd, right) == pytest.approx((1.0, 0.0))
    fwd, right = to_setpoint(1.0, 0.0, math.pi / 2, "body_ned")  # heading north, moving east: to its right
    assert (fwd, right) == pytest.approx((0.0, 1.0))
    for frame, mav in (("local_ned", 1), ("body_ned", 8)):
        assert from_setpoint(*to_setpoint(0.3, -0.4, 1.1, frame), 1.1, mav) == pytest.approx((0.3, -0.4))
    assert VELOCITY_ONLY == 0x0DC7


class Feeder:
    """The ground station and the car's inputs: the Zenoh router the driver connects to (in this process,
    so the only heartbeat is ours), the heartbeat (10 Hz), own state (20 Hz) and commands (4 Hz), each of
    which a test can stop; ``garbage`` sends undecodable commands instead of valid ones."""

    def __init__(self, cfg, yaw: float = 0.0) -> None:
        self.session = zenoh.open(zenoh_config(cfg, "router"))
        self.yaw = yaw
        self.on = {"heartbeat": True, "state": True, "cmd": True}
        self.garbage = False
        self.last_cmd = 0.0
        self.stop = threading.Event()
        s = self.session
        self.pubs = {
            "heartbeat": control_publisher(s, "sgnav/heartbeat", BOOL),
            "state": s.declare_publisher("sgnav/robot/state", encoding=zenoh.Encoding(encoding(ODOMETRY))),
            "cmd": control_publisher(s, "sgnav/robot/cmd_vel", TWIST_STAMPED),
            "estop": control_publisher(s, "sgnav/estop", BOOL),
        }
        self.thread = threading.Thread(target=self._run, daemon=True)
        self.thread.start()

    def _run(self) -> None:
        k, start = 0, time.monotonic()
        while not self.stop.wait(max(start + k * 0.05 - time.monotonic(), 0.0)):
            t = time.monotonic() - start
            if self.on["state"]:
                self.pubs["state"].put(encode_state(CarState("robot", t, 0.0, 0.0, 0.0, 0.0, self.yaw)))
            if k % 2 == 0 and self.on["heartbeat"]:
                self.pubs["heartbeat"].put(encode_bool(True))
            if k % 5 == 0 and self.on["cmd"]:
                payload = b"garbage" if self.garbage else encode_command(VelocityCommand("robot", t, SPEED, 0.0))
                self.pubs["cmd"].put(payload)
                if not self.garbage:
                    self.last_cmd = time.monotonic()
            k += 1

    def close(self) -> None:
        self.stop.set()
        self.thread.join()
        self.session.close()


def moving(ap: Autopilot, since: float) -> np.ndarray:
    """(t, speed) of the setpoints received since ``since``."""
    with ap.lock:
        rows = [(s.t, math.hypot(s.vx, s.vy)) for s in ap.setpoints if s.t >= since]
    return np.array(rows).reshape(-1, 2)


def time_to_zero(ap: Autopilot, t_fault: float, until: float) -> float:
    """s from ``t_fault`` until the setpoints are zero and stay zero (checked up to ``until``)."""
    rows = moving(ap, t_fault)
    rows = rows[rows[:, 0] <= until]
    assert len(rows) and rows[-1, 1] == 0.0, "the setpoints never went to zero"
    nonzero = np.nonzero(rows[:, 1] > 0)[0]
    return 0.0 if not nonzero.size else float(rows[nonzero[-1] + 1, 0] - t_fault)


def wait_moving(ap: Autopilot, timeout: float = 60.0) -> None:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        rows = moving(ap, time.monotonic() - 0.2)
        if len(rows) and rows[-1, 1] == pytest.approx(SPEED):
            return
        time.sleep(0.05)
    raise AssertionError("the driver never streamed the commanded velocity")


@pytest.fixture
def driver(tmp_path):
    """The driver connected to the test's router through a proxy (for link faults), its MAVLink to a
    recording autopilot."""
    port, via, mav = free_port(), free_port(), free_port(socket.SOCK_DGRAM)
    overrides = [f"out={tmp_path}", f"zenoh.endpoint=tcp/127.0.0.1:{port}", f"driver.rate_hz={RATE}"]
    with initialize_config_dir(str(CONF_DIR), version_base="1.3"):
        cfg = compose("bridge", overrides)
    ap = Autopilot(f"udpin:127.0.0.1:{mav}", timeout=0.5)
    feeder = Feeder(cfg)
    wait_for_port(port)
    proxy = Proxy(via, port)
    procs = Fleet(tmp_path, overrides)
    procs.start(
        "driver", "role=driver", "car_id=robot", f"driver.mavlink.url=udpout:127.0.0.1:{mav}",
        f"zenoh.endpoint=tcp/127.0.0.1:{via}",
    )  # fmt: skip
    yield ap, feeder, procs, proxy
    feeder.close()
    procs.stop()
    proxy.close()
    ap.close()


@pytest.mark.realtime
def test_every_fault_gives_zero_setpoints_at_the_autopilot(driver, tmp_path):
    ap, feeder, procs, proxy = driver
    wait_moving(ap)
    rows = []

    def fault(name: str, off: str | None, bound: float, settle: float = 1.2) -> None:
        t_fault = feeder.last_cmd if off == "cmd" else time.monotonic()
        if off is not None:
            feeder.on[off] = False
        time.sleep(settle)
        to_zero = time_to_zero(ap, t_fault, time.monotonic())
        rows.append((name, to_zero, bound))
        if off is not None:
            feeder.on[off] = True
        wait_moving(ap)

    fault("commander silent (cmd_vel stops)", "cmd", 0.6 + PERIOD + MARGIN)
    fault("own state stream frozen", "state", 0.3 + 0.05 + PERIOD + MARGIN)
    fault("ground-station heartbeat lost", "heartbeat", 0.5 + 0.1 + PERIOD + MARGIN)
    t_stall = time.monotonic()
    proxy.mode = "stall"  # the driver's link holds every byte: no command, heartbeat or state gets through
    time.sleep(1.2)
    rows.append(("driver's link stalled", time_to_zero(ap, t_stall, time.monotonic()), 0.6 + PERIOD + MARGIN))
    proxy.mode = "forward"
    wait_moving(ap)
    # The commands sent while the link stalled arrive together when it resumes, up to a command period
    # late: the next fault is measured from a command sent on the working link, not one the stall held.
    t_forward = time.monotonic()
    while feeder.last_cmd <= t_forward:
        time.sleep(0.01)
    time.sleep(0.1)
    # The flag first, then the time of the last valid command actually sent: read before the flag, it
    # missed a valid command the feeder sent in between and measured from too early.
    feeder.garbage = True
    time.sleep(0.2)
    t_garbage = feeder.last_cmd
    time.sleep(1.3)
    rows.append(("garbage cmd_vel only", time_to_zero(ap, t_garbage, time.monotonic()), 0.6 + PERIOD + MARGIN))
    feeder.garbage = False
    wait_moving(ap)
    t_stop = time.monotonic()
    feeder.pubs["estop"].put(encode_bool(True))
    time.sleep(1.0)
    held = moving(ap, t_stop + 0.2)
    rows.append(("fleet e-stop", time_to_zero(ap, t_stop, time.monotonic()), PERIOD + MARGIN))
    assert len(held) > 10 and not held[:, 1].any(), "the car moved while the e-stop was engaged"
    feeder.pubs["estop"].put(encode_bool(False))  # refused: a non-zero command is in force
    time.sleep(0.3)
    assert not moving(ap, t_stop + 0.2)[:, 1].any(), "a refused release moved the car"
    feeder.on["cmd"] = False  # the commander stops; once its command is stale the release is accepted
    time.sleep(0.7)
    feeder.pubs["estop"].put(encode_bool(False))
    time.sleep(0.2)
    feeder.on["cmd"] = True
    wait_moving(ap, timeout=5.0)
    t_cut = time.monotonic()
    proxy.mode = "reset"  # the driver's link is cut for good; its MAVLink stream goes on, with zeros
    time.sleep(1.2)
    rows.append(("driver's link cut", time_to_zero(ap, t_cut, time.monotonic()), 0.6 + PERIOD + MARGIN))

    feeder.close()
    procs.stop()
    status = collect(tmp_path)["robot_driver"]
    for name, to_zero, bound in rows:
        report_fault(name, CAR, to_zero, status["stops"], bound)
        assert to_zero <= bound, f"{name}: zero after {to_zero:.3f} s, bound {bound:.3f} s"
    assert {"no_command", "own_state_stale", "heartbeat", "estop"} <= set(status["stops"])
    assert status["counters"]["rejected_cmd_encapsulation"] > 0
    assert status["counters"]["estop_engaged"] == 1 and status["counters"]["estop_released"] == 1
    assert status["counters"]["estop_release_refused"] == 1
    with ap.lock:
        received = list(ap.setpoints)
    assert all(s.type_mask == VELOCITY_ONLY and s.frame == mavutil.mavlink.MAV_FRAME_LOCAL_NED for s in received)
    assert ap.heartbeats >= 1
    # The car was commanded east (map x): north-east-down setpoints carry it as vy.
    assert max(s.vy for s in received) == pytest.approx(SPEED) and max(abs(s.vx) for s in received) == 0.0


@pytest.mark.realtime
def test_the_setpoint_stream_keeps_its_rate_under_load(driver):
    ap, feeder, _, _ = driver
    wait_moving(ap)
    burners = [subprocess.Popen([sys.executable, "-c", "while True: pass"]) for _ in range(os.cpu_count() or 2)]
    try:
        start = time.monotonic()
        time.sleep(3.0)
        end = time.monotonic()
    finally:
        for b in burners:
            b.kill()
            b.wait()
    t = moving(ap, start)[:, 0]
    t = t[t <= end]
    gaps = np.diff(t)
    stream = {"rate_hz": len(t) / (end - start), "max_gap_s": float(gaps.max())}
    report_fault("setpoint stream under full CPU load", CAR, None, stream)
    assert len(t) >= 0.9 * RATE * (end - start), f"{len(t)} setpoints in {end - start:.2f} s"
    assert gaps.max() <= 0.1, f"a {gaps.max():.3f} s gap: below the 10 Hz the autopilot's failsafe expects"


@pytest.mark.realtime
def test_ros2_output_republishes_the_safe_command_in_base_link(tmp_path):
    port = free_port()
    overrides = [f"out={tmp_path}", f"zenoh.endpoint=tcp/127.0.0.1:{port}"]
    with initialize_config_dir(str(CONF_DIR), version_base="1.3"):
        cfg = compose("bridge", overrides)
    feeder = Feeder(cfg, yaw=math.pi / 2)  # the car faces north (map +y)
    wait_for_port(port)
    got: list[tuple[float, float]] = []
    feeder.session.declare_subscriber(
        "robot/cmd_vel", lambda s: got.append(decode_twist(s.payload.to_bytes(), str(s.encoding)))
    )
    procs = Fleet(tmp_path, overrides)
    procs.start("driver", "role=driver", "car_id=robot", "driver.output=ros2")
    try:
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline and not (got and got[-1][1] == pytest.approx(-SPEED)):
            time.sleep(0.05)
    finally:
        feeder.close()
        procs.stop()
    # Commanded east (map +x) while facing north: in base_link (x forward, y left) that is to its right.
    assert got and got[-1] == pytest.approx((0.0, -SPEED), abs=1e-9)
    assert all(math.hypot(*v) <= SPEED + 1e-9 for v in got)


class SendTimes:
    """An output that records (clock time, vx, vy) of every setpoint the driver sends."""

    def __init__(self, clock) -> None:
        self.clock, self.sent = clock, []

    def send(self, vx: float, vy: float, yaw: float) -> None:
        self.sent.append((self.clock.now(), vx, vy))

    def close(self) -> None:
        pass


@pytest.mark.realtime
def test_the_driver_sends_a_stop_at_its_deadline_not_at_the_next_period(tmp_path):
    # 10 Hz setpoints and an own state that goes stale half-way between two of them: a loop that only
    # looks on its period would stop 50 ms late; the deadline-driven one stops when the state is stale.
    with initialize_config_dir(str(CONF_DIR), version_base="1.3"):
        cfg = compose("bridge", [f"out={tmp_path}", "role=driver", "car_id=robot", "driver.rate_hz=10"])
    node = DriverNode(cfg, "robot")
    node.output = SendTimes(node.clock)
    inputs, feed_state = threading.Event(), [True]

    def feed() -> None:  # heartbeat, command and (until the test stops it) own state at 50 Hz
        while not inputs.wait(0.02):
            with node.lock:
                now = node.clock.now()
                node.safety.on_heartbeat(now)
                node.safety.on_command(SPEED, 0.0, now)
                if feed_state[0]:
                    node.safety.on_own_state(now)

    threads = [threading.Thread(target=f, daemon=True) for f in (feed, node.loop)]
    for t in threads:
        t.start()
    try:
        time.sleep(0.5)
        tick = node.output.sent[-1][0]
        half_way = tick + 0.05 + 0.1 * math.ceil((node.clock.now() + 0.02 - tick - 0.05) / 0.1)
        time.sleep(max(half_way - node.clock.now(), 0.0))
        with node.lock:
            feed_state[0] = False
            last_state = node.clock.now()
            node.safety.on_own_state(last_state)
        time.sleep(0.8)
    finally:
        inputs.set()
        node.stop.set()
        for t in threads:
            t.join(timeout=5)
    sent = [(t, math.hypot(vx, vy)) for t, vx, vy in node.output.sent if t >= last_state]
    assert sent[0][1] == pytest.approx(SPEED), "the car was not moving when its state went stale"
    first_zero = next(t for t, v in sent if v == 0.0)
    assert all(v == 0.0 for t, v in sent if t >= first_zero)
    deadline = last_state + float(cfg.safety.state_timeout)
    assert deadline <= first_zero <= deadline + 0.02, f"zero {first_zero - deadline:+.3f} s after its deadline"
