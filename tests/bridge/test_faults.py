"""Fault tests on loopback: each ends with the affected car commanded to zero, counters saying why,
and no process crashed or hung. Times are world (motion-capture) seconds."""

from __future__ import annotations

import json
import math
import struct
import threading
import time
from pathlib import Path

import numpy as np
import pytest
import zenoh
from hydra import compose, initialize_config_dir

from sgnav._conf import CONF_DIR
from sgnav.bridge.messages import (
    BOOL,
    ODOMETRY,
    TWIST_STAMPED,
    CarState,
    VelocityCommand,
    decode_state,
    encode_bool,
    encode_command,
    encode_state,
    encoding,
)
from sgnav.bridge.node import control_publisher, zenoh_config
from sgnav.bridge.sil import collect, free_port, start_fleet

from .proxy import Proxy
from .tables import report_fault

# Every test here runs a fleet against wall-clock deadlines: make test runs them alone (see the Makefile).
pytestmark = pytest.mark.realtime

ROOT = Path(__file__).resolve().parents[2]
CHECKPOINT = ROOT / "experiments" / "checkpoints" / "sg_hdrl_circle5.pt"
# The watchdog has the car at zero 0.6 s after its last command; plus delivery on a loaded 2-core box
# (the command before the fault left up to one state period, 0.05 s, earlier).
WATCHDOG_TO_ZERO = 0.6 + 0.1


class Probe:
    """A test's own Zenoh client: the latest state stamp of every car, and a way to publish."""

    def __init__(self, cfg) -> None:
        self.session = zenoh.open(zenoh_config(cfg, "client"))
        self.stamps: dict[str, float] = {}
        self.lock = threading.Lock()
        self.session.declare_subscriber("sgnav/*/state", self._on_state)

    def _on_state(self, sample) -> None:
        car = str(sample.key_expr).split("/")[1]
        try:
            stamp = decode_state(sample.payload.to_bytes(), str(sample.encoding), car).stamp
        except ValueError:
            return
        with self.lock:
            self.stamps[car] = max(stamp, self.stamps.get(car, 0.0))

    def world_time(self) -> float:
        with self.lock:
            return max(self.stamps.values(), default=-1.0)

    def wait_until(self, t: float, timeout: float = 60.0) -> float:
        deadline = time.monotonic() + timeout
        while self.world_time() < t:
            if time.monotonic() > deadline:
                raise TimeoutError(f"world time did not reach {t} s (at {self.world_time()})")
            time.sleep(0.01)
        return self.world_time()

    def close(self) -> None:
        if not self.session.is_closed():
            self.session.close()


@pytest.fixture
def fleet_run(tmp_path):
    """Start a fleet (``start(overrides, per_node, skip)``); stop everything at teardown, checked."""
    runs = []

    def start(overrides=(), per_node=None, skip=()):
        # Three ORCA cars keep the process count (and the test time) down; faults do not depend on it.
        overrides = [
            f"checkpoint={CHECKPOINT}",
            f"out={tmp_path}",
            "sil.recorder=false",
            "env.num_humans=3",
            *overrides,
        ]
        with initialize_config_dir(str(CONF_DIR), version_base="1.3"):
            cfg = compose("bridge", overrides)
        procs, endpoint = start_fleet(cfg, overrides, per_node, skip)
        runs.append(procs)  # stopped at teardown whatever happens next
        cfg.zenoh.endpoint = endpoint
        probe = Probe(cfg)
        probes.append(probe)
        return cfg, procs, probe

    runs, probes = [], []
    yield start
    for probe in probes:
        probe.close()
    for procs in runs:
        procs.stop()


def finish(procs, probe, out: Path) -> dict:
    """Stop the fleet (cars first, world, router); every process must exit cleanly by itself."""
    probe.close()
    codes = procs.stop_in_order()
    status = collect(out)
    status["exit_codes"] = codes
    return status


def time_to_zero(world: dict, car: str, t_fault: float) -> float:
    """World seconds from ``t_fault`` until the car's driver output is zero and stays zero."""
    t = np.asarray(world["trajectory"]["t"])
    cmd = np.asarray(world["trajectory"]["cmd"])[:, world["cars"].index(car)]
    moving = np.linalg.norm(cmd, axis=-1) > 0
    after = t >= t_fault
    last_moving = np.nonzero(moving & after)[0]
    end = t[last_moving[-1] + 1] if last_moving.size else t_fault
    assert t[-1] > end, f"{car} never stopped after {t_fault} s"
    return float(end - t_fault)


def test_killed_orca_car_is_stopped_by_the_watchdog(fleet_run, tmp_path):
    cfg, procs, probe = fleet_run()
    t_kill = probe.wait_until(2.0)
    procs.procs["car_0"].kill()
    probe.wait_until(t_kill + 2.0)
    status = finish(procs, probe, tmp_path)
    world = status["world"]
    to_zero = time_to_zero(world, "car_0", t_kill)
    report_fault(
        "ORCA car killed (SIGKILL)",
        "car_0",
        to_zero,
        {"world driver stops": world["driver_stops"]["car_0"]},
        WATCHDOG_TO_ZERO,
    )
    assert to_zero <= WATCHDOG_TO_ZERO
    assert world["driver_stops"]["car_0"].get("no_command", 0) >= 1
    # The others noticed the silent car too (its state still comes from the world, so only the
    # watchdog acts), and nobody crashed.
    assert all(code == 0 for name, code in status["exit_codes"].items() if name != "car_0")


def test_frozen_robot_state_stops_the_robot(fleet_run, tmp_path):
    cfg, procs, probe = fleet_run(["world.freeze_car=robot", "world.freeze_at=2.0"])
    probe.wait_until(3.5)
    status = finish(procs, probe, tmp_path)
    # Own state older than 0.3 s -> the robot node commands zero at once; the driver decelerates.
    to_zero = time_to_zero(status["world"], "robot", 2.0)
    bound = 0.3 + 0.05 + 1.0 / 8.0 + 0.25
    report_fault("robot's state stream frozen", "robot", to_zero, {"robot node stops": status["robot"]["stops"]}, bound)
    assert to_zero <= bound
    assert status["robot"]["stops"].get("own_state_stale", 0) >= 1
    assert all(code == 0 for code in status["exit_codes"].values())


def with_value(payload: bytes, sentinel: float, value: float) -> bytes:
    """``payload`` with the double ``sentinel`` replaced by ``value`` (a field set to the sentinel)."""
    packed = struct.pack("<d", sentinel)
    assert payload.count(packed) == 1
    return payload.replace(packed, struct.pack("<d", value))


def bad_payloads() -> dict[str, list[tuple[bytes, str]]]:
    cmd = encode_command(VelocityCommand("robot", 1.0, 1.0, 0.0))
    nan = with_value(encode_command(VelocityCommand("robot", 1.0, 0.123456, 0.0)), 0.123456, math.nan)
    state = encode_state(CarState("robot", 1.0, 0.0, 0.0, 0.0, 0.0))
    inf = with_value(encode_state(CarState("robot", 1.0, 1.234567, 0.0, 0.0, 0.0)), 1.234567, math.inf)
    return {
        "cmd_vel": [
            (b"garbage", encoding(TWIST_STAMPED)),
            (b"", encoding(TWIST_STAMPED)),
            (cmd[:-6], encoding(TWIST_STAMPED)),
            (cmd + b"\x00" * 4, encoding(TWIST_STAMPED)),
            (nan, encoding(TWIST_STAMPED)),
            (cmd, "zenoh/bytes"),
            (cmd, encoding(ODOMETRY)),
        ],
        "state": [
            (b"\x00\x01\x00\x00garbage", encoding(ODOMETRY)),
            (b"", encoding(ODOMETRY)),
            (state[:40], encoding(ODOMETRY)),
            (inf, encoding(ODOMETRY)),
            (state + b"\x00" * 8, encoding(ODOMETRY)),
        ],
    }


def test_garbage_payloads_are_rejected_and_never_used(fleet_run, tmp_path):
    cfg, procs, probe = fleet_run(skip=("robot",))
    token = probe.session.liveliness().declare_token("sgnav/robot/alive")  # the test stands in for the robot
    probe.wait_until(0.0)
    payloads = bad_payloads()
    t_end = time.monotonic() + 2.0
    while time.monotonic() < t_end:
        for topic, items in payloads.items():
            for payload, enc in items:
                probe.session.put(f"sgnav/robot/{topic}", payload, encoding=zenoh.Encoding(enc))
        time.sleep(0.05)
    probe.wait_until(probe.world_time() + 0.5)
    token.undeclare()
    status = finish(procs, probe, tmp_path)
    world = status["world"]
    robot = np.asarray(world["trajectory"]["cmd"])[:, 0]
    rejected = {k: v for k, v in world["counters"].items() if k.startswith("rejected")}
    rejected.update({f"car_0 {k}": v for k, v in status["car_0"]["counters"].items() if k.startswith("rejected")})
    report_fault(
        "garbage/empty/truncated/NaN/mistyped payloads", "robot", 0.0 if not robot.any() else None, rejected, 0.0
    )
    assert not robot.any(), "a rejected command moved the robot"
    assert world["commands_received"].get("robot", 0) == 0
    for reason in ("decode", "size", "non_finite", "wrong_type"):
        assert world["counters"].get(f"rejected_cmd_{reason}", 0) > 0, reason
    car = status["car_0"]["counters"]
    for reason in ("decode", "size", "non_finite"):
        assert car.get(f"rejected_state_{reason}", 0) > 0, reason
    assert all(code == 0 for code in status["exit_codes"].values())


def test_link_stall_and_cut_stop_the_robot(fleet_run, tmp_path):
    port = free_port()
    proxy = Proxy(port)  # the robot connects through it; it learns the router's port below
    try:
        cfg, procs, probe = fleet_run(per_node={"robot": [f"zenoh.endpoint=tcp/127.0.0.1:{port}"]})
        proxy.target = int(cfg.zenoh.endpoint.rsplit(":", 1)[1])  # before the robot's Python is up
        t_stall = probe.wait_until(2.0, timeout=90)
        proxy.mode = "stall"
        probe.wait_until(t_stall + 1.5)
        proxy.mode = "forward"
        t_back = probe.wait_until(t_stall + 2.5)
        proxy.mode = "reset"
        t_cut = probe.wait_until(t_back + 0.1)
        probe.wait_until(t_cut + 1.5)
        status = finish(procs, probe, tmp_path)
    finally:
        proxy.close()
    world = status["world"]
    t = np.asarray(world["trajectory"]["t"])
    robot = np.linalg.norm(np.asarray(world["trajectory"]["cmd"])[:, 0], axis=-1)
    stalled = (t > t_stall + WATCHDOG_TO_ZERO) & (t < t_stall + 1.5)
    moving = np.nonzero((t >= t_stall) & (t < t_stall + 1.5) & (robot > 0))[0]
    stall_zero = float(t[moving[-1] + 1] - t_stall) if moving.size else 0.0
    moving = np.nonzero((t >= t_cut) & (robot > 0))[0]
    cut_zero = float(t[moving[-1] + 1] - t_cut) if moving.size else 0.0
    stops = {"world driver stops": world["driver_stops"]["robot"], "robot node stops": status["robot"]["stops"]}
    report_fault("robot's link stalled (proxy holds bytes)", "robot", stall_zero, stops, WATCHDOG_TO_ZERO)
    report_fault("robot's link cut (proxy resets)", "robot", cut_zero, stops, WATCHDOG_TO_ZERO)
    assert stalled.any() and not robot[stalled].any(), "the robot kept moving through a stalled link"
    assert robot[(t > t_cut + WATCHDOG_TO_ZERO)].max() == 0.0, "the robot kept moving after the link was cut"
    assert world["driver_stops"]["robot"].get("no_command", 0) >= 2
    assert all(code == 0 for code in status["exit_codes"].values())


def test_estop_latches_and_releases(fleet_run, tmp_path):
    cfg, procs, probe = fleet_run()
    pub = control_publisher(probe.session, "sgnav/estop", BOOL)
    t_stop = probe.wait_until(2.0)
    pub.put(encode_bool(True))
    t_release = probe.wait_until(t_stop + 1.0)
    pub.put(encode_bool(False))
    probe.wait_until(t_release + 1.5)
    status = finish(procs, probe, tmp_path)
    world = status["world"]
    t = np.asarray(world["trajectory"]["t"])
    speed = np.linalg.norm(np.asarray(world["trajectory"]["cmd"]), axis=-1)
    held = (t > t_stop + 0.25) & (t < t_release)
    moving = np.nonzero((t >= t_stop) & (t < t_release) & (speed.max(-1) > 0))[0]
    report_fault(
        "fleet e-stop, then release",
        "all",
        float(t[moving[-1] + 1] - t_stop) if moving.size else 0.0,
        {k: v for k, v in world["counters"].items() if k.startswith("estop")},
        0.25,
    )
    assert held.any() and not speed[held].any(), "a car moved while the e-stop was engaged"
    assert speed[t > t_release + 0.5].max() > 0, "the fleet did not resume after the release"
    assert world["counters"]["estop_engaged"] == 4 and world["counters"]["estop_released"] == 4
    assert status["robot"]["counters"]["estop_engaged"] == 1
    assert all(code == 0 for code in status["exit_codes"].values())
    assert json.dumps(world["driver_stops"]).count("estop") == 4


def test_over_tls_any_node_engages_and_only_the_ground_station_releases(fleet_run, tmp_path):
    """The same drill on a fleet with mutual TLS and the router's access-control list: the probe holds
    the commander's certificate; its engagement stops the fleet, its release is dropped at the router,
    the ground station's release lets the fleet go."""
    tls = ["zenoh.tls.enabled=true", f"zenoh.tls.certs={tmp_path / 'certs'}", "zenoh.endpoint=tls/127.0.0.1:7447"]
    cfg, procs, probe = fleet_run(tls)
    gcs = zenoh.open(zenoh_config(cfg, "client", "gcs"))
    engage = control_publisher(probe.session, "sgnav/engage_estop", BOOL)
    rogue_release = control_publisher(probe.session, "sgnav/estop", BOOL)
    release = control_publisher(gcs, "sgnav/estop", BOOL)
    t_stop = probe.wait_until(2.0)
    engage.put(encode_bool(True))
    t_rogue = probe.wait_until(t_stop + 1.0)
    rogue_release.put(encode_bool(False))
    t_release = probe.wait_until(t_rogue + 1.0)
    release.put(encode_bool(False))
    probe.wait_until(t_release + 1.5)
    gcs.close()
    status = finish(procs, probe, tmp_path)
    world = status["world"]
    t = np.asarray(world["trajectory"]["t"])
    speed = np.linalg.norm(np.asarray(world["trajectory"]["cmd"]), axis=-1)
    held = (t > t_stop + 0.25) & (t < t_release)
    assert held.any() and not speed[held].any(), "a car moved before the ground station's release"
    assert speed[t > t_release + 0.5].max() > 0, "the fleet did not resume after the ground station's release"
    assert world["counters"]["estop_engaged"] == 4 and world["counters"]["estop_released"] == 4
    assert "rejected_estop_engage_only" not in world["counters"]
    assert all(code == 0 for code in status["exit_codes"].values())
