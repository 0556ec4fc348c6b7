"""The simulated task's configuration: time, robot, scene geometry, reward, the humans' ORCA and diversity."""

from __future__ import annotations

from dataclasses import dataclass, field

from sgnav.sim.humans import DiversityConfig
from sgnav.sim.orca import OrcaConfig
from sgnav.sim.rewards import RewardConfig
from sgnav.sim.scenarios import ScenarioConfig

__all__ = ["CrowdNavConfig", "DiversityConfig", "OrcaConfig", "RewardConfig", "ScenarioConfig"]


@dataclass(frozen=True)
class CrowdNavConfig:
    """Everything that defines the simulated task; defaults are CrowdNav's env.config and paper Eq. 8."""

    time_step: float = 0.25
    time_limit: float = 25.0
    robot_v_pref: float = 1.0
    speed_samples: int = 5
    rotation_samples: int = 16
    scene: ScenarioConfig = field(default_factory=ScenarioConfig)
    reward: RewardConfig = field(default_factory=RewardConfig)
    orca: OrcaConfig = field(default_factory=OrcaConfig)
    diversity: DiversityConfig = field(default_factory=DiversityConfig)
