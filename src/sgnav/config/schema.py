"""The typed schema of every config group (``conf/``): env, policy, logger, train, eval, bench, bridge, and
the top-level config of each CLI. The YAML files hold the values; these dataclasses say what is allowed
(type, finiteness, range, choices) and the cross-field rules. Lengths m, speeds m/s, times s.
"""

from __future__ import annotations

import dataclasses
import math
import os
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

import numpy as np

from sgnav.config.check import HYDRA_RUNTIME, spec

Problem = tuple[str, Any, str]
"""A broken cross-field rule: (key relative to the schema, its value, what is allowed)."""

SEED_MAX = 2**32 - 1
"""numpy's RandomState takes seeds in [0, 2**32 - 1]; scenario k of a run is its first seed + k."""
PLACEMENT_SEEDS = 16
"""Scenes generated before any work to check that the crowd fits the scene (CrowdNav's rejection sampler)."""
CONDITION = r"[a-z][a-z0-9]*"
"""An env condition's name (``env.condition``): lower-case letters and digits, as run names embed it."""
WALLED_SCENARIOS = ("corridor", "doorway")
"""The scenarios whose module adds walls (``sgnav.sim.scenes``)."""
VAL_SEEDS = 1000
"""Validation scenarios are seeds 0 .. VAL_SEEDS - 1; CrowdNav's test episodes start at seed 1000."""

REQUIRED = {
    "linear": (),
    "orca": ("safety_space",),
    "lm_sarl": ("value_net", "local_map", "lookahead"),
    "sarl": ("value_net", "lookahead"),
    "sg_hdrl": ("history", "option_period", "subgoal_distance", "embed_dim", "hidden_dim", "head_sizes"),
    "sg_hdrl_l": ("history", "embed_dim", "hidden_dim", "head_sizes"),
}
"""The policy keys each policy reads (the others are null in its option file)."""


@dataclass(frozen=True)
class RewardSchema:
    success: float = spec(gt=0)
    collision: float = spec(le=0)
    discomfort_factor: float = spec(ge=0)


@dataclass(frozen=True)
class RobotSchema:
    kinematics: Literal["holonomic", "unicycle", "diff_drive"] = spec()
    rotation_limit: float = spec(gt=0, le=math.pi, unit="rad")
    wheel_base: float = spec(gt=0, unit="m")


@dataclass(frozen=True)
class LidarSchema:
    beams: int = spec(ge=0)
    fov: float = spec(gt=0, le=2 * math.pi, unit="rad")
    range: float = spec(gt=0, unit="m")
    noise: float = spec(ge=0, unit="m")
    dropout: float = spec(ge=0, lt=1)


@dataclass(frozen=True)
class SensorSchema:
    fov: float = spec(gt=0, le=2 * math.pi, unit="rad")
    range: float | None = spec(gt=0, unit="m")
    occlusion: bool = spec()
    position_noise: float = spec(ge=0, unit="m")
    velocity_noise: float = spec(ge=0, unit="m/s")
    dropout: float = spec(ge=0, lt=1)
    lidar: LidarSchema = spec()


@dataclass(frozen=True)
class HumanOrcaSchema:
    neighbor_dist: float = spec(gt=0, unit="m")
    max_neighbors: int = spec(ge=1)
    time_horizon: float = spec(gt=0, unit="s")
    radius_margin: float = spec(ge=0, unit="m")
    time_horizon_obst: float = spec(gt=0, unit="s")


@dataclass(frozen=True)
class GaussianSchema:
    mean: float = spec()
    std: float = spec(ge=0)
    low: float = spec()
    high: float = spec()

    def rules(self, root: Any) -> Iterator[Problem]:
        if not self.low <= self.mean <= self.high:
            yield "mean", self.mean, f"must lie in [low, high] = [{self.low:g}, {self.high:g}]"


@dataclass(frozen=True)
class SfmSpreadSchema:
    relaxation_time: GaussianSchema | None = spec(unit="s")
    social_factor: GaussianSchema | None = spec()
    obstacle_factor: GaussianSchema | None = spec()


@dataclass(frozen=True)
class HsfmSpreadSchema:
    mass: GaussianSchema | None = spec(unit="kg")
    tau: GaussianSchema | None = spec(unit="s")
    a: GaussianSchema | None = spec(unit="N")
    b: GaussianSchema | None = spec(unit="m")


@dataclass(frozen=True)
class DiversitySchema:
    mode: Literal["none", "uniform", "gaussian"] = spec()
    v_pref: GaussianSchema = spec()
    radius: GaussianSchema = spec()
    time_horizon: GaussianSchema = spec()
    neighbor_dist: GaussianSchema = spec()
    sfm: SfmSpreadSchema = spec()
    hsfm: HsfmSpreadSchema = spec()

    def rules(self, root: Any) -> Iterator[Problem]:
        from sgnav.sim.humans import POSITIVE, SPREADS

        for name in ("v_pref", "radius", "time_horizon", "neighbor_dist"):
            low = getattr(self, name).low
            if low <= 0:
                yield f"{name}.low", low, "must be > 0 (every drawn value must stay positive)"
        for model, name in SPREADS:
            dist = getattr(getattr(self, model), name)
            if dist is None:
                continue
            if self.mode != "gaussian":
                drawn = dataclasses.asdict(dist)
                yield f"{model}.{name}", drawn, "is drawn in gaussian mode only: null, or mode gaussian"
            elif dist.low < 0 or (name in POSITIVE and dist.low == 0):
                bound, sign = ("> 0", "positive") if name in POSITIVE else (">= 0", "non-negative")
                yield f"{model}.{name}.low", dist.low, f"must be {bound} (every drawn value must stay {sign})"


@dataclass(frozen=True)
class MixtureSchema:
    orca: float = spec(ge=0, le=1)
    sfm: float = spec(ge=0, le=1)
    linear: float = spec(ge=0, le=1)
    static: float = spec(ge=0, le=1)
    hsfm: float = spec(ge=0, le=1)


@dataclass(frozen=True)
class HsfmSchema:
    mass: float = spec(gt=0, unit="kg")
    tau: float = spec(gt=0, unit="s")
    a: float = spec(ge=0, unit="N")
    b: float = spec(gt=0, unit="m")
    a_wall: float = spec(ge=0, unit="N")
    b_wall: float = spec(gt=0, unit="m")
    k1: float = spec(ge=0)
    k2: float = spec(ge=0)
    k_o: float = spec(ge=0)
    k_d: float = spec(ge=0)
    alpha: float = spec(gt=0)
    k_lambda: float = spec(gt=0)
    max_substep: float = spec(gt=0, le=1, unit="s")


@dataclass(frozen=True)
class SfmSchema:
    relaxation_time: float = spec(gt=0, unit="s")
    goal_threshold: float = spec(ge=0, unit="m")
    social_factor: float = spec(ge=0)
    lambda_importance: float = spec(ge=0)
    gamma: float = spec(gt=0)
    n: float = spec(ge=0)
    n_prime: float = spec(ge=0)
    obstacle_factor: float = spec(ge=0)
    obstacle_sigma: float = spec(gt=0, unit="m")
    obstacle_threshold: float = spec(ge=0, unit="m")
    resolution: float = spec(gt=0, le=1000)
    stop_distance: float = spec(ge=0, unit="m")


@dataclass(frozen=True)
class HumansSchema:
    model: Literal["orca", "sfm", "hsfm", "linear", "static", "mixture"] = spec()
    mixture: MixtureSchema = spec()
    reactivity: float = spec(ge=0, le=1)
    sfm: SfmSchema = spec()
    hsfm: HsfmSchema = spec()

    def rules(self, root: Any) -> Iterator[Problem]:
        shares = dataclasses.astuple(self.mixture)
        if self.model == "mixture" and not math.isclose(sum(shares), 1.0, abs_tol=1e-9):
            yield "mixture", dataclasses.asdict(self.mixture), f"must sum to 1 (got {sum(shares):g})"


@dataclass(frozen=True)
class EnvSchema:
    scenario: Literal[
        "circle_crossing", "square_crossing", "parallel_traffic", "perpendicular_traffic", "corridor", "doorway"
    ] = spec()
    condition: str = spec(pattern=CONDITION)
    num_humans: int = spec(ge=0, le=1000)
    num_humans_min: int | None = spec(ge=0)
    robot_visible: bool = spec()
    time_step: float = spec(gt=0, unit="s")
    time_limit: float = spec(gt=0, unit="s")
    robot_radius: float = spec(gt=0, unit="m")
    robot_v_pref: float = spec(gt=0, unit="m/s")
    robot: RobotSchema = spec()
    sensor: SensorSchema = spec()
    human_radius: float = spec(gt=0, unit="m")
    human_v_pref: float = spec(gt=0, unit="m/s")
    circle_radius: float = spec(gt=0, unit="m")
    square_width: float = spec(gt=0, unit="m")
    passage_width: float = spec(gt=0, unit="m")
    discomfort_dist: float = spec(ge=0, unit="m")
    obstacles: list[list[list[float]]] = spec(unit="m")
    obstacle_points: int = spec(ge=0, le=1000)
    reward: RewardSchema = spec()
    orca: HumanOrcaSchema = spec()
    diversity: DiversitySchema = spec()
    humans: HumansSchema = spec()

    def rules(self, root: Any) -> Iterator[Problem]:
        if self.time_limit <= self.time_step:
            yield "time_limit", self.time_limit, f"must be > env.time_step ({self.time_step:g} s)"
        bad_count = self.num_humans_min is not None and self.num_humans_min > self.num_humans
        if bad_count:
            yield "num_humans_min", self.num_humans_min, f"must be <= env.num_humans ({self.num_humans})"
        from sgnav.sim.obstacles import check_polygon

        bad_geometry = False
        for i, polygon in enumerate(self.obstacles):
            try:
                check_polygon(polygon, i)
            except ValueError as err:
                bad_geometry = True
                yield f"obstacles.{i}", polygon, str(err).removeprefix(f"obstacle {i}: ")
        for key, value, problem in self._passage():
            bad_geometry = True
            yield key, value, problem
        if not bad_geometry and not bad_count:
            yield from crowd_fits(self, "num_humans")

    def _passage(self) -> Iterator[Problem]:
        """The scenario modules' geometry: a passage the robot fits through, inside the square."""
        if self.scenario in WALLED_SCENARIOS and self.passage_width <= 2 * self.robot_radius:
            yield "passage_width", self.passage_width, f"must be > 2 * robot_radius ({2 * self.robot_radius:g} m)"
        if self.scenario in ("parallel_traffic", "corridor", "doorway") and self.passage_width >= self.square_width:
            yield "passage_width", self.passage_width, f"must be < square_width ({self.square_width:g} m)"
        if self.scenario == "doorway" and self.passage_width >= 2 * self.circle_radius:
            yield (
                "passage_width",
                self.passage_width,
                (
                    f"must be < 2 * circle_radius ({2 * self.circle_radius:g} m): the humans start between the "
                    "gap's half-width and circle_radius from the wall"
                ),
            )


def crowd_fits(env: EnvSchema, key: str) -> Iterator[Problem]:
    """Whether CrowdNav's rejection sampler places ``env.num_humans`` in the scene of the first
    PLACEMENT_SEEDS scenarios (what the run would find out later, mid-way), and whether those starts and
    goals, and the robot's, keep clear of the obstacles."""
    from sgnav.sim.config import crowdnav_config
    from sgnav.sim.obstacles import clearance
    from sgnav.sim.scenarios import generate_scenes

    sim = crowdnav_config(env)
    try:
        scenes = generate_scenes(
            env.scenario, range(PLACEMENT_SEEDS), env.num_humans, sim.scene, sim.diversity, sim.orca
        )
    except ValueError as err:
        size = {
            "circle_crossing": f"circle_radius {env.circle_radius:g} m",
            "square_crossing": f"square_width {env.square_width:g} m",
        }.get(
            env.scenario,
            f"circle_radius {env.circle_radius:g} m, square_width {env.square_width:g} m, "
            f"passage_width {env.passage_width:g} m",
        )
        yield key, env.num_humans, f"does not fit the {env.scenario} scene ({size}; {err})"
        return
    if not sim.scene.obstacles:
        return
    robot = clearance(np.array([sim.scene.robot_start, sim.scene.robot_goal]), sim.scene.obstacles)
    if (robot < env.robot_radius).any():
        yield (
            "obstacles",
            env.obstacles,
            "the robot's start or goal is within robot_radius of an obstacle (the scenario's walls included)",
        )
    radius = scenes.attributes.radius[..., None].repeat(2, -1).reshape(-1)
    points = np.stack([scenes.human_pos, scenes.human_goal], -2).reshape(-1, 2)
    if (clearance(points, sim.scene.obstacles) < radius).any():
        yield (
            "obstacles",
            env.obstacles,
            f"a human of the first {PLACEMENT_SEEDS} scenarios starts or ends in an obstacle",
        )


@dataclass(frozen=True)
class ValueNetSchema:
    mlp1: list[int] = spec(ge=1, nonempty=True)
    mlp2: list[int] = spec(ge=1, nonempty=True)
    attention: list[int] = spec(ge=1, nonempty=True)
    mlp3: list[int] = spec(ge=1, nonempty=True)
    global_state: bool = spec()


@dataclass(frozen=True)
class LocalMapSchema:
    cells: int = spec(ge=1)
    cell_size: float = spec(gt=0, unit="m")
    channels: Literal[3] = spec()


@dataclass(frozen=True)
class LookaheadSchema:
    gamma: float = spec(gt=0, le=1)
    reward_scale: float = spec(gt=0)
    query_env: bool = spec()


@dataclass(frozen=True)
class PolicySchema:
    name: str = spec()
    safety_space: float | None = spec(ge=0, unit="m")
    obstacle_nodes: bool | None = spec()
    history: int | None = spec(ge=1)
    option_period: int | None = spec(ge=1)
    subgoal_distance: float | None = spec(gt=0, unit="m")
    embed_dim: int | None = spec(ge=1)
    hidden_dim: int | None = spec(ge=1)
    head_sizes: list[int] | None = spec(ge=1, nonempty=True)
    demo_frames: int | None = spec(ge=0)
    goal_shaping: float | None = spec(ge=0)
    gamma_l: float | None = spec(ge=0, le=1)
    total_frames: int | None = spec(ge=1)
    eps_fraction: float | None = spec(ge=0, le=1)
    value_net: ValueNetSchema | None = spec()
    local_map: LocalMapSchema | None = spec()
    lookahead: LookaheadSchema | None = spec()

    def rules(self, root: Any) -> Iterator[Problem]:
        from sgnav.policies import available_policies

        if self.name not in REQUIRED or self.name not in available_policies():
            yield "name", self.name, f"must be one of {', '.join(available_policies())}"
            return
        for key in REQUIRED[self.name]:
            if getattr(self, key) is None:
                yield key, None, f"must be set for policy {self.name}"
        if self.obstacle_nodes and not learns(self.name):
            learned = ", ".join(name for name in available_policies() if learns(name))
            yield "obstacle_nodes", True, f"is for the learned networks ({learned}): null"


@dataclass(frozen=True)
class LoggerSchema:
    backend: Literal["csv", "wandb", "none"] = spec()
    project: str = spec(pattern=r"[A-Za-z0-9_.\-]+")
    mode: Literal["offline", "online", "disabled"] = spec()


@dataclass(frozen=True)
class ImitationSchema:
    episodes: int = spec(ge=1)
    safety_space: float = spec(ge=0, unit="m")
    epochs: int = spec(ge=1)
    lr: float = spec(gt=0)
    momentum: float = spec(ge=0, lt=1)
    batch_size: int = spec(ge=1)


@dataclass(frozen=True)
class ValueTrainSchema:
    total_frames: int = spec(ge=1)
    eps_fraction: float = spec(ge=0, le=1)
    lr: float = spec(gt=0)
    momentum: float = spec(ge=0, lt=1)
    updates_per_batch: int = spec(ge=1)
    target_update_frames: int = spec(ge=1)
    val_interval_frames: int = spec(ge=1)
    val_episodes: int = spec(ge=1, le=VAL_SEEDS)


@dataclass(frozen=True)
class TrainSchema:
    out: str = spec()
    resume: str | None = spec()
    save_buffers: bool = spec()
    time_budget_min: float | None = spec(gt=0, unit="min")
    total_frames: int = spec(ge=1)
    collector: Literal["sync", "async"] = spec()
    num_envs: int = spec(ge=1)
    steps_per_batch: int = spec(ge=1)
    buffer_size: int = spec(ge=1)
    batch_size: int = spec(ge=1)
    warmup_frames: int = spec(ge=0)
    updates_per_batch: int = spec(ge=1)
    lr: float = spec(gt=0)
    lr_end: float | None = spec(gt=0)
    gamma_l: float | None = spec(ge=0, le=1)
    gamma_h: float = spec(ge=0, le=1)
    alpha: float = spec(ge=0)
    tau: float = spec(gt=0, le=1)
    double_dqn: bool = spec()
    demo_weight: float = spec(ge=0)
    demo_margin: float = spec(ge=0)
    demo_updates: int = spec(ge=0)
    demo_ratio: float = spec(ge=0, le=1)
    grad_clip: float | None = spec(gt=0)
    eps_start: float = spec(ge=0, le=1)
    eps_end: float = spec(ge=0, le=1)
    eps_fraction: float = spec(ge=0, le=1)
    val_interval_frames: int = spec(ge=1)
    val_episodes: int = spec(ge=1, le=VAL_SEEDS)
    select_margin: float = spec(ge=0, le=1)
    success_window: int = spec(ge=1)
    threads: int = spec(ge=1)
    val_threads: int | None = spec(ge=1)
    parallel_levels: bool = spec()
    snapshots: bool = spec()
    progress: bool = spec()
    imitation: ImitationSchema = spec()
    value: ValueTrainSchema = spec()

    def rules(self, root: Any) -> Iterator[Problem]:
        if self.batch_size > self.buffer_size:
            yield "batch_size", self.batch_size, f"must be <= train.buffer_size ({self.buffer_size})"
        if self.warmup_frames >= self.total_frames:
            yield (
                "warmup_frames",
                self.warmup_frames,
                f"must be < train.total_frames ({self.total_frames}), or nothing learns",
            )
        if self.resume is not None and not Path(self.resume).is_file():
            yield "resume", self.resume, "must be an existing checkpoint file"
        if not HYDRA_RUNTIME.search(self.out):  # Hydra makes that folder itself
            yield from writable("out", self.out)


@dataclass(frozen=True)
class Table1Schema:
    """The keys the Table 1 sweeps (``experiments/sweeps/table1*.yaml``) add to the eval config."""

    seed: int = spec(ge=0, le=SEED_MAX)
    train: str = spec(pattern=CONDITION)
    run: str = spec(pattern=r"[A-Za-z0-9_.\-]+")
    checkpoint: str = spec()


@dataclass(frozen=True)
class EvalSchema:
    episodes: int = spec(ge=1)
    seed: int = spec(ge=0, le=SEED_MAX)
    num_envs: int = spec(ge=1)
    gamma: float = spec(gt=0, le=1)
    out: str = spec()
    progress: bool = spec()
    threads: int | None = spec(ge=1)
    method: str | None = spec(pattern=r"[A-Za-z0-9_]+")

    def rules(self, root: Any) -> Iterator[Problem]:
        if self.seed + self.episodes - 1 > SEED_MAX:
            yield "episodes", self.episodes, f"must keep eval.seed + episodes - 1 <= {SEED_MAX} (scenario seeds)"
        yield from writable("out", self.out)


@dataclass(frozen=True)
class BenchCrowdSchema:
    num_humans: int = spec(ge=0, le=1000)
    circle_radius: float = spec(gt=0, unit="m")

    def rules(self, root: Any) -> Iterator[Problem]:
        env = dataclasses.replace(root.env, scenario="circle_crossing", **dataclasses.asdict(self))
        yield from crowd_fits(env, "num_humans")


@dataclass(frozen=True)
class BenchSchema:
    num_envs: list[int] = spec(ge=1, nonempty=True)
    torch_num_envs: list[int] = spec(ge=1)
    backends: list[Literal["numba", "torch"]] = spec(nonempty=True)
    crowds: list[BenchCrowdSchema] = spec()  # [] skips the simulator measurements
    action: int = spec(ge=0, le=80)
    min_seconds: float = spec(gt=0, unit="s")
    warmup_steps: int = spec(ge=0)
    reference: bool = spec()
    reference_seconds: float = spec(gt=0, unit="s")
    threads: int | None = spec(ge=1)
    profile: bool = spec()
    overhead_envs: int = spec(ge=0)
    overhead_resets: int = spec(ge=1)
    rvo2_scenes: int = spec(ge=0)
    profile_steps: int = spec(ge=1)
    policies: list[Literal["sg_hdrl", "sg_hdrl_l", "lm_sarl", "sarl"]] = spec()
    policy_batches: list[int] = spec(ge=1)
    latency_repeats: int = spec(ge=1)
    update_repeats: int = spec(ge=0)
    train_minutes: float = spec(ge=0, unit="min")
    train_collectors: list[Literal["sync", "async"]] = spec()
    train_parallel_levels: list[bool] = spec()
    bridge_messages: int = spec(ge=0)
    scenes: list[str] = spec()
    scene_num_envs: list[int] = spec(ge=1)
    scene_rounds: int = spec(ge=1)
    scene_round_seconds: float = spec(gt=0, unit="s")

    def rules(self, root: Any) -> Iterator[Problem]:
        from sgnav._conf import CONF_DIR

        for i, scene in enumerate(self.scenes):
            if not (Path(CONF_DIR) / "env" / f"{scene}.yaml").is_file():
                yield f"scenes.{i}", scene, "must name a conf/env option"
        if self.overhead_envs and self.overhead_resets > self.overhead_envs:
            yield "overhead_resets", self.overhead_resets, f"must be <= bench.overhead_envs ({self.overhead_envs})"


@dataclass(frozen=True)
class TlsSchema:
    enabled: bool = spec()
    certs: str = spec()
    identity: str | None = spec(pattern=r"[a-z0-9_]+")


@dataclass(frozen=True)
class ZenohSchema:
    config_file: str | None = spec()
    endpoint: str = spec(pattern=r"(tcp|udp|tls|quic|ws|unixsock-stream)/\S+")
    lease_ms: int = spec(ge=1, unit="ms")
    connect_timeout_ms: int = spec(ge=1, unit="ms")
    accept_untyped: bool = spec()
    tls: TlsSchema = spec()

    def rules(self, root: Any) -> Iterator[Problem]:
        if self.config_file is not None and not Path(self.config_file).is_file():
            yield "config_file", self.config_file, "must be an existing Zenoh JSON5 file"
        if self.tls.enabled and self.config_file is None and not self.endpoint.startswith("tls/"):
            yield "endpoint", self.endpoint, "must be a tls/HOST:PORT endpoint with tls.enabled"


@dataclass(frozen=True)
class ClockSchema:
    time_scale: float = spec(gt=0)
    output_hz: float = spec(gt=0, unit="Hz")
    state_hz: float = spec(gt=0, unit="Hz")
    physics_hz: float = spec(gt=0, unit="Hz")
    heartbeat_hz: float = spec(gt=0, unit="Hz")
    status_hz: float = spec(ge=0, unit="Hz")
    start_timeout: float = spec(gt=0, unit="s")


@dataclass(frozen=True)
class SafetySchema:
    cmd_timeout: float = spec(gt=0, unit="s")
    state_timeout: float = spec(gt=0, unit="s")
    neighbour_timeout: float = spec(gt=0, unit="s")
    heartbeat_timeout: float = spec(gt=0, unit="s")
    max_speed: float = spec(gt=0, unit="m/s")
    max_accel: float = spec(gt=0, unit="m/s^2")
    release_hold: float = spec(ge=0, unit="s")


@dataclass(frozen=True)
class WorldSchema:
    noise_std: float = spec(ge=0, unit="m")
    latency: float = spec(ge=0, unit="s")
    freeze_car: str | None = spec(pattern=r"[a-z0-9_]+")
    freeze_at: float | None = spec(ge=0, unit="s")
    autopilot_car: str | None = spec(pattern=r"[a-z0-9_]+")
    autopilot_url: str | None = spec(pattern=r"(udpin|udp|tcpin):\S+:\d+")
    autopilot_timeout: float = spec(gt=0, unit="s")

    def rules(self, root: Any) -> Iterator[Problem]:
        if (self.freeze_car is None) != (self.freeze_at is None):
            yield "freeze_at", self.freeze_at, "must be set together with world.freeze_car (both or neither)"
        if (self.autopilot_car is None) != (self.autopilot_url is None):
            yield "autopilot_url", self.autopilot_url, "must be set together with world.autopilot_car (both or neither)"


@dataclass(frozen=True)
class CarCommandSchema:
    frame: Literal["map", "base_link"] = spec()
    message: Literal["twist_stamped", "twist"] = spec()

    def rules(self, root: Any) -> Iterator[Problem]:
        if self.message == "twist" and self.frame != "base_link":
            yield "frame", self.frame, "must be base_link for a plain Twist (it has no frame_id)"


@dataclass(frozen=True)
class CommandsSchema:
    frame: Literal["map", "base_link"] = spec()
    message: Literal["twist_stamped", "twist"] = spec()
    per_car: dict[str, CarCommandSchema] = spec(pattern=r"[a-z0-9_]+")

    def rules(self, root: Any) -> Iterator[Problem]:
        if self.message == "twist" and self.frame != "base_link":
            yield "frame", self.frame, "must be base_link for a plain Twist (it has no frame_id)"


@dataclass(frozen=True)
class MavlinkSchema:
    url: str = spec(pattern=r"(udpin|udpout|udp|tcp|tcpin):\S+:\d+|/dev/\S+")
    baud: int = spec(ge=1)
    frame: Literal["local_ned", "body_ned"] = spec()
    target_system: int = spec(ge=1, le=255)
    target_component: int = spec(ge=0, le=255)
    source_system: int = spec(ge=1, le=255)
    source_component: int = spec(ge=0, le=255)


@dataclass(frozen=True)
class Ros2OutputSchema:
    key: str = spec(pattern=r"[A-Za-z0-9_/{}]+")
    message: Literal["twist", "twist_stamped"] = spec()


@dataclass(frozen=True)
class DriverSchema:
    output: Literal["mavlink", "ros2"] = spec()
    rate_hz: float = spec(ge=10, le=1000, unit="Hz")
    mavlink: MavlinkSchema = spec()
    ros2: Ros2OutputSchema = spec()


@dataclass(frozen=True)
class Ros2Schema:
    transport: Literal["zenoh_bridge", "rmw_zenoh"] = spec()
    domain: int = spec(ge=0, le=232)
    node: str = spec(pattern=r"[A-Za-z][A-Za-z0-9_]*")


@dataclass(frozen=True)
class MocapSchema:
    pose_key: str = spec(pattern=r"[A-Za-z0-9_/]*\{car\}[A-Za-z0-9_/]*")
    frame_id: str = spec(pattern=r"[A-Za-z0-9_/]+")
    stale_timeout: float = spec(gt=0, unit="s")
    max_speed: float = spec(gt=0, unit="m/s")
    reacquire_after: int = spec(ge=1)
    velocity_cutoff_hz: float = spec(gt=0, unit="Hz")


@dataclass(frozen=True)
class GcsSchema:
    host: str = spec()
    port: int = spec(ge=0, le=65535)
    rate_hz: float = spec(gt=0, le=100, unit="Hz")
    trail: int = spec(ge=1)


@dataclass(frozen=True)
class EstopSchema:
    value: bool = spec()
    fleet: bool = spec()


@dataclass(frozen=True)
class SilSchema:
    timeout: float = spec(gt=0, unit="s")
    stop_grace: float = spec(gt=0, unit="s")
    driver: Literal["none", "mavlink"] = spec()
    recorder: bool = spec()
    compare: bool = spec()
    track_tolerance: float = spec(gt=0, unit="m")


def writable(key: str, path: str) -> Iterator[Problem]:
    """Whether ``path`` is a folder this process can create or write into (checked without writing)."""
    p = Path(path).absolute()
    parent = p
    while not parent.exists():
        parent = parent.parent
    if parent == p and not p.is_dir():
        yield key, path, "must be a folder, not a file"
    elif not parent.is_dir():
        yield key, path, f"cannot be created: {str(parent)!r} is a file"
    elif not os.access(parent, os.W_OK | os.X_OK):
        yield key, path, f"cannot be written: {str(parent)!r} is not writable"


def device_problems(device: str) -> Iterator[Problem]:
    """``device`` is a torch device this machine has."""
    import torch

    try:
        dev = torch.device(device)
    except (RuntimeError, ValueError):
        yield "device", device, "must be a torch device such as cpu, cuda or cuda:1"
        return
    if dev.type == "cuda" and not torch.cuda.is_available():
        yield "device", device, "must be cpu here: torch sees no CUDA device"
    elif dev.type not in ("cpu", "cuda"):
        yield "device", device, "must be cpu or cuda[:index]"


def learns(policy: str) -> bool:
    """Whether ``policy`` is learned (it trains, and runs from a checkpoint)."""
    from sgnav.policies import available_policies, get_policy

    return policy in available_policies() and get_policy(policy).needs_checkpoint


def obstacle_node_problems(policy: PolicySchema, env: EnvSchema) -> Iterator[Problem]:
    """``policy.obstacle_nodes`` reads the env's obstacle points, so the env must give some."""
    if policy.obstacle_nodes and not env.obstacle_points:
        yield "policy.obstacle_nodes", True, "reads env.obstacle_points: set env.obstacle_points > 0 (e.g. 4)"


def checkpoint_problems(policy: str, checkpoint: str | None) -> Iterator[Problem]:
    """A learned policy needs an existing checkpoint file."""
    if learns(policy) and checkpoint is None:
        yield "checkpoint", None, f"must be set: policy {policy} needs checkpoint=PATH"
    elif checkpoint is not None and not Path(checkpoint).is_file():
        yield "checkpoint", checkpoint, "must be an existing checkpoint file"


@dataclass(frozen=True)
class TrainConfig:
    """``python -m sgnav.train`` (conf/config.yaml)."""

    seed: int = spec(ge=0, le=SEED_MAX)
    device: str = spec()
    env: EnvSchema = spec()
    policy: PolicySchema = spec()
    logger: LoggerSchema = spec()
    train: TrainSchema = spec()

    def rules(self, root: Any) -> Iterator[Problem]:
        if not learns(self.policy.name):
            yield "policy.name", self.policy.name, "must be a learned policy (one that runs from a checkpoint)"
        if self.policy.name in ("sg_hdrl", "sg_hdrl_l") and self.train.gamma_l is None:
            yield "train.gamma_l", None, f"must be set: policy {self.policy.name} learns with a per-step discount"
        yield from obstacle_node_problems(self.policy, self.env)
        yield from device_problems(self.device)


@dataclass(frozen=True)
class EvalConfig:
    """``python -m sgnav.eval`` (conf/eval.yaml; the Table 1 sweeps add ``table1``)."""

    checkpoint: str | None = spec()
    device: str = spec()
    env: EnvSchema = spec()
    policy: PolicySchema = spec()
    eval: EvalSchema = spec()
    table1: Table1Schema | None = None

    def rules(self, root: Any) -> Iterator[Problem]:
        yield from checkpoint_problems(self.policy.name, self.checkpoint)
        yield from obstacle_node_problems(self.policy, self.env)
        yield from device_problems(self.device)


@dataclass(frozen=True)
class BenchConfig:
    """``python -m sgnav.bench`` (conf/bench.yaml)."""

    env: EnvSchema = spec()
    bench: BenchSchema = spec()


@dataclass(frozen=True)
class BridgeConfig:
    """``python -m sgnav.bridge`` (conf/bridge.yaml)."""

    role: Literal["router", "world", "robot", "orca", "driver", "mocap", "recorder", "gcs", "estop", "sil"] = spec()
    car_id: str = spec(pattern=r"[a-z0-9_]+")
    checkpoint: str | None = spec()
    seed: int = spec(ge=0, le=SEED_MAX)
    out: str = spec()
    device: str = spec()
    env: EnvSchema = spec()
    policy: PolicySchema = spec()
    zenoh: ZenohSchema = spec()
    commands: CommandsSchema = spec()
    driver: DriverSchema = spec()
    mocap: MocapSchema = spec()
    ros2: Ros2Schema = spec()
    clock: ClockSchema = spec()
    safety: SafetySchema = spec()
    world: WorldSchema = spec()
    gcs: GcsSchema = spec()
    estop: EstopSchema = spec()
    sil: SilSchema = spec()

    def rules(self, root: Any) -> Iterator[Problem]:
        # The robot sends a command every env.time_step and the world a state every 1 / state_hz (sim s).
        if self.safety.cmd_timeout <= self.env.time_step:
            yield (
                "safety.cmd_timeout",
                self.safety.cmd_timeout,
                (f"must be > env.time_step ({self.env.time_step:g} s), the robot's command period, or cars never move"),
            )
        if self.safety.state_timeout <= 1 / self.clock.state_hz:
            yield (
                "safety.state_timeout",
                self.safety.state_timeout,
                (f"must be > 1 / clock.state_hz ({1 / self.clock.state_hz:g} s), the state period"),
            )
        if self.env.obstacle_points:
            yield (
                "env.obstacle_points",
                self.env.obstacle_points,
                "the bridge's robot observes the cars only (the fleet publishes car states, no obstacle points): 0",
            )
        if self.env.humans.model != "orca":
            yield "env.humans.model", self.env.humans.model, "the bridge's simulated cars run ORCA only: leave it orca"
        if self.env.humans.reactivity != 1:
            yield (
                "env.humans.reactivity",
                self.env.humans.reactivity,
                "the bridge's cars all see the robot or none does: 1",
            )
        if self.env.num_humans_min is not None:
            yield (
                "env.num_humans_min",
                self.env.num_humans_min,
                "the bridge's fleet has one car per human, the same every episode: leave it null",
            )
        from sgnav.sim.config import sensor_config

        if not sensor_config(self.env.sensor).exact:
            yield (
                "env.sensor",
                dataclasses.asdict(self.env.sensor),
                "the bridge's robot sees every car by motion capture: leave the defaults",
            )
        if self.env.sensor.lidar.beams:
            yield "env.sensor.lidar.beams", self.env.sensor.lidar.beams, "the bridge has no LiDAR: leave it 0"
        if self.env.robot.kinematics != "holonomic":
            yield (
                "env.robot.kinematics",
                self.env.robot.kinematics,
                "the bridge drives omnidirectional cars, whose cmd_vel is a holonomic velocity: holonomic",
            )
        if self.role in ("robot", "sil"):
            yield from checkpoint_problems(self.policy.name, self.checkpoint)
        yield from writable("out", self.out)
        yield from device_problems(self.device)


SCHEMAS: dict[str, type] = {"train": TrainConfig, "eval": EvalConfig, "bench": BenchConfig, "bridge": BridgeConfig}
"""The top-level schema of each CLI, by the name its Hydra callback is given."""

GROUPS = ("env", "policy", "logger", "experiment")
"""Config groups: ``group=option`` overrides pick a file, they are not keys."""
