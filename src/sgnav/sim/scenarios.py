"""CrowdNav's episode generators (circle and square crossing), seeded per episode.

CrowdSim re-seeds numpy's global Mersenne Twister with ``offset + case_index`` at every reset
and then rejection-samples the humans one after another. Here every episode gets its own
``numpy.random.RandomState(seed)``, which yields the very same stream, so episode ``seed`` is the
scene CrowdNav builds for that seed (test case k of CrowdNav = seed 1000 + k) whatever the batch
size, the other episodes or the order in which environments finish. The rejection loop runs over
humans and retry rounds, vectorised over episodes: no Python loop over episodes except the one
that creates each episode's generator.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from functools import partial

import numpy as np

from sgnav.sim.humans import UNIFORM_RADIUS, UNIFORM_V_PREF, DiversityConfig, HumanAttributes, human_attributes

SCENARIOS = ("circle_crossing", "square_crossing")

_CANDIDATES_PER_ROUND = 8


@dataclass(frozen=True)
class ScenarioConfig:
    """Geometry of the episode generators (CrowdNav's env.config defaults; lengths in m, speeds in m/s)."""

    circle_radius: float = 4.0
    square_width: float = 10.0
    human_radius: float = 0.3
    human_v_pref: float = 1.0
    robot_radius: float = 0.3
    robot_start: tuple[float, float] = (0.0, -4.0)
    robot_goal: tuple[float, float] = (0.0, 4.0)
    discomfort_dist: float = 0.2
    max_tries_per_human: int = 20_000


@dataclass(frozen=True)
class Scenes:
    """Start and goal positions of the humans of E episodes, [E, N, 2] (m), float64, and their attributes."""

    human_pos: np.ndarray
    human_goal: np.ndarray
    attributes: HumanAttributes

    def take(self, rows: np.ndarray) -> Scenes:
        """The episodes ``rows`` of these scenes."""
        return Scenes(self.human_pos[rows], self.human_goal[rows], self.attributes.take(rows))


class _Streams:
    """One CrowdNav-identical uniform stream per episode, read through a per-episode cursor."""

    def __init__(self, seeds: Sequence[int], expected: int) -> None:
        self._seeds = [int(s) for s in seeds]
        self._rng = np.random.RandomState()
        self.cursor = np.zeros(len(self._seeds), dtype=np.int64)
        self._buf = self._draw(expected)

    def _draw(self, count: int) -> np.ndarray:
        # Re-seeding one RandomState is ~40x cheaper than creating one per episode.
        rows = []
        for s in self._seeds:
            self._rng.seed(s)
            rows.append(self._rng.random_sample(count))
        return np.stack(rows) if rows else np.empty((0, count))

    def peek(self, count: int, rows: np.ndarray) -> np.ndarray:
        """The next ``count`` uniforms of the streams ``rows``, [R, count], without consuming them."""
        need = int(self.cursor[rows].max(initial=0)) + count
        if need > self._buf.shape[1]:
            self._buf = self._draw(2 * need)
        cols = self.cursor[rows, None] + np.arange(count)
        return np.take_along_axis(self._buf[rows], cols, axis=1)


def _clear_of(cand: np.ndarray, others: np.ndarray, min_dist: np.ndarray) -> np.ndarray:
    """Whether candidates [E, C, 2] keep at least ``min_dist`` [E, K] from every point of others [E, K, 2]."""
    d = cand[:, :, None, :] - others[:, None, :, :]
    dist = np.sqrt(d[..., 0] * d[..., 0] + d[..., 1] * d[..., 1])
    return ~(dist < min_dist[:, None, :]).any(-1)


def _accept_first(
    streams: _Streams,
    draws: int,
    make: Callable[[np.ndarray, np.ndarray], np.ndarray],
    keep_clear_of: list[np.ndarray],
    min_dist: np.ndarray,
    what: str,
    cfg: ScenarioConfig,
) -> np.ndarray:
    """Consume candidates (``draws`` uniforms each) until the first one that keeps ``min_dist`` [E, K] from
    every point of each array of ``keep_clear_of`` ([E, K, 2]), as CrowdNav's rejection loop.

    ``make(u, rows)`` turns uniforms [R, C, draws] of the episodes ``rows`` into candidates [R, C, 2].

    Returns the accepted points [E, 2].
    """
    e = streams.cursor.shape[0]
    out = np.zeros((e, 2))
    tries = np.zeros(e, dtype=np.int64)
    rows = np.arange(e)
    per_round = _CANDIDATES_PER_ROUND
    while rows.size:
        u = streams.peek(draws * per_round, rows).reshape(rows.size, per_round, draws)
        cand = make(u, rows)
        ok = np.logical_and.reduce([_clear_of(cand, others[rows], min_dist[rows]) for others in keep_clear_of])
        hit = ok.any(-1)
        first = ok.argmax(-1)
        out[rows[hit]] = cand[hit, first[hit]]
        used = np.where(hit, first + 1, per_round)
        streams.cursor[rows] += used * draws
        tries[rows] += used
        rows = rows[~hit]
        if (tries[rows] >= cfg.max_tries_per_human).any():
            raise ValueError(
                f"could not place {what} after {cfg.max_tries_per_human} tries: too many humans for the scene"
            )
        # Crowded scenes reject most candidates: look further ahead each round.
        per_round = min(2 * per_round, 1024)
    return out


def _circle_candidates(u: np.ndarray, rows: np.ndarray, v_pref: np.ndarray, cfg: ScenarioConfig) -> np.ndarray:
    # CrowdNav: angle = random() * pi * 2, then one noise draw per coordinate, scaled by the human's v_pref.
    angle = u[..., 0] * np.pi * 2
    px = cfg.circle_radius * np.cos(angle) + (u[..., 1] - 0.5) * v_pref[rows, None]
    py = cfg.circle_radius * np.sin(angle) + (u[..., 2] - 0.5) * v_pref[rows, None]
    return np.stack([px, py], -1)


def _square_candidates(u: np.ndarray, rows: np.ndarray, side: np.ndarray, cfg: ScenarioConfig) -> np.ndarray:
    x = u[..., 0] * cfg.square_width * 0.5 * side[rows, None]
    return np.stack([x, (u[..., 1] - 0.5) * cfg.square_width], -1)


def generate_scenes(
    scenario: str,
    seeds: Sequence[int],
    num_humans: int,
    cfg: ScenarioConfig = ScenarioConfig(),
    diversity: DiversityConfig = DiversityConfig(),
    orca: tuple[float, float] = (5.0, 10.0),
) -> Scenes:
    """Sample the humans of one episode per seed exactly as CrowdNav's CrowdSim does.

    Args:
        scenario: ``"circle_crossing"`` or ``"square_crossing"``.
        seeds: one scenario seed per episode (CrowdNav: val 0 + i, test 1000 + i, train 2000 + i).
        num_humans: humans per episode (>= 0).
        cfg: geometry of the scene.
        diversity: how the humans' attributes vary. ``uniform`` draws v_pref and radius from the episode's
            stream before each human is placed, as CrowdNav's ``randomize_attributes``; ``gaussian`` draws
            them from their own per-seed stream (``sgnav.sim.humans``). Placement uses each human's own
            radius (spacing) and v_pref (start noise), as CrowdNav does.
        orca: the humans' (time_horizon, neighbor_dist) when ``diversity`` does not draw them (s, m).

    Returns:
        human start and goal positions [E, num_humans, 2] (m) and the humans' attributes [E, num_humans].
    """
    check_num_humans(num_humans)
    if scenario not in SCENARIOS:
        raise ValueError(f"unknown scenario {scenario!r}; expected one of {', '.join(SCENARIOS)}")
    e = len(seeds)
    pos = np.zeros((e, 1 + num_humans, 2))
    goal = np.zeros((e, 1 + num_humans, 2))
    pos[:, 0] = cfg.robot_start
    goal[:, 0] = cfg.robot_goal
    attrs = human_attributes(seeds, num_humans, diversity, cfg.human_v_pref, cfg.human_radius, *orca)
    radii = np.concatenate([np.full((e, 1), cfg.robot_radius), attrs.radius], axis=1)
    # Enough uniforms for every human to be accepted within one round of candidates.
    streams = _Streams(seeds, expected=(3 + 4 * _CANDIDATES_PER_ROUND) * max(num_humans, 1))
    everyone = np.arange(e)
    for h in range(num_humans):
        k = 1 + h
        if diversity.mode == "uniform":
            # CrowdNav's sample_random_attributes: np.random.uniform(0.5, 1.5), then uniform(0.3, 0.5).
            u = streams.peek(2, everyone)
            streams.cursor += 2
            attrs.v_pref[:, h] = UNIFORM_V_PREF[0] + (UNIFORM_V_PREF[1] - UNIFORM_V_PREF[0]) * u[:, 0]
            attrs.radius[:, h] = UNIFORM_RADIUS[0] + (UNIFORM_RADIUS[1] - UNIFORM_RADIUS[0]) * u[:, 1]
            radii[:, k] = attrs.radius[:, h]
        min_dist = radii[:, k : k + 1] + radii[:, :k] + cfg.discomfort_dist
        what = f"human {h + 1} of num_humans={num_humans} in {scenario}"
        if scenario == "circle_crossing":
            make = partial(_circle_candidates, v_pref=attrs.v_pref[:, h], cfg=cfg)
            start = _accept_first(streams, 3, make, [pos[:, :k], goal[:, :k]], min_dist, what, cfg)
            pos[:, k], goal[:, k] = start, -start
        else:
            side = np.where(streams.peek(1, everyone)[:, 0] > 0.5, -1.0, 1.0)
            streams.cursor += 1
            make_start = partial(_square_candidates, side=side, cfg=cfg)
            make_goal = partial(_square_candidates, side=-side, cfg=cfg)
            pos[:, k] = _accept_first(streams, 2, make_start, [pos[:, :k]], min_dist, what, cfg)
            goal[:, k] = _accept_first(streams, 2, make_goal, [goal[:, :k]], min_dist, what, cfg)
    return Scenes(human_pos=pos[:, 1:], human_goal=goal[:, 1:], attributes=attrs)


def check_num_humans(num_humans: object) -> int:
    """Validate a crowd size: a non-negative int (bools and floats are refused)."""
    if isinstance(num_humans, bool) or not isinstance(num_humans, (int, np.integer)) or num_humans < 0:
        raise ValueError(f"num_humans must be a non-negative integer, got {num_humans!r}")
    return int(num_humans)
