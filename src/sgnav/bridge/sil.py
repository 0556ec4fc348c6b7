"""Software in the loop: router, world, recorder, one ORCA car per human and the robot, each its own
process on 127.0.0.1, for one episode; then ``outcome.json`` (and the deviation from the in-process
simulation of the same seed). With ``sil.driver=mavlink`` the robot's commands cross the real-car path:
its cmd_vel goes to ``role=driver``, which streams MAVLink setpoints to the world's autopilot end."""

from __future__ import annotations

import json
import logging
import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
from omegaconf import DictConfig

from sgnav.bridge.access import fleet_identities
from sgnav.bridge.certs import ensure
from sgnav.bridge.node import fleet
from sgnav.bridge.orca_car import compile_orca
from sgnav.sim.config import crowdnav_config

log = logging.getLogger("sgnav.bridge")


def wait_for_port(port: int, timeout: float = 30.0) -> None:
    """Block until something accepts TCP connections on 127.0.0.1:``port``."""
    deadline = time.monotonic() + timeout
    while True:
        try:
            with socket.create_connection(("127.0.0.1", port), timeout=0.5):
                return
        except OSError:
            if time.monotonic() > deadline:
                raise TimeoutError(f"nothing listens on 127.0.0.1:{port} after {timeout} s") from None
            time.sleep(0.05)


def free_port(kind: int = socket.SOCK_STREAM) -> int:
    """A TCP (or, with ``socket.SOCK_DGRAM``, UDP) port on 127.0.0.1 that nothing uses now."""
    with socket.socket(socket.AF_INET, kind) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class Fleet:
    """Child processes of one SIL run; ``stop()`` ends every one (SIGTERM, then SIGKILL)."""

    def __init__(self, out: Path, overrides: list[str], grace: float = 20.0) -> None:
        """Children run ``python -m sgnav.bridge *overrides role=...``; their output goes to ``out/log_<name>.txt``.
        ``grace`` (wall s): how long ``stop()`` waits for them to exit after SIGTERM before it kills them."""
        self.out, self.overrides, self.grace = out, overrides, grace
        self.procs: dict[str, subprocess.Popen] = {}
        out.mkdir(parents=True, exist_ok=True)

    def start(self, name: str, *args: str) -> subprocess.Popen:
        logf = (self.out / f"log_{name}.txt").open("w")
        env = {**os.environ, "OMP_NUM_THREADS": "1"}
        cmd = [sys.executable, "-m", "sgnav.bridge", *self.overrides, *args]
        self.procs[name] = subprocess.Popen(cmd, stdout=logf, stderr=subprocess.STDOUT, env=env)
        return self.procs[name]

    def stop(self, names: list[str] | None = None) -> dict[str, int | None]:
        """Terminate ``names`` (default: all) together, wait up to ``grace`` s, then kill; returns exit codes."""
        names = list(self.procs) if names is None else names
        for n in names:
            if self.procs[n].poll() is None:
                self.procs[n].send_signal(signal.SIGTERM)
        deadline = time.monotonic() + self.grace
        for n in names:
            try:
                self.procs[n].wait(max(deadline - time.monotonic(), 0.1))
            except subprocess.TimeoutExpired:
                self.procs[n].kill()
                self.procs[n].wait()
        return {n: self.procs[n].returncode for n in names}

    def stop_in_order(self) -> dict[str, int | None]:
        """Cars first (their last zero command still reaches the world), then recorder and world, the
        router last; returns every exit code."""
        infra = ("recorder", "world", "router")
        codes = self.stop([n for n in self.procs if n not in infra])
        codes.update(self.stop([n for n in ("recorder", "world") if n in self.procs]))
        codes.update(self.stop([n for n in ("router",) if n in self.procs]))
        return codes


CHILD_KEYS = ("role", "car_id", "zenoh.endpoint")


def child_overrides(overrides: list[str], endpoint: str) -> list[str]:
    """The SIL command line's Hydra overrides for every child, with the router endpoint it picked."""
    own = [o for o in overrides if o.split("=", 1)[0].lstrip("+~") not in CHILD_KEYS]
    return [f"zenoh.endpoint={endpoint}", *own]


def start_fleet(
    cfg: DictConfig, overrides: list[str], per_node: dict[str, list[str]] | None = None, skip: tuple[str, ...] = ()
) -> tuple[Fleet, str]:
    """Router, world, (recorder), ORCA cars and robot, started in that order; returns them and the
    router endpoint. ``per_node`` adds overrides for some nodes (e.g. another endpoint for the
    robot, through a proxy); nodes in ``skip`` are not started (a test stands in for them)."""
    port = free_port()
    endpoint = f"{'tls' if cfg.zenoh.tls.enabled else 'tcp'}/127.0.0.1:{port}"
    if cfg.zenoh.tls.enabled:
        ensure(cfg.zenoh.tls.certs, fleet_identities(fleet(int(cfg.env.num_humans))))
    per_node = per_node or {}
    procs = Fleet(Path(cfg.out), child_overrides(overrides, endpoint), float(cfg.sil.stop_grace))
    world = ["role=world"]
    driver = []
    if cfg.sil.driver == "mavlink":  # the robot's commands: robot -> cmd_vel -> driver -> MAVLink -> world
        mav = f"127.0.0.1:{free_port(socket.SOCK_DGRAM)}"
        world += ["world.autopilot_car=robot", f"world.autopilot_url=udpin:{mav}"]
        args = ["role=driver", "car_id=robot", "driver.output=mavlink", f"driver.mavlink.url=udpout:{mav}"]
        driver = [("robot_driver", args)]
    nodes = [("router", ["role=router"]), ("world", world)]
    if cfg.sil.recorder:
        nodes.append(("recorder", ["role=recorder"]))
    cars = [car for car in fleet(int(cfg.env.num_humans))[1:] if car not in skip]
    nodes += [(car, ["role=orca", f"car_id={car}"]) for car in cars]
    nodes += [*driver, ("robot", ["role=robot", "car_id=robot"])]
    if cars:
        compile_orca(crowdnav_config(cfg.env))
    try:
        for name, args in nodes:
            if name not in skip:
                procs.start(name, *args, *per_node.get(name, []))
            if name == "router":
                wait_for_port(port)
    except BaseException:
        procs.stop()
        raise
    return procs, endpoint


def path_deviation(
    steps: np.ndarray, reference: np.ndarray, t: np.ndarray, pos: np.ndarray, tolerance: float
) -> dict[str, float]:
    """Error of a recorded path (``t`` [N] s, ``pos`` [N, 2] m) against ``reference`` [K, 2] at the
    times ``steps`` [K] (within ``t``). ``tracked_until`` (s) is the last step before the two first
    differ by more than ``tolerance`` (m)."""
    at = np.stack([np.interp(steps, t, pos[:, i]) for i in range(2)], -1)
    err = np.linalg.norm(at - reference, axis=-1)
    apart = np.flatnonzero(err > tolerance)
    return {
        "robot_position_error_mean": float(err.mean()),
        "robot_position_error_max": float(err.max()),
        "tracked_until": float(steps[max(apart[0] - 1, 0)] if len(apart) else steps[-1]),
        "compared_until": float(steps[-1]),
    }


def deviation(world: dict, cfg: DictConfig) -> dict:
    """Robot position in SIL against the in-process simulation of the same seed and policy, at the
    simulator's steps k*dt while both episodes run. Around humans the two routes can branch on the
    asynchronous processes' few-centimetre differences; after ``tracked_until`` the error measures the
    policy's choice of route, not the bridge."""
    from sgnav.eval.trace import outcome_name, trace_policy

    trace = trace_policy(cfg.env, cfg.policy, cfg.checkpoint, int(cfg.seed))[0]
    t = np.asarray(world["trajectory"]["t"])
    steps = trace.times[trace.times <= t[-1]]
    robot = np.asarray(world["trajectory"]["pos"])[:, 0]
    return {
        "in_process_outcome": outcome_name(trace.outcome),
        "in_process_time": trace.steps * trace.time_step,
        **path_deviation(steps, trace.robot_pos[: len(steps)], t, robot, float(cfg.sil.track_tolerance)),
    }


def collect(out: Path) -> dict:
    """Every node's status file, by node name."""
    return {p.stem[len("status_") :]: json.loads(p.read_text()) for p in sorted(out.glob("status_*.json"))}


def run_sil(cfg: DictConfig, overrides: list[str]) -> dict:
    """One SIL episode with ``cfg`` (composed from Hydra ``overrides``, which every child gets too);
    writes and returns ``out/outcome.json``."""
    out = Path(cfg.out)
    out.mkdir(parents=True, exist_ok=True)
    for old in out.glob("status_*.json"):
        old.unlink()
    procs, endpoint = start_fleet(cfg, overrides)
    try:
        result = _supervise(cfg, procs, endpoint, out)
    finally:
        procs.stop()
    return result


def _supervise(cfg: DictConfig, procs: Fleet, endpoint: str, out: Path) -> dict:
    """Wait for the world to end the episode (or a node to fail, or the timeout), stop the fleet in
    order, and build the outcome."""
    deadline = time.monotonic() + float(cfg.sil.timeout)
    failed = None
    while procs.procs["world"].poll() is None and time.monotonic() < deadline and failed is None:
        failed = next((n for n, p in procs.procs.items() if p.poll() is not None), None)
        time.sleep(0.1)
    finished = procs.procs["world"].poll() is not None
    codes = procs.stop_in_order()
    status = collect(out)
    world = status.get("world", {})
    rejected = {n: sum(v for k, v in s["counters"].items() if k.startswith("rejected")) for n, s in status.items()}
    if failed:
        outcome = f"node_failed:{failed}"
    elif finished:
        outcome = world.get("outcome", "no_world_status")
    else:
        outcome = "sil_timeout"
    result = {
        "outcome": outcome,
        "time": world.get("time"),
        "min_separation": world.get("min_separation"),
        "collided_with": world.get("collided_with"),
        "commands_sent": status.get("robot", {}).get("commands_sent"),
        "commands_sent_all_cars": sum(s.get("commands_sent", 0) for s in status.values()),
        "decisions": status.get("robot", {}).get("decisions"),
        "messages_rejected": sum(rejected.values()),
        "rejected_by_node": rejected,
        "exit_codes": codes,
        "endpoint": endpoint,
        "seed": int(cfg.seed),
        "policy": cfg.policy.name,
        "checkpoint": cfg.checkpoint,
        "time_scale": float(cfg.clock.time_scale),
        "driver": str(cfg.sil.driver),
    }
    if cfg.sil.driver != "none":
        result["driver_setpoints"] = status.get("robot_driver", {}).get("setpoints")
        result["autopilot_setpoints"] = world.get("autopilot", {}).get("setpoints")
    if cfg.sil.compare and world.get("trajectory", {}).get("t"):
        result["deviation"] = deviation(world, cfg)
    (out / "outcome.json").write_text(json.dumps(result, indent=2) + "\n")
    log.info("SIL: %s at %s s; wrote %s", result["outcome"], result["time"], out / "outcome.json")
    return result
