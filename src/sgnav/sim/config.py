"""The simulated task's configuration: time, robot, scene geometry, reward, the humans' ORCA and diversity."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

from sgnav.sim.drive import DriveConfig
from sgnav.sim.human_models import MODELS, HsfmConfig, HumanModelConfig, SfmConfig
from sgnav.sim.humans import (
    ATTRIBUTES,
    HSFM_SPREAD,
    SFM_SPREAD,
    DiversityConfig,
    HsfmSpread,
    SfmSpread,
    TruncatedGaussian,
)
from sgnav.sim.lidar import LidarConfig
from sgnav.sim.orca import OrcaConfig
from sgnav.sim.rewards import RewardConfig
from sgnav.sim.scenarios import ScenarioConfig, with_walls
from sgnav.sim.sensor import SensorConfig

__all__ = [
    "CrowdNavConfig", "crowdnav_config", "DiversityConfig", "DriveConfig", "HumanModelConfig", "OrcaConfig",
    "RewardConfig", "ScenarioConfig", "SensorConfig", "SfmConfig",
]  # fmt: skip


@dataclass(frozen=True)
class CrowdNavConfig:
    """Everything that defines the simulated task; defaults are CrowdNav's env.config and paper Eq. 8."""

    time_step: float = 0.25
    time_limit: float = 25.0
    robot_v_pref: float = 1.0
    speed_samples: int = 5
    rotation_samples: int = 16
    obstacle_points: int = 0
    """How many obstacle points the robot observes (``sgnav.sim.obstacle_points``; 0: none)."""
    scene: ScenarioConfig = field(default_factory=ScenarioConfig)
    reward: RewardConfig = field(default_factory=RewardConfig)
    orca: OrcaConfig = field(default_factory=OrcaConfig)
    diversity: DiversityConfig = field(default_factory=DiversityConfig)
    humans: HumanModelConfig = field(default_factory=HumanModelConfig)
    robot: DriveConfig = field(default_factory=DriveConfig)
    """The robot's kinematics (``sgnav.sim.drive``); its radius is the scene's, its top speed ``robot_v_pref``."""
    sensor: SensorConfig = field(default_factory=SensorConfig)
    """What the robot sees of the humans (``sgnav.sim.sensor``); by default everything, exactly."""


def crowdnav_config(env_cfg: Any) -> CrowdNavConfig:
    """The simulator configuration named by an ``env`` config group: its ``DictConfig`` (``conf/env/*.yaml``)
    or the validated ``sgnav.config.schema.EnvSchema``; read by attribute, so ``sim`` needs neither.
    The scene's obstacles are the scenario's walls, then ``env.obstacles``."""
    radius = float(env_cfg.circle_radius)
    scene = ScenarioConfig(
        circle_radius=radius,
        square_width=float(env_cfg.square_width),
        # Configs saved before the scenario modules existed have no passage.
        passage_width=float(getattr(env_cfg, "passage_width", ScenarioConfig.passage_width)),
        human_radius=float(env_cfg.human_radius),
        human_v_pref=float(env_cfg.human_v_pref),
        robot_radius=float(env_cfg.robot_radius),
        # CrowdNav places the robot on the circle in every scenario.
        robot_start=(0.0, -radius),
        robot_goal=(0.0, radius),
        discomfort_dist=float(env_cfg.discomfort_dist),
        # Configs saved before obstacles existed (older checkpoints) have none.
        obstacles=tuple(
            tuple((float(x), float(y)) for x, y in polygon) for polygon in getattr(env_cfg, "obstacles", None) or ()
        ),
        # Configs saved before crowd sizes per episode existed have a fixed count.
        num_humans_min=None if getattr(env_cfg, "num_humans_min", None) is None else int(env_cfg.num_humans_min),
    )
    scene = with_walls(str(env_cfg.scenario), scene)
    reward = RewardConfig(
        success_reward=float(env_cfg.reward.success),
        collision_penalty=float(env_cfg.reward.collision),
        discomfort_dist=float(env_cfg.discomfort_dist),
        discomfort_penalty_factor=float(env_cfg.reward.discomfort_factor),
    )
    orca = OrcaConfig(
        neighbor_dist=float(env_cfg.orca.neighbor_dist),
        max_neighbors=int(env_cfg.orca.max_neighbors),
        time_horizon=float(env_cfg.orca.time_horizon),
        radius_margin=float(env_cfg.orca.radius_margin),
        time_horizon_obst=float(getattr(env_cfg.orca, "time_horizon_obst", OrcaConfig.time_horizon_obst)),
    )
    div = env_cfg.diversity
    diversity = DiversityConfig(
        mode=str(div.mode),
        **{name: _gaussian(getattr(div, name)) for name in ATTRIBUTES},
        # Configs saved before the social force spreads existed (older checkpoints) have none.
        sfm=SfmSpread(**{n: _gaussian(getattr(getattr(div, "sfm", None), n, None)) for n in SFM_SPREAD}),
        hsfm=HsfmSpread(**{n: _gaussian(getattr(getattr(div, "hsfm", None), n, None)) for n in HSFM_SPREAD}),
    )
    # Configs saved before the human models existed (older checkpoints) have ORCA humans only.
    h = getattr(env_cfg, "humans", None)
    humans = HumanModelConfig()
    if h is not None:
        hsfm = getattr(h, "hsfm", None)  # configs saved before the headed model existed have none
        humans = HumanModelConfig(
            model=str(h.model),
            mixture=tuple(float(getattr(h.mixture, m, 0.0)) for m in MODELS),
            reactivity=float(h.reactivity),
            sfm=SfmConfig(**{name: float(getattr(h.sfm, name)) for name in SfmConfig.__dataclass_fields__}),
            hsfm=HsfmConfig()
            if hsfm is None
            else HsfmConfig(**{name: float(getattr(hsfm, name)) for name in HsfmConfig.__dataclass_fields__}),
        )
    return CrowdNavConfig(
        time_step=float(env_cfg.time_step),
        time_limit=float(env_cfg.time_limit),
        robot_v_pref=float(env_cfg.robot_v_pref),
        obstacle_points=int(getattr(env_cfg, "obstacle_points", 0) or 0),
        scene=scene,
        reward=reward,
        orca=orca,
        diversity=diversity,
        humans=humans,
        robot=drive_config(getattr(env_cfg, "robot", None)),
        sensor=sensor_config(getattr(env_cfg, "sensor", None)),
    )


def _gaussian(cfg: Any) -> TruncatedGaussian | None:
    """A ``{mean, std, low, high}`` block as a truncated Gaussian; None stays None."""
    if cfg is None:
        return None
    return TruncatedGaussian(*(float(getattr(cfg, k)) for k in ("mean", "std", "low", "high")))


def sensor_config(sensor_cfg: Any) -> SensorConfig:
    """The ``env.sensor`` block; configs saved before it existed see everything exactly."""
    if sensor_cfg is None:
        return SensorConfig()
    return SensorConfig(
        fov=float(sensor_cfg.fov),
        range=math.inf if sensor_cfg.range is None else float(sensor_cfg.range),
        occlusion=bool(sensor_cfg.occlusion),
        position_noise=float(sensor_cfg.position_noise),
        velocity_noise=float(sensor_cfg.velocity_noise),
        dropout=float(sensor_cfg.dropout),
        lidar=lidar_config(getattr(sensor_cfg, "lidar", None)),
    )


def lidar_config(lidar_cfg: Any) -> LidarConfig:
    """The ``env.sensor.lidar`` block; configs saved before it existed have no LiDAR."""
    if lidar_cfg is None:
        return LidarConfig()
    lengths = {name: float(getattr(lidar_cfg, name)) for name in ("fov", "range", "noise", "dropout")}
    return LidarConfig(beams=int(lidar_cfg.beams), **lengths)


def drive_config(robot_cfg: Any) -> DriveConfig:
    """The ``env.robot`` block's kinematics; configs saved before it existed (older checkpoints) have a
    holonomic robot."""
    if robot_cfg is None:
        return DriveConfig()
    return DriveConfig(
        kind=str(robot_cfg.kinematics),
        rotation_limit=float(robot_cfg.rotation_limit),
        wheel_base=float(robot_cfg.wheel_base),
    )


def check_kinematics(trained_env_cfg: Any, env_cfg: CrowdNavConfig, source: str) -> DriveConfig:
    """The kinematics a policy was trained with (its ``env`` config group, e.g. a checkpoint's), which
    must be the env's: an action index means another command on another robot. Raises ValueError naming
    ``source`` otherwise."""
    trained = drive_config(getattr(trained_env_cfg, "robot", None))
    if trained != env_cfg.robot:
        raise ValueError(
            f"{source} was trained for a {trained.kind} robot ({trained}), this env's is {env_cfg.robot.kind} "
            f"({env_cfg.robot}): set env.robot to the training's"
        )
    return trained
