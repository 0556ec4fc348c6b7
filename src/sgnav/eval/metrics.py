"""CrowdNav's evaluation metrics and the social-navigation benchmarks' over a set of finished episodes."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from sgnav.eval.social_metrics import FIELDS, SocialRecords
from sgnav.sim.rewards import Outcome


@dataclass
class EpisodeRecords:
    """Per-episode results, one entry per episode in scenario-seed order (arrays of length E).

    ``danger_dmin_sum`` is the sum of d_min (m) over the episode's danger steps, so the mean over all
    danger steps of all episodes can be formed without keeping every step. ``collision_obstacle`` (bool)
    marks the collisions whose last step touched a static obstacle. ``social``: the social metrics of
    every episode (:mod:`sgnav.eval.social_metrics`), None where they were not recorded.
    """

    seed: np.ndarray
    outcome: np.ndarray
    steps: np.ndarray
    ret: np.ndarray
    ret_undiscounted: np.ndarray
    danger_steps: np.ndarray
    danger_dmin_sum: np.ndarray
    min_dmin: np.ndarray
    path_length: np.ndarray
    collision_obstacle: np.ndarray
    social: SocialRecords | None = None


def _mean_or_none(x: np.ndarray) -> float | None:
    return float(x.mean()) if x.size else None


def _finite_or_none(x: float) -> float | None:
    return x if math.isfinite(x) else None


def social_summary(social: SocialRecords, success: np.ndarray) -> dict[str, float | None]:
    """The social metrics over a set of episodes: SPL's mean over all of them (a failure scores 0), the
    others over the successful ones, as time to goal is (a collision cuts the path they are measured
    on, a time-out stretches it); the median of the episodes' minimum time to collision (an episode
    never on a collision course has an infinite one). None where no episode defines a value."""
    out: dict[str, float | None] = {"spl_mean": float(social.spl.mean())}
    for k in FIELDS:
        if k in ("spl", "min_ttc"):
            continue
        x = getattr(social, k)[success]
        x = x[~np.isnan(x)]
        out[f"{k}_mean"] = float(x.mean()) if x.size else None
    ttc = social.min_ttc[success]
    out["min_ttc_median"] = _finite_or_none(float(np.median(ttc))) if ttc.size else None
    return out


def compute_metrics(rec: EpisodeRecords, time_step: float, time_limit: float) -> dict[str, float | int | None]:
    """CrowdNav's ``run_k_episodes`` metrics, plus path length and, where recorded, :func:`social_summary`.

    Times to goal are over successful episodes only (None when there is none, where CrowdNav
    would print the time limit); collisions are split into those that touched an obstacle and those
    with humans only; danger frequency divides danger steps by the episodes' durations in
    steps with time-outs counted as ``time_limit`` (CrowdNav since commit 503173b); min_dist_mean is
    the mean d_min over all danger steps (None when there is none).
    """
    n = int(rec.seed.size)
    if n == 0:
        raise ValueError("compute_metrics needs at least one episode")
    success = rec.outcome == Outcome.SUCCESS
    collision = rec.outcome == Outcome.COLLISION
    timeout = rec.outcome == Outcome.TIMEOUT
    obstacle = rec.collision_obstacle.astype(bool)
    if not (success | collision | timeout).all():
        raise ValueError("every episode must have ended (success, collision or time-out)")
    times = rec.steps * time_step
    ttg = times[success]
    duration = np.where(timeout, time_limit, times)
    danger = int(rec.danger_steps.sum())
    metrics = {
        "episodes": n,
        "success_rate": float(success.mean()),
        "collision_rate": float(collision.mean()),
        "collision_human_rate": float((collision & ~obstacle).mean()),
        "collision_obstacle_rate": float((collision & obstacle).mean()),
        "timeout_rate": float(timeout.mean()),
        "time_to_goal_mean": _mean_or_none(ttg),
        "time_to_goal_p75": float(np.percentile(ttg, 75)) if ttg.size else None,
        "time_to_goal_p90": float(np.percentile(ttg, 90)) if ttg.size else None,
        "return_mean": float(rec.ret.mean()),
        "return_undiscounted_mean": float(rec.ret_undiscounted.mean()),
        "danger_frequency": float(danger / (duration.sum() / time_step)),
        "min_dist_mean": float(rec.danger_dmin_sum.sum() / danger) if danger else None,
        "path_length_mean": float(rec.path_length.mean()),
    }
    if rec.social is not None:
        metrics.update(social_summary(rec.social, success))
    return metrics
