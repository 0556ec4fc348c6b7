"""Recordings of the fleet's bus as ROS 2 bags in MCAP, the format of ``ros2 bag`` and Foxglove: a folder
with ``recording_0.mcap`` (every accepted sample's CDR bytes as they came, on a channel per key with its
ROS 2 message schema, ``ros2msg`` with its dependencies, and message encoding ``cdr``) and the rosbag2
``metadata.yaml`` beside it, so that ``ros2 bag play`` and rosbags open the folder as a bag.

Zenoh key ``sgnav/<car>/state`` is ROS topic ``/sgnav/<car>/state`` (zenoh-bridge-ros2dds' mapping).
"""

from __future__ import annotations

import json
from collections import Counter
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import yaml
from mcap.reader import make_reader
from mcap.writer import CompressionType, Writer
from rosbags.typesys import Stores, get_typestore

from sgnav.bridge.messages import ODOMETRY, decode_state
from sgnav.sim.obstacles import clearance
from sgnav.sim.rewards import Outcome

if TYPE_CHECKING:
    from sgnav.eval.trace import EpisodeTrace

_TS = get_typestore(Stores.ROS2_HUMBLE)
MCAP_NAME = "recording_0.mcap"
BAG_VERSION = 8
"""rosbag2's metadata version written (Humble reads up to 5 with mcap, Iron and later 8; rosbags all)."""


def topic_of(key: str) -> str:
    """The ROS topic of a Zenoh key: a leading slash."""
    return "/" + key.strip("/")


class BagWriter:
    """Write CDR samples to ``folder`` as a ROS 2 bag in MCAP; :meth:`close` writes metadata.yaml."""

    def __init__(self, folder: str | Path, episode: dict[str, str] | None = None) -> None:
        """``episode``: the scene a trace of the recording needs (:func:`recording_trace`), kept as the
        MCAP metadata record ``sgnav``: policy, seed, time_step, robot_radius, human_radius, goal_x, goal_y."""
        self.folder = Path(folder)
        self.folder.mkdir(parents=True, exist_ok=True)
        self._file = (self.folder / MCAP_NAME).open("wb")
        self._mcap = Writer(self._file, compression=CompressionType.ZSTD)
        self._mcap.start(profile="ros2", library="sgnav")
        if episode is not None:
            self._mcap.add_metadata("sgnav", {k: str(v) for k, v in episode.items()})
        self._schemas: dict[str, int] = {}
        self._channels: dict[str, tuple[int, str]] = {}
        self.counts: Counter[str] = Counter()
        self.first_ns: int | None = None
        self.last_ns = 0

    def _channel(self, key: str, ros_type: str) -> int:
        if key in self._channels:
            channel, known = self._channels[key]
            if known != ros_type:
                raise ValueError(f"{key} carries {known}, not {ros_type}")
            return channel
        if ros_type not in self._schemas:
            msgdef, _ = _TS.generate_msgdef(ros_type, ros_version=2)
            self._schemas[ros_type] = self._mcap.register_schema(ros_type, "ros2msg", msgdef.encode())
        channel = self._mcap.register_channel(topic_of(key), "cdr", self._schemas[ros_type])
        self._channels[key] = (channel, ros_type)
        return channel

    def write(self, key: str, ros_type: str, payload: bytes, log_ns: int, publish_ns: int | None = None) -> None:
        """One sample of ``key`` (a ``ros_type`` in CDR), received at ``log_ns`` (ns since the epoch) and
        sent at ``publish_ns`` (its stamp; the receive time if unknown)."""
        channel = self._channel(key, ros_type)
        self._mcap.add_message(
            channel, log_ns, bytes(payload), log_ns if publish_ns is None else publish_ns, self.counts[key]
        )
        self.counts[key] += 1
        self.first_ns = log_ns if self.first_ns is None else min(self.first_ns, log_ns)
        self.last_ns = max(self.last_ns, log_ns)

    def close(self) -> None:
        self._mcap.finish()
        self._file.close()
        start = self.first_ns or 0
        duration = max(self.last_ns - start, 0)
        total = sum(self.counts.values())
        info = {
            "version": BAG_VERSION,
            "storage_identifier": "mcap",
            "relative_file_paths": [MCAP_NAME],
            "duration": {"nanoseconds": duration},
            "starting_time": {"nanoseconds_since_epoch": start},
            "message_count": total,
            "topics_with_message_count": [
                {
                    "topic_metadata": {
                        "name": topic_of(key),
                        "type": ros_type,
                        "serialization_format": "cdr",
                        "offered_qos_profiles": "",
                        "type_description_hash": _TS.hash_rihs01(ros_type),
                    },
                    "message_count": self.counts[key],
                }
                for key, (_, ros_type) in sorted(self._channels.items())
            ],
            "compression_format": "",
            "compression_mode": "",
            "files": [
                {
                    "path": MCAP_NAME,
                    "starting_time": {"nanoseconds_since_epoch": start},
                    "duration": {"nanoseconds": duration},
                    "message_count": total,
                }
            ],
            "custom_data": None,
            "ros_distro": "sgnav",
        }
        with (self.folder / "metadata.yaml").open("w") as f:
            yaml.safe_dump({"rosbag2_bagfile_information": info}, f, sort_keys=False)


def read_episode(folder: str | Path) -> dict[str, str]:
    """The ``sgnav`` metadata record of a recording (see :class:`BagWriter`)."""
    with (Path(folder) / MCAP_NAME).open("rb") as f:
        for record in make_reader(f).iter_metadata():
            if record.name == "sgnav":
                return dict(record.metadata)
    raise ValueError(f"{folder}: no sgnav metadata (not written by role=recorder)")


def recording_trace(folder: str | Path) -> EpisodeTrace:
    """A recording as a simulated episode's trace: every car's latest state at each multiple of the
    time step from the robot's first state. The outcome is judged by CrowdNav's rules on every recorded
    state of the robot (states come faster than steps): a collision where it first overlaps a car's
    latest state or an obstacle of the scene (recorded in the metadata; recordings made before have
    none), success where it first comes within its radius of the goal, else a time-out at its
    last state; the trace ends at the first step at or after that moment. Rewards and d_min are not
    recorded (NaN). The verdict reads the states as recorded: the SIL world judges the goal on its own
    physics ticks and stops there, so its last published state may still be up to one state period
    short of the goal radius, and such a recording reads as a time-out."""
    from sgnav.eval.trace import EpisodeTrace  # torch and the policies: not for the recorder node

    ep = read_episode(folder)
    paths = read_trajectories(folder)
    if "robot" not in paths:
        raise ValueError(f"{folder}: the recording has no state of the robot")
    humans = sorted((c for c in paths if c != "robot"), key=lambda c: int(c.removeprefix("car_")))
    dt = float(ep["time_step"])
    robot = paths["robot"]
    robot_radius, human_radius = float(ep["robot_radius"]), float(ep["human_radius"])
    goal = np.array([float(ep["goal_x"]), float(ep["goal_y"])])

    def at(rows: np.ndarray, times: np.ndarray) -> np.ndarray:
        """Each car's latest state at ``times`` (its first one before it has any)."""
        i = np.clip(np.searchsorted(rows[:, 0], times + 1e-6, side="right") - 1, 0, len(rows) - 1)
        return rows[i, 1:]

    def humans_at(times: np.ndarray) -> np.ndarray:
        if not humans:
            return np.zeros((len(times), 0, 4))
        return np.stack([at(paths[c], times) for c in humans], axis=1)

    obstacles = tuple(tuple(tuple(v) for v in polygon) for polygon in json.loads(ep.get("obstacles", "[]")))
    gap = np.linalg.norm(humans_at(robot[:, 0])[..., :2] - robot[:, None, 1:3], axis=-1) - robot_radius - human_radius
    wall = clearance(robot[:, 1:3], obstacles) - robot_radius if obstacles else np.full(len(robot), np.inf)
    hits = np.flatnonzero((gap < 0).any(axis=1) | (wall < 0))
    arrivals = np.flatnonzero(np.linalg.norm(robot[:, 1:3] - goal, axis=-1) < robot_radius)
    first_hit = int(hits[0]) if hits.size else len(robot)
    first_arrival = int(arrivals[0]) if arrivals.size else len(robot)
    if first_hit < len(robot) and first_hit <= first_arrival:
        outcome, last = Outcome.COLLISION, first_hit
    elif first_arrival < len(robot):
        outcome, last = Outcome.SUCCESS, first_arrival
    else:
        outcome, last = Outcome.TIMEOUT, len(robot) - 1
    steps = int(np.ceil((robot[last, 0] - robot[0, 0]) / dt - 1e-6))
    grid = robot[0, 0] + dt * np.arange(steps + 1)
    r, h = at(robot, grid), humans_at(grid)
    return EpisodeTrace(
        policy=ep["policy"],
        seed=int(ep["seed"]),
        time_step=dt,
        outcome=int(outcome),
        goal=goal,
        robot_radius=robot_radius,
        human_radius=np.full(len(humans), human_radius),
        robot_pos=r[:, :2],
        robot_vel=r[:, 2:],
        human_pos=h[..., :2],
        human_vel=h[..., 2:],
        reward=np.full(steps, np.nan),
        d_min=np.full(steps, np.nan),
        obstacles=obstacles,
    )


def read_trajectories(folder: str | Path) -> dict[str, np.ndarray]:
    """Every car's states in a recording: ``{car: [T, 5]}`` rows of stamp (s), x, y, vx, vy (m, m/s;
    world frame, decoded as the bridge decodes a state), in the order received."""
    rows: dict[str, list[tuple[float, ...]]] = {}
    with (Path(folder) / MCAP_NAME).open("rb") as f:
        for schema, channel, message in make_reader(f).iter_messages():
            parts = channel.topic.strip("/").split("/")
            if schema is None or schema.name != ODOMETRY or len(parts) != 3 or parts[2] != "state":
                continue
            s = decode_state(message.data, None, parts[1])
            rows.setdefault(parts[1], []).append((s.stamp, s.x, s.y, s.vx, s.vy))
    return {car: np.asarray(r) for car, r in rows.items()}
