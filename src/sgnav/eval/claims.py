"""The paper's claims about Table 1, each decided by a 95% interval of the difference between two methods.

A claim "A beats B in metric m" is held when the whole interval of (A - B), oriented so that positive
favours A, lies above 0. The interval is a hierarchical percentile bootstrap: each resample draws the
training seeds of each method with replacement, then the test episodes within each drawn seed, so it
carries both the spread between training runs and the finite test set (with one seed per method it is
the plain bootstrap over episodes).
"""

from __future__ import annotations

import csv
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

BOOTSTRAP_SAMPLES = 2000
CLAIMS = (("sg_hdrl", "sg_hdrl_l"), ("sg_hdrl_l", "lm_sarl"), ("sg_hdrl", "lm_sarl"))
"""(A, B) pairs: the paper claims A beats B in every metric of :data:`METRICS`."""


@dataclass(frozen=True)
class Metric:
    """A per-episode value (``value(row)``, None when the episode does not count), its unit, and whether
    higher is better."""

    label: str
    unit: str
    value: Callable[[dict], float | None]
    higher_is_better: bool


METRICS = (
    Metric("success rate", "%", lambda r: 100.0 * (r["outcome"] == "success"), True),
    Metric("time to goal", "s", lambda r: float(r["time"]) if r["outcome"] == "success" else None, False),
    Metric("return", "", lambda r: float(r["return_undiscounted"]), True),
)


@dataclass(frozen=True)
class Verdict:
    """One claim in one metric: the difference of the means (A - B) and its 95% interval, in the
    metric's own sign (for time to goal a negative difference favours A)."""

    a: str
    b: str
    metric: Metric
    difference: float
    low: float
    high: float

    def interval_text(self) -> tuple[str, str]:
        """'(higher is better)' or '(lower ...)', then the difference and its interval in the metric's unit."""
        unit = f" {self.metric.unit}" if self.metric.unit else ""
        better = "higher" if self.metric.higher_is_better else "lower"
        return f"({better} is better)", (
            f"difference {self.difference:+.2f}{unit}, 95% interval [{self.low:+.2f}, {self.high:+.2f}]{unit}"
        )

    @property
    def held(self) -> bool:
        if self.metric.higher_is_better:
            return self.low > 0
        return self.high < 0


def read_episodes(episodes_csv: str | Path) -> list[dict]:
    with Path(episodes_csv).open() as f:
        return list(csv.DictReader(f))


def _seed_values(seeds: Sequence[list[dict]], metric: Metric) -> list[np.ndarray]:
    values = []
    for rows in seeds:
        v = [x for x in (metric.value(r) for r in rows) if x is not None]
        if not v:
            raise ValueError(f"no episode counts for {metric.label} in one evaluation (e.g. no success)")
        values.append(np.asarray(v, dtype=np.float64))
    return values


def _resampled_means(values: list[np.ndarray], rng: np.random.Generator, samples: int) -> np.ndarray:
    """Means [samples] of the hierarchical resamples of per-seed episode values (seeds, then episodes)."""
    out = np.empty(samples)
    for s in range(samples):
        drawn = rng.integers(len(values), size=len(values))
        out[s] = np.concatenate([values[i][rng.integers(len(values[i]), size=len(values[i]))] for i in drawn]).mean()
    return out


def verdict(
    a: str,
    b: str,
    a_seeds: Sequence[list[dict]],
    b_seeds: Sequence[list[dict]],
    metric: Metric,
    *,
    samples: int = BOOTSTRAP_SAMPLES,
    seed: int = 0,
) -> Verdict:
    """Decide "``a`` beats ``b`` in ``metric``" from their evaluations: a list of episode rows
    (``episodes.csv``) per training seed."""
    av, bv = _seed_values(a_seeds, metric), _seed_values(b_seeds, metric)
    rng = np.random.default_rng(seed)
    diff = _resampled_means(av, rng, samples) - _resampled_means(bv, rng, samples)
    point = float(np.concatenate(av).mean() - np.concatenate(bv).mean())
    low, high = np.percentile(diff, [2.5, 97.5])
    return Verdict(a, b, metric, point, float(low), float(high))


def claims(evaluations: dict[str, list[Path]], labels: dict[str, str]) -> list[Verdict]:
    """Every claim of :data:`CLAIMS` whose two methods were evaluated, in every metric of :data:`METRICS`.
    ``evaluations`` maps a method to the ``episodes.csv`` of each of its training seeds."""
    episodes = {name: [read_episodes(p) for p in paths] for name, paths in evaluations.items()}
    return [
        verdict(labels.get(a, a), labels.get(b, b), episodes[a], episodes[b], metric)
        for a, b in CLAIMS
        if a in episodes and b in episodes
        for metric in METRICS
    ]


def claims_markdown(verdicts: list[Verdict]) -> str:
    """The claims list: one line per claim and metric, held or not held, with the deciding interval."""
    if not verdicts:
        return "- no claim can be checked: a pair of its methods is missing"
    lines = []
    for v in verdicts:
        better, interval = v.interval_text()
        lines.append(
            f"- {v.a} beats {v.b} in {v.metric.label} {better}: **{'held' if v.held else 'not held'}** — {interval}"
        )
    return "\n".join(lines)
