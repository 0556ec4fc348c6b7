"""The episode generators: CrowdNav's (circle and square crossing), seeded per episode, and the
scenario modules' (``sgnav.sim.scenes``: parallel and perpendicular traffic, a corridor, a doorway).

CrowdSim re-seeds numpy's global Mersenne Twister with ``offset + case_index`` at every reset
and then rejection-samples the humans one after another. Here every episode runs that loop on its
own stream, equal to ``numpy.random.RandomState(seed)``'s (``sgnav.sim.scene_kernel``, compiled,
episodes in parallel), so episode ``seed`` is the scene CrowdNav builds for that seed (test case k of
CrowdNav = seed 1000 + k) whatever the batch size, the other episodes or the order in which
environments finish. The scenario modules' crowds come from their own per-episode generator
(``sgnav.sim.scenes.placement``) and their walls are part of the scene's obstacles (``with_walls``).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import asdict, dataclass, replace

import numpy as np

from sgnav.sim.human_models import STATIC, HumanModelConfig, draw_models
from sgnav.sim.humans import (
    UNIFORM_RADIUS,
    UNIFORM_V_PREF,
    DiversityConfig,
    HumanAttributes,
    human_attributes,
    spread_parameters,
)
from sgnav.sim.orca import OrcaConfig
from sgnav.sim.scene_kernel import CIRCLE, SQUARE, place_humans, salted_uniforms
from sgnav.sim.scenes import MODULES
from sgnav.sim.scenes.layout import Geometry
from sgnav.sim.scenes.placement import place_crowd
from sgnav.sim.threads import keep_torch_threads

CROWDNAV_SCENARIOS = ("circle_crossing", "square_crossing")
SCENARIOS = (*CROWDNAV_SCENARIOS, *MODULES)


@dataclass(frozen=True)
class ScenarioConfig:
    """Geometry of the episode generators (CrowdNav's env.config defaults; lengths in m, speeds in m/s)."""

    circle_radius: float = 4.0
    square_width: float = 10.0
    passage_width: float = 3.0
    """A lane's or a corridor's width, a doorway's gap (m; ``sgnav.sim.scenes.layout.Geometry``)."""
    human_radius: float = 0.3
    human_v_pref: float = 1.0
    robot_radius: float = 0.3
    robot_start: tuple[float, float] = (0.0, -4.0)
    robot_goal: tuple[float, float] = (0.0, 4.0)
    discomfort_dist: float = 0.2
    max_tries_per_human: int = 20_000
    obstacles: tuple[tuple[tuple[float, float], ...], ...] = ()
    """Static polygons of the scene (m), as RVO2's ``addObstacle`` takes them (``sgnav.sim.obstacles``):
    the scenario's walls first (``with_walls``), then any others."""
    num_humans_min: int | None = None
    """The fewest humans of an episode: each draws its count uniformly from ``num_humans_min`` ..
    ``num_humans`` (from its own stream of the scenario seed) and the others are padding (:func:`park`).
    None: every episode has ``num_humans``."""

    def geometry(self) -> Geometry:
        """The lengths the scenario modules read."""
        return Geometry(self.circle_radius, self.square_width, self.passage_width)


@dataclass(frozen=True)
class Scenes:
    """Start and goal positions of the humans of E episodes, [E, N, 2] (m), float64, their attributes,
    each human's model code [E, N] (``sgnav.sim.human_models.MODELS``), whether it sees the robot [E, N],
    whether it takes part in the episode [E, N] (False: padding, :func:`park`) and, where some human may
    follow them, each human's social force (``SfmConfig.params()`` order) [E, N, 12] and headed social
    force (``HsfmConfig.params()``) [E, N, 13] parameters (None where no human follows the model)."""

    human_pos: np.ndarray
    human_goal: np.ndarray
    attributes: HumanAttributes
    model: np.ndarray
    sees_robot: np.ndarray
    present: np.ndarray
    sfm_params: np.ndarray | None = None
    hsfm_params: np.ndarray | None = None

    def take(self, rows: np.ndarray) -> Scenes:
        """The episodes ``rows`` of these scenes."""
        return Scenes(
            self.human_pos[rows], self.human_goal[rows], self.attributes.take(rows), self.model[rows],
            self.sees_robot[rows], self.present[rows],
            None if self.sfm_params is None else self.sfm_params[rows],
            None if self.hsfm_params is None else self.hsfm_params[rows],
        )  # fmt: skip


# The stream of the episodes' crowd sizes: RandomState([seed, COUNT_SALT]).
COUNT_SALT = 0xC0047
# Where padding humans stand: PARK + j * PARK_SPACING along x for human j (m), farther from the scene and
# from each other than any ORCA neighbour distance, social force or sensor reaches.
PARK = np.array([1.0e4, 1.0e4])
PARK_SPACING = 1.0e3


def crowd_sizes(seeds: np.ndarray, num_humans: int, num_humans_min: int | None) -> np.ndarray:
    """Each episode's count of humans [E] (int64), uniform in ``num_humans_min`` .. ``num_humans``."""
    if num_humans_min is None:
        return np.full(len(seeds), num_humans, dtype=np.int64)
    if isinstance(num_humans_min, bool) or not 0 <= num_humans_min <= num_humans:
        raise ValueError(f"num_humans_min must be an integer in [0, num_humans={num_humans}], got {num_humans_min!r}")
    u = np.empty((len(seeds), 1))
    if len(seeds):
        keep_torch_threads(salted_uniforms, np.asarray(seeds, dtype=np.int64), COUNT_SALT, u)
    span = num_humans - num_humans_min + 1
    return num_humans_min + np.minimum((u[:, 0] * span).astype(np.int64), span - 1)


def park(pos: np.ndarray, goal: np.ndarray, model: np.ndarray, present: np.ndarray) -> None:
    """Make the humans not ``present`` [E, N] padding, in place: each stands still at its own place far
    from everything (start = goal, the static model), so that it moves nothing and nothing sees it."""
    spot = PARK + PARK_SPACING * np.arange(pos.shape[1])[:, None] * np.array([1.0, 0.0])
    absent = ~present
    pos[absent] = goal[absent] = np.broadcast_to(spot, pos.shape)[absent]
    model[absent] = STATIC


def generate_scenes(
    scenario: str,
    seeds: Sequence[int],
    num_humans: int,
    cfg: ScenarioConfig = ScenarioConfig(),
    diversity: DiversityConfig = DiversityConfig(),
    orca: OrcaConfig = OrcaConfig(),
    humans: HumanModelConfig = HumanModelConfig(),
) -> Scenes:
    """Sample the humans of one episode per seed exactly as CrowdNav's CrowdSim does.

    A scenario module's crowd (``sgnav.sim.scenes``) is drawn from its own per-episode generator, clear
    of the scene's obstacles; CrowdNav's two keep CrowdNav's draws and do not look at obstacles (the
    config schema refuses obstacles on their starts and goals).

    Args:
        scenario: one of ``SCENARIOS``; a scenario with walls needs them in ``cfg`` (``with_walls``).
        seeds: one scenario seed per episode (CrowdNav: val 0 + i, test 1000 + i, train 2000 + i).
        num_humans: humans per episode (>= 0).
        cfg: geometry of the scene.
        diversity: how the humans' attributes vary. ``uniform`` draws v_pref and radius from the episode's
            stream before each human is placed, as CrowdNav's ``randomize_attributes``; ``gaussian`` draws
            them from their own per-seed stream (``sgnav.sim.humans``). Placement uses each human's own
            radius (spacing) and v_pref (start noise), as CrowdNav does.
        orca: the humans' ORCA parameters; its time_horizon and neighbor_dist are theirs when ``diversity``
            does not draw them.
        humans: which model each human follows and whether it sees the robot (drawn per episode), and
            the social force models' parameters (per human where ``diversity`` spreads them).

    Returns:
        human start and goal positions [E, num_humans, 2] (m), the humans' attributes, models and whether
        they see the robot [E, num_humans], the social force models' parameters [E, num_humans, K].
    """
    check_num_humans(num_humans)
    check_walls(scenario, cfg)
    seeds = np.asarray(list(seeds), dtype=np.int64).reshape(-1)
    if seeds.size and (seeds.min() < 0 or seeds.max() > 2**32 - 1):
        raise ValueError("scenario seeds must be in [0, 2**32 - 1], as numpy's RandomState requires")
    attrs = human_attributes(
        seeds, num_humans, diversity, cfg.human_v_pref, cfg.human_radius, orca.time_horizon, orca.neighbor_dist
    )
    if scenario in MODULES:
        crowd = place_crowd(
            MODULES[scenario], seeds, num_humans, cfg.geometry(), cfg.obstacles,
            (cfg.robot_start, cfg.robot_goal, cfg.robot_radius), attrs.v_pref, attrs.radius,
            (UNIFORM_V_PREF, UNIFORM_RADIUS) if diversity.mode == "uniform" else None,
            cfg.discomfort_dist, cfg.max_tries_per_human,
        )  # fmt: skip
        pos, goal, failed = crowd.pos, crowd.goal, crowd.failed
    else:
        pos, goal, failed = _crowdnav_scenes(scenario, seeds, num_humans, cfg, diversity, attrs)
    if failed.any():
        h = int(failed[failed > 0][0])
        raise ValueError(
            f"could not place human {h} of num_humans={num_humans} in {scenario} after "
            f"{cfg.max_tries_per_human} tries: too many humans for the scene"
        )
    model, sees_robot = draw_models(seeds, num_humans, humans)
    # The first k humans of a crowd placed human after human are a crowd of k.
    present = np.arange(num_humans) < crowd_sizes(seeds, num_humans, cfg.num_humans_min)[:, None]
    park(pos, goal, model, present)
    sfm, hsfm = (
        spread_parameters(seeds, num_humans, diversity, name, asdict(getattr(humans, name)))
        if name in humans.uses
        else None
        for name in ("sfm", "hsfm")
    )
    return Scenes(pos, goal, attrs, model, sees_robot, present, sfm, hsfm)


def _crowdnav_scenes(
    scenario: str, seeds: np.ndarray, num_humans: int, cfg: ScenarioConfig, diversity: DiversityConfig,
    attrs: HumanAttributes,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:  # fmt: skip
    """CrowdNav's circle or square crossing, compiled (``sgnav.sim.scene_kernel``): pos, goal, failed."""
    e = seeds.size
    pos, goal = np.zeros((e, num_humans, 2)), np.zeros((e, num_humans, 2))
    failed = np.zeros(e, dtype=np.int64)
    robot = np.array([*cfg.robot_start, *cfg.robot_goal, cfg.robot_radius], dtype=np.float64)
    geometry = np.array(
        [cfg.circle_radius, cfg.square_width, cfg.discomfort_dist, *UNIFORM_V_PREF, *UNIFORM_RADIUS], dtype=np.float64
    )
    code = CIRCLE if scenario == "circle_crossing" else SQUARE
    if e:
        keep_torch_threads(
            place_humans, seeds, num_humans, code, diversity.mode == "uniform", attrs.v_pref, attrs.radius, robot,
            geometry, cfg.max_tries_per_human, pos, goal, failed,
        )  # fmt: skip
    return pos, goal, failed


def scenario_walls(scenario: str, cfg: ScenarioConfig) -> tuple[tuple[tuple[float, float], ...], ...]:
    """The walls of ``scenario`` for ``cfg``'s geometry (m; none for CrowdNav's scenarios)."""
    if scenario not in SCENARIOS:
        raise ValueError(f"unknown scenario {scenario!r}; expected one of {', '.join(SCENARIOS)}")
    if scenario not in MODULES:
        return ()
    return tuple(tuple((float(x), float(y)) for x, y in wall) for wall in MODULES[scenario].walls(cfg.geometry()))


def with_walls(scenario: str, cfg: ScenarioConfig) -> ScenarioConfig:
    """``cfg`` with ``scenario``'s walls first among its obstacles (``cfg`` itself if they are there)."""
    walls = scenario_walls(scenario, cfg)
    if cfg.obstacles[: len(walls)] == walls:
        return cfg
    return replace(cfg, obstacles=walls + tuple(cfg.obstacles))


def check_walls(scenario: str, cfg: ScenarioConfig) -> None:
    """Refuse a scene config without its scenario's walls: the humans, the robot and every policy that
    reads ``cfg.obstacles`` must see the same scene (``sgnav.sim.config.crowdnav_config`` adds them)."""
    if with_walls(scenario, cfg) is not cfg:
        raise ValueError(
            f"the scene config lacks the {scenario} walls: build it with sgnav.sim.scenarios.with_walls"
            f"({scenario!r}, cfg) (sgnav.sim.config.crowdnav_config does)"
        )


def check_num_humans(num_humans: object) -> int:
    """Validate a crowd size: a non-negative int (bools and floats are refused)."""
    if isinstance(num_humans, bool) or not isinstance(num_humans, (int, np.integer)) or num_humans < 0:
        raise ValueError(f"num_humans must be a non-negative integer, got {num_humans!r}")
    return int(num_humans)
