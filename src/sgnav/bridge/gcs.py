"""``role=gcs``: the ground control station in the browser, served on ``gcs.host:gcs.port`` (127.0.0.1
by default) by aiohttp: a live map of every car (position, heading, velocity, trail), the robot's
current subgoal and its attention over the humans, each car's health, the fleet e-stop and its release,
and the start and stop of a recording (a ROS 2 bag in MCAP, :mod:`sgnav.bridge.recording`).

The page (``gcs.html``) holds a WebSocket to ``/ws``: the station pushes a snapshot of the fleet at
``gcs.rate_hz`` and takes the operator's commands (``estop``, ``release``, ``record_start``,
``record_stop``). Health is both what the station hears (each car's state and command ages on its own
clock, its liveliness token, and the watchdog verdict a car's driver would reach from the same ages:
state older than ``safety.state_timeout``, command older than ``safety.cmd_timeout``, e-stop engaged) and
what every node reports on ``sgnav/<node>/status`` (its level, the reason it stands still, its safety
stops and rejection counters; a car's decision maker and its driver each report). An e-stop
goes out on ``sgnav/engage_estop``, a release on ``sgnav/estop``: under TLS the station's identity
(``gcs``) is the only one whose release the router lets through.
"""

from __future__ import annotations

import asyncio
import json
import logging
import math
import time
from collections import deque
from importlib import resources
from pathlib import Path
from typing import Any

import zenoh
from aiohttp import WSMsgType, web
from omegaconf import DictConfig

from sgnav.bridge.listener import FleetListener
from sgnav.bridge.messages import BOOL, CarState, NodeStatus, encode_bool
from sgnav.bridge.node import FLEET_ENGAGE_KEY, FLEET_ESTOP_KEY, ROBOT, SERVICE_NODES, polygon_lists
from sgnav.bridge.recording import BagWriter
from sgnav.sim.config import crowdnav_config

log = logging.getLogger("sgnav.bridge")

COMMANDS = ("estop", "release", "record_start", "record_stop")


class GcsNode(FleetListener):
    """The ground station's session and web server (see the module)."""

    def __init__(self, cfg: DictConfig) -> None:
        super().__init__(cfg, "gcs")
        g = cfg.gcs
        self.host, self.port, self.rate = str(g.host), int(g.port), float(g.rate_hz)
        self.trails: dict[str, deque] = {c: deque(maxlen=int(g.trail)) for c in self.cars}
        self.commands: dict[str, tuple[float, float, float]] = {}
        self.subgoal: tuple[float, float] | None = None
        self.attention: tuple[float, ...] | None = None
        self.reports: dict[str, tuple[NodeStatus, float]] = {}
        self.alive: set[str] = set()
        self.estop_engaged = False
        self.bag: BagWriter | None = None
        self.recordings = 0
        self.url: str | None = None  # set once the server listens
        # The scene's static polygons (m), walls included, drawn under the cars.
        self.obstacles = polygon_lists(crowdnav_config(cfg.env).scene.obstacles)

    # --- what the bus says -------------------------------------------------------------------------
    def keep_state(self, car: str, state: CarState, now: float) -> None:
        super().keep_state(car, state, now)
        with self.lock:
            self.trails[car].append((round(state.x, 3), round(state.y, 3)))

    def heard(
        self, topic: str, who: str | None, value: Any, sample: zenoh.Sample, ros_type: str, stamp: float | None
    ) -> None:
        now = self.clock.now()
        with self.lock:
            if self.bag is not None:
                publish_ns = None if stamp is None else round(stamp * 1e9)
                self.bag.write(str(sample.key_expr), ros_type, sample.payload.to_bytes(), time.time_ns(), publish_ns)
            if topic == "cmd_vel":
                self.commands[who] = (value.vx, value.vy, now)
            elif topic == "subgoal":
                self.subgoal = (value.x, value.y)
            elif topic == "attention":
                self.attention = value
            elif topic == "status":
                self.reports[who] = (value, now)
            elif topic == "estop" and who is None:  # a car's own e-stop shows in its row, its commands at zero
                self.estop_engaged = value

    def on_alive(self, sample: zenoh.Sample) -> None:
        name = str(sample.key_expr).split("/")[1]
        with self.lock:
            if sample.kind == zenoh.SampleKind.DELETE:
                self.alive.discard(name)
            else:
                self.alive.add(name)

    # --- what the operator does --------------------------------------------------------------------
    def command(self, name: str) -> dict:
        """Carry out one of :data:`COMMANDS`; returns what happened (shown on the page)."""
        if name == "estop":
            self.engage.put(encode_bool(True))
            return {"ok": True, "said": "fleet e-stop engaged"}
        if name == "release":
            self.release.put(encode_bool(False))
            return {"ok": True, "said": "release sent (each car refuses it while it is commanded to move)"}
        if name == "record_start":
            with self.lock:
                if self.bag is not None:
                    return {"ok": False, "said": "already recording"}
                self.recordings += 1
                folder = self.out / f"gcs_recording_{self.recordings}"
                self.bag = BagWriter(folder)
            return {"ok": True, "said": f"recording to {folder}"}
        if name == "record_stop":
            with self.lock:
                bag, self.bag = self.bag, None
            if bag is None:
                return {"ok": False, "said": "not recording"}
            bag.close()
            return {"ok": True, "said": f"wrote {bag.folder} ({sum(bag.counts.values())} messages)"}
        return {"ok": False, "said": f"unknown command {name!r}; expected one of {', '.join(COMMANDS)}"}

    def snapshot(self) -> dict:
        """The fleet as the page draws it (positions m, velocities m/s, ages s on this node's clock)."""
        now, s = self.clock.now(), self.cfg.safety
        cars = {}
        with self.lock:
            for car in self.cars:
                state = self.states.get(car)
                cmd = self.commands.get(car)
                state_age = now - state[1] if state else math.inf
                cmd_age = now - cmd[2] if cmd else math.inf
                watchdog = (
                    "e-stop"
                    if self.estop_engaged
                    else "no state"
                    if state_age > float(s.state_timeout)
                    else "no command"
                    if cmd_age > float(s.cmd_timeout)
                    else "ok"
                )
                row = {
                    "alive": car in self.alive,
                    "state_age": None if state is None else round(state_age, 3),
                    "cmd_age": None if cmd is None else round(cmd_age, 3),
                    "watchdog": watchdog,
                    "trail": list(self.trails[car]),
                }
                if state is not None:
                    st = state[0]
                    row |= {"x": st.x, "y": st.y, "yaw": st.yaw, "vx": st.vx, "vy": st.vy, "stamp": st.stamp}
                if cmd is not None:
                    row |= {"cmd_vx": cmd[0], "cmd_vy": cmd[1]}
                row["reported"] = {n: self._report(n, now) for n in (car, f"{car}_driver") if n in self.reports}
                cars[car] = row
            return {
                "t": now,
                "robot": ROBOT,
                "cars": cars,
                "subgoal": self.subgoal,
                "obstacles": self.obstacles,
                "attention": None if self.attention is None else dict(zip(self.cars[1:], self.attention, strict=True)),
                "services": {n: self._report(n, now) for n in sorted(self.reports) if n in SERVICE_NODES},
                "estop": self.estop_engaged,
                "recording": self.bag is not None,
                "counters": dict(self.counters),
            }

    def _report(self, node: str, now: float) -> dict:
        """A node's last status as the page shows it (its age in s on this node's clock); under the lock."""
        status, received = self.reports[node]
        return {
            "level": status.level,
            "message": status.message,
            "values": status.values,
            "age": round(now - received, 3),
        }

    # --- the node ----------------------------------------------------------------------------------
    def setup(self) -> None:
        super().setup()
        s = self.session
        s.liveliness().declare_subscriber("sgnav/*/alive", self.on_alive, history=True)
        self.engage = self.publisher(FLEET_ENGAGE_KEY, BOOL, control=True)
        self.release = self.publisher(FLEET_ESTOP_KEY, BOOL, control=True)

    def loop(self) -> None:
        asyncio.run(self._serve())

    async def _serve(self) -> None:
        app = web.Application()
        app.add_routes([web.get("/", self._page), web.get("/ws", self._socket), web.get("/state", self._state)])
        runner = web.AppRunner(app)
        await runner.setup()
        site = web.TCPSite(runner, self.host, self.port)
        await site.start()
        port = runner.addresses[0][1]
        self.url = f"http://{self.host}:{port}/"
        self.out.mkdir(parents=True, exist_ok=True)
        (self.out / "gcs.json").write_text(json.dumps({"url": self.url}) + "\n")
        log.info("ground station at %s", self.url)
        try:
            while not self.stop.is_set():
                await asyncio.sleep(0.05)
        finally:
            await runner.cleanup()

    async def _page(self, request: web.Request) -> web.Response:
        return web.Response(
            text=resources.files("sgnav.bridge").joinpath("gcs.html").read_text(), content_type="text/html"
        )

    async def _state(self, request: web.Request) -> web.Response:
        return web.json_response(self.snapshot(), dumps=_dumps)

    async def _socket(self, request: web.Request) -> web.WebSocketResponse:
        ws = web.WebSocketResponse()
        await ws.prepare(request)

        async def push() -> None:
            while not ws.closed and not self.stop.is_set():
                await ws.send_str(_dumps(self.snapshot()))
                await asyncio.sleep(1.0 / self.rate)

        pusher = asyncio.create_task(push())
        try:
            async for msg in ws:
                if msg.type != WSMsgType.TEXT:
                    continue
                try:
                    name = json.loads(msg.data).get("cmd")
                except (ValueError, AttributeError):
                    name = None
                await ws.send_str(_dumps({"result": self.command(str(name))}))
        finally:
            pusher.cancel()
        return ws

    def shutdown(self) -> None:
        with self.lock:
            bag, self.bag = self.bag, None
        if bag is not None:
            bag.close()


def _dumps(obj: object) -> str:
    """JSON without NaN or infinity (the browser's JSON.parse refuses them)."""
    return json.dumps(obj, allow_nan=False, default=str)


def gcs_url(out: str | Path) -> str:
    """The address a running station wrote to ``out/gcs.json``."""
    return json.loads((Path(out) / "gcs.json").read_text())["url"]
