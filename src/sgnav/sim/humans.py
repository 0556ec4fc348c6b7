"""Per-human attributes: CrowdNav's identical humans, its ``randomize_attributes``, or the paper's
"parameters sampled from a Gaussian distribution to produce behavioral diversity" (truncated Gaussians).

Every draw is a pure function of the scenario seed, so scenario k has the same humans whatever the
batch. The Gaussian draws come from their own stream (``numpy.random.RandomState([seed, SALT])``'s,
compiled in ``sgnav.sim.scene_kernel``; one uniform per attribute and human, turned into the truncated
Gaussian by the inverse CDF), so they never shift CrowdNav's placement stream; the uniform draws are
CrowdNav's own and are made by the scene generator in CrowdNav's order (``sgnav.sim.scenarios``).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import torch

from sgnav.sim.scene_kernel import salted_uniforms
from sgnav.sim.threads import keep_torch_threads

DIVERSITY_MODES = ("none", "uniform", "gaussian")
"""How the humans' attributes vary: ``none`` (CrowdNav's default), ``uniform`` (CrowdNav's
``randomize_attributes``) and ``gaussian`` (truncated Gaussians, the paper's wording)."""

UNIFORM_V_PREF = (0.5, 1.5)
UNIFORM_RADIUS = (0.3, 0.5)
"""CrowdNav's ``Agent.sample_random_attributes`` ranges (m/s, m)."""

SALT = 0x5D1E
"""Second word of the Gaussian draws' seed array, so their stream is independent of CrowdNav's."""

ATTRIBUTES = ("v_pref", "radius", "time_horizon", "neighbor_dist")

SPREAD_SALT = 0x5F3D
"""Second word of the seed array of the social force models' per-human parameters: their own stream, so
that drawing them moves none of the draws above (env=paper's scenes stay as they were)."""
POSITIVE = frozenset(("relaxation_time", "mass", "tau", "b"))
"""The spread parameters whose every draw must be > 0 (the others >= 0)."""


@dataclass(frozen=True)
class TruncatedGaussian:
    """A Gaussian (mean, std) truncated to [low, high]; std 0 gives the mean."""

    mean: float
    std: float
    low: float
    high: float

    def __post_init__(self) -> None:
        values = (self.mean, self.std, self.low, self.high)
        if not all(math.isfinite(v) for v in values) or self.std < 0 or not self.low <= self.mean <= self.high:
            raise ValueError(f"a truncated Gaussian needs finite std >= 0 and low <= mean <= high, got {self}")


@dataclass(frozen=True)
class SfmSpread:
    """Per-human social force parameters: a truncated Gaussian per parameter, or None (the model's value,
    ``env.humans.sfm``, for every human). relaxation_time (s), social_factor and obstacle_factor."""

    relaxation_time: TruncatedGaussian | None = None
    social_factor: TruncatedGaussian | None = None
    obstacle_factor: TruncatedGaussian | None = None


@dataclass(frozen=True)
class HsfmSpread:
    """Per-human headed social force parameters: a truncated Gaussian per parameter, or None (the model's
    value, ``env.humans.hsfm``, for every human). mass (kg), tau (s), a (N) and b (m) of the interaction."""

    mass: TruncatedGaussian | None = None
    tau: TruncatedGaussian | None = None
    a: TruncatedGaussian | None = None
    b: TruncatedGaussian | None = None


SFM_SPREAD = tuple(SfmSpread.__dataclass_fields__)
"""The social force model's parameters (``sgnav.sim.human_models.SfmConfig``) that may differ per human."""
HSFM_SPREAD = tuple(HsfmSpread.__dataclass_fields__)
"""The headed social force model's parameters (``sgnav.sim.human_models.HsfmConfig``) that may differ per human."""
SPREADS = (*(("sfm", n) for n in SFM_SPREAD), *(("hsfm", n) for n in HSFM_SPREAD))
"""Every (model, parameter) that may differ per human, in the order of their uniforms."""


@dataclass(frozen=True)
class DiversityConfig:
    """Per-human attributes drawn per episode (a pure function of the scenario seed).

    ``uniform`` is CrowdNav's ``randomize_attributes``: v_pref ~ U(0.5, 1.5) m/s and radius ~ U(0.3, 0.5) m
    drawn from the episode's own stream before each human is placed. ``gaussian`` draws v_pref (m/s),
    radius (m), time_horizon (s) and neighbor_dist (m) from these truncated Gaussians, and the social force
    models' parameters named in ``sfm`` and ``hsfm`` (read in ``gaussian`` mode only; refused otherwise).
    """

    mode: str = "none"
    v_pref: TruncatedGaussian = TruncatedGaussian(1.0, 0.0, 1.0, 1.0)
    radius: TruncatedGaussian = TruncatedGaussian(0.3, 0.0, 0.3, 0.3)
    time_horizon: TruncatedGaussian = TruncatedGaussian(5.0, 0.0, 5.0, 5.0)
    neighbor_dist: TruncatedGaussian = TruncatedGaussian(10.0, 0.0, 10.0, 10.0)
    sfm: SfmSpread = SfmSpread()
    hsfm: HsfmSpread = HsfmSpread()

    def __post_init__(self) -> None:
        if self.mode not in DIVERSITY_MODES:
            raise ValueError(f"unknown diversity mode {self.mode!r}; expected one of {', '.join(DIVERSITY_MODES)}")
        for name in ("radius", "time_horizon", "neighbor_dist", "v_pref"):
            if getattr(self, name).low <= 0:
                raise ValueError(f"diversity: {name} must stay > 0, got low={getattr(self, name).low}")
        for model, name in SPREADS:
            dist = self.spread(model, name)
            if dist is None:
                continue
            if self.mode != "gaussian":
                raise ValueError(f"diversity: {model}.{name} is drawn in gaussian mode only, not {self.mode!r}")
            if dist.low < 0 or (name in POSITIVE and dist.low == 0):
                bound = "> 0" if name in POSITIVE else ">= 0"
                raise ValueError(f"diversity: {model}.{name} must stay {bound}, got low={dist.low}")

    def spread(self, model: str, name: str) -> TruncatedGaussian | None:
        """The distribution of the social force model ``model``'s parameter ``name``, None if not spread."""
        return getattr(getattr(self, model), name)

    @property
    def spreads(self) -> bool:
        """Whether some social force parameter differs per human."""
        return any(self.spread(model, name) is not None for model, name in SPREADS)


@dataclass
class HumanAttributes:
    """Attributes of the humans of E episodes, each [E, N] float64: v_pref (m/s; ORCA's speed limit),
    radius (m, the body; ORCA adds its margin), time_horizon (s) and neighbor_dist (m) of their ORCA."""

    v_pref: np.ndarray
    radius: np.ndarray
    time_horizon: np.ndarray
    neighbor_dist: np.ndarray

    def take(self, rows: np.ndarray) -> HumanAttributes:
        """The episodes ``rows``."""
        return HumanAttributes(*(getattr(self, name)[rows] for name in ATTRIBUTES))


def truncated_gaussian(u: np.ndarray, dist: TruncatedGaussian) -> np.ndarray:
    """Inverse CDF of ``dist`` at uniforms ``u`` in [0, 1): the truncated Gaussian, same shape."""
    if dist.std == 0:
        return np.full(u.shape, dist.mean)

    def cdf(x: float) -> float:
        return 0.5 * (1.0 + math.erf((x - dist.mean) / (dist.std * math.sqrt(2.0))))

    lo, hi = cdf(dist.low), cdf(dist.high)
    z = torch.special.ndtri(torch.as_tensor(lo + u * (hi - lo), dtype=torch.float64)).numpy()
    return np.clip(dist.mean + dist.std * z, dist.low, dist.high)


def human_attributes(
    seeds: Sequence[int],
    num_humans: int,
    cfg: DiversityConfig,
    v_pref: float,
    radius: float,
    time_horizon: float,
    neighbor_dist: float,
) -> HumanAttributes:
    """The humans' attributes [E, N] for episodes ``seeds``: the given constants, or (``gaussian``) draws.

    ``uniform`` returns the constants: the scene generator overwrites v_pref and radius with CrowdNav's draws.
    """
    e = len(seeds)
    consts = (v_pref, radius, time_horizon, neighbor_dist)
    if cfg.mode != "gaussian":
        return HumanAttributes(*(np.full((e, num_humans), float(c)) for c in consts))
    u = np.empty((e, len(ATTRIBUTES) * num_humans))
    if e:
        keep_torch_threads(salted_uniforms, np.asarray(seeds, dtype=np.int64), SALT, u)
    u = u.reshape(e, len(ATTRIBUTES), num_humans)
    return HumanAttributes(*(truncated_gaussian(u[:, a], getattr(cfg, name)) for a, name in enumerate(ATTRIBUTES)))


def spread_parameters(
    seeds: Sequence[int], num_humans: int, cfg: DiversityConfig, model: str, base: dict[str, float]
) -> np.ndarray:
    """The per-human parameter vectors [E, N, len(base)] (float64) of the social force model ``model``
    (``sfm`` or ``hsfm``), episodes ``seeds``: ``base`` (the model's parameters by name, in its kernel's
    order) for every human, with the parameters ``cfg`` spreads drawn from their truncated Gaussians.

    One uniform per spread parameter of either model and human, always all of them, so the draw of one
    parameter does not depend on which others are spread.
    """
    e, names = len(seeds), tuple(base)
    out = np.broadcast_to(np.array([base[k] for k in names], dtype=np.float64), (e, num_humans, len(names))).copy()
    if cfg.mode != "gaussian" or not cfg.spreads or not e or not num_humans:
        return out
    u = np.empty((e, len(SPREADS) * num_humans))
    keep_torch_threads(salted_uniforms, np.asarray(seeds, dtype=np.int64), SPREAD_SALT, u)
    u = u.reshape(e, len(SPREADS), num_humans)
    for a, (m, name) in enumerate(SPREADS):
        dist = cfg.spread(m, name)
        if m == model and dist is not None:
            out[..., names.index(name)] = truncated_gaussian(u[:, a], dist)
    return out
