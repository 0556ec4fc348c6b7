"""How each human moves: ORCA (CrowdNav's), the social force model, the headed social force model,
straight lines, or standing still, one model for the crowd or a mixture; and which humans see the robot.

Each human's model and whether it sees the (visible) robot are drawn per episode from their own stream
(``numpy.random.RandomState([seed, SALT])``'s, as the diversity's), so scenario k has the same crowd
whatever the batch and CrowdNav's placement draws are untouched.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from sgnav.sim.scene_kernel import salted_uniforms
from sgnav.sim.threads import keep_torch_threads

MODELS = ("orca", "sfm", "linear", "static", "hsfm")
"""The human models, in the order of their codes."""
ORCA, SFM, LINEAR, STATIC, HSFM = range(len(MODELS))

SALT = 0x40DE
"""Second word of the model and reactivity draws' seed array."""


@dataclass(frozen=True)
class SfmConfig:
    """The social force model as pysocialforce 1.1.2 implements it (its default.toml values).

    Forces (per unit mass): desired (towards the goal at the human's v_pref, relaxed over
    ``relaxation_time``; within ``goal_threshold`` of the goal it only brakes), social (Moussaid et al.
    2009's anisotropic repulsion from every other agent: ``lambda_importance``, ``gamma``, ``n``,
    ``n_prime``, times ``social_factor``) and obstacle (exp(-d / ``obstacle_sigma``) from every point
    of the obstacles' edges sampled at ``resolution`` points per m within ``obstacle_threshold`` + the
    human's radius, times ``obstacle_factor``). A human closer than ``stop_distance`` to its goal stops.
    """

    relaxation_time: float = 0.5
    goal_threshold: float = 0.2
    social_factor: float = 5.1
    lambda_importance: float = 2.0
    gamma: float = 0.35
    n: float = 2.0
    n_prime: float = 3.0
    obstacle_factor: float = 10.0
    obstacle_sigma: float = 0.2
    obstacle_threshold: float = 3.0
    resolution: float = 10.0
    stop_distance: float = 0.5

    def __post_init__(self) -> None:
        for name in ("relaxation_time", "gamma", "obstacle_sigma", "resolution"):
            if not getattr(self, name) > 0 or not math.isfinite(getattr(self, name)):
                raise ValueError(f"sfm: {name} must be finite and > 0, got {getattr(self, name)!r}")

    def params(self) -> np.ndarray:
        """The compiled step's parameter vector (float64), in this class's field order."""
        return np.array([getattr(self, f) for f in self.__dataclass_fields__], dtype=np.float64)


@dataclass(frozen=True)
class HsfmConfig:
    """The headed social force model (Farina et al. 2017, "Walking Ahead: The Headed Social Force Model").

    Each human has a heading and an angular rate, and a velocity in its body frame (forward, sideways).
    The force on it is the desired force ``mass * (v_pref e - v) / tau`` (a brake, ``-mass v / tau``, within its
    radius of the goal) plus Helbing et al. 2000's physical forces from the other humans
    (``a``, ``b``, ``k1``, ``k2``) and from the closest point of each obstacle edge (``a_wall``, ``b_wall``).
    The heading follows the force's direction through the torque ``-k_theta (theta - theta_0) - k_omega
    omega`` with ``k_theta = I k_lambda |f|``, ``k_omega = I (1 + alpha) sqrt(k_lambda |f| / alpha)``,
    ``I = mass r^2 / 2``; the forward acceleration is the force along the heading, the sideways one
    ``k_o`` times the interaction forces across it less ``k_d`` times the sideways velocity (all / mass).
    Explicit Euler in sub-steps of at most ``max_substep`` s; the speed is capped at v_pref. Values:
    social-jym's HSFM defaults (after Farina et al.'s Table 1); kg, N, m, s.
    """

    mass: float = 75.0
    tau: float = 0.5
    a: float = 2000.0
    b: float = 0.08
    a_wall: float = 2000.0
    b_wall: float = 0.08
    k1: float = 120000.0
    k2: float = 240000.0
    k_o: float = 1.0
    k_d: float = 500.0
    alpha: float = 3.0
    k_lambda: float = 0.1
    max_substep: float = 0.01

    def __post_init__(self) -> None:
        for name in ("mass", "tau", "b", "b_wall", "alpha", "k_lambda", "max_substep"):
            if not getattr(self, name) > 0 or not math.isfinite(getattr(self, name)):
                raise ValueError(f"hsfm: {name} must be finite and > 0, got {getattr(self, name)!r}")

    def params(self) -> np.ndarray:
        """The compiled step's parameter vector (float64), in this class's field order."""
        return np.array([getattr(self, f) for f in self.__dataclass_fields__], dtype=np.float64)


@dataclass(frozen=True)
class HumanModelConfig:
    """Which model each human follows and whether it sees the robot.

    ``model``: one of ``MODELS`` for every human, or ``mixture``: each human's model drawn with the odds
    ``mixture`` (one per model, in ``MODELS`` order, summing to 1). ``reactivity``: the probability that a
    human sees the robot when ``robot_visible`` is on (1: all do, as CrowdNav's visible robot).
    """

    model: str = "orca"
    mixture: tuple[float, ...] = (1.0, 0.0, 0.0, 0.0, 0.0)
    reactivity: float = 1.0
    sfm: SfmConfig = field(default_factory=SfmConfig)
    hsfm: HsfmConfig = field(default_factory=HsfmConfig)

    def __post_init__(self) -> None:
        if self.model not in (*MODELS, "mixture"):
            raise ValueError(f"unknown human model {self.model!r}; expected one of {', '.join(MODELS)} or mixture")
        odds = tuple(self.mixture)
        if len(odds) != len(MODELS) or min(odds) < 0 or not math.isclose(sum(odds), 1.0, abs_tol=1e-9):
            raise ValueError(f"humans.mixture: one share >= 0 per model {MODELS}, summing to 1, got {odds}")
        if not 0.0 <= self.reactivity <= 1.0:
            raise ValueError(f"humans.reactivity must be a probability in [0, 1], got {self.reactivity!r}")

    @property
    def uses(self) -> frozenset[str]:
        """The models some human may follow."""
        if self.model != "mixture":
            return frozenset((self.model,))
        return frozenset(m for m, share in zip(MODELS, self.mixture, strict=True) if share > 0)


def draw_models(seeds: np.ndarray, num_humans: int, cfg: HumanModelConfig) -> tuple[np.ndarray, np.ndarray]:
    """Each human's model code [E, N] (int64) and whether it sees the robot [E, N] (bool), episodes ``seeds``."""
    e = len(seeds)
    # Uniforms in [0, 1) decide nothing for one model and a reactivity of 0 or 1: the stream is skipped.
    u = np.full((e, 2 * num_humans), 0.5)
    if e and num_humans and (cfg.model == "mixture" or cfg.reactivity not in (0.0, 1.0)):
        keep_torch_threads(salted_uniforms, np.asarray(seeds, dtype=np.int64), SALT, u)
    if cfg.model == "mixture":
        edges = np.cumsum(cfg.mixture)[:-1]
        # A share that rounds the cumulative sum below 1 must not hand the rest to a model of share 0.
        last = max(k for k, share in enumerate(cfg.mixture) if share > 0)
        model = np.minimum(np.searchsorted(edges, u[:, :num_humans], side="right"), last).astype(np.int64)
    else:
        model = np.full((e, num_humans), MODELS.index(cfg.model), dtype=np.int64)
    return model, u[:, num_humans:] < cfg.reactivity
