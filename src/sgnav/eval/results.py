"""Write an evaluation run: metrics.json, episodes.csv and the resolved config."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np
from omegaconf import DictConfig, OmegaConf

from sgnav.eval.metrics import EpisodeRecords
from sgnav.eval.social_metrics import FIELDS
from sgnav.sim.rewards import Outcome

EPISODE_COLUMNS = (
    "seed",
    "outcome",
    "time",
    "return",
    "return_undiscounted",
    "danger_steps",
    "min_dmin",
    "path_length",
    "collided_with",
)
"""``collided_with``: ``obstacle`` for a collision that touched a static obstacle, ``human`` for one with
humans only, empty for the other outcomes. The social metrics (:data:`sgnav.eval.social_metrics.FIELDS`)
follow where they were recorded: empty where undefined, ``inf`` for a ``min_ttc`` that never formed."""


def _social_cell(x: float) -> str:
    return "" if np.isnan(x) else ("inf" if np.isinf(x) else f"{x:.6f}")


def _collided_with(outcome: int, obstacle: bool) -> str:
    if outcome != Outcome.COLLISION:
        return ""
    return "obstacle" if obstacle else "human"


def write_results(out: str | Path, metrics: dict, rec: EpisodeRecords, time_step: float, cfg: DictConfig) -> Path:
    """Write ``out/metrics.json``, ``out/episodes.csv`` and ``out/config.yaml``; returns ``out``."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "metrics.json").write_text(json.dumps(metrics, indent=2) + "\n")
    with (out / "episodes.csv").open("w", newline="") as f:
        w = csv.writer(f)
        social = rec.social
        w.writerow(EPISODE_COLUMNS + (FIELDS if social is not None else ()))
        for i in range(rec.seed.size):
            extra = [_social_cell(getattr(social, k)[i]) for k in FIELDS] if social is not None else []
            w.writerow(
                [
                    int(rec.seed[i]),
                    Outcome(int(rec.outcome[i])).name.lower(),
                    f"{rec.steps[i] * time_step:.2f}",
                    f"{rec.ret[i]:.6f}",
                    f"{rec.ret_undiscounted[i]:.6f}",
                    int(rec.danger_steps[i]),
                    f"{rec.min_dmin[i]:.6f}",
                    f"{rec.path_length[i]:.6f}",
                    _collided_with(int(rec.outcome[i]), bool(rec.collision_obstacle[i])),
                    *extra,
                ]
            )
    (out / "config.yaml").write_text(OmegaConf.to_yaml(cfg, resolve=True))
    return out


_ABSENT = object()


def _same(stored: object, wanted: object) -> bool:
    """Whether a stored config value equals the wanted one; a key the stored config lacks (added to the
    configs since) counts as equal only where the wanted value is null (the key's default when it came),
    or a group whose every value is null."""
    if stored is _ABSENT:
        return wanted is None or (isinstance(wanted, dict) and all(_same(_ABSENT, v) for v in wanted.values()))
    if isinstance(stored, dict) and isinstance(wanted, dict):
        return all(_same(stored.get(k, _ABSENT), wanted.get(k)) for k in stored.keys() | wanted.keys())
    return stored == wanted


def stored_metrics(cfg: DictConfig) -> dict:
    """The metrics an earlier evaluation of this very ``cfg`` wrote to ``cfg.eval.out`` (its config.yaml
    equal to ``cfg`` resolved), to rebuild a table without running it again. Raises FileNotFoundError
    where there is none and ValueError where it was made with another config."""
    out = Path(cfg.eval.out)
    if not (out / "metrics.json").is_file() or not (out / "config.yaml").is_file():
        raise FileNotFoundError(f"{out} holds no evaluation to reuse: evaluate it")
    stored = OmegaConf.to_container(OmegaConf.load(out / "config.yaml"))
    wanted = OmegaConf.to_container(cfg, resolve=True)
    differ = sorted(k for k in stored.keys() | wanted.keys() if not _same(stored.get(k, _ABSENT), wanted.get(k)))
    if differ:
        raise ValueError(f"{out} was evaluated with another config (keys {', '.join(differ)} differ): evaluate it")
    return json.loads((out / "metrics.json").read_text())
