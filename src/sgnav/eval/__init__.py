"""Evaluation: episodes -> metrics.json and episodes.csv."""

from __future__ import annotations

from sgnav.eval.evaluate import run_episodes
from sgnav.eval.metrics import EpisodeRecords, compute_metrics

__all__ = ["EpisodeRecords", "compute_metrics", "run_episodes"]
