"""Evaluation CLI.

``python -m sgnav.eval policy=NAME [checkpoint=PATH] env.num_humans=5 eval.episodes=500 eval.seed=1000 eval.out=DIR``
"""

from __future__ import annotations

import logging
import shlex
import sys
import time

import hydra
import torch
from omegaconf import DictConfig

import sgnav
from sgnav._conf import CONF_DIR
from sgnav.envs.factory import base_env, make_env
from sgnav.eval.evaluate import run_episodes
from sgnav.eval.metrics import compute_metrics
from sgnav.eval.results import write_results
from sgnav.policies import get_policy

log = logging.getLogger("sgnav.eval")


def evaluate(cfg: DictConfig) -> dict:
    """Evaluate ``cfg.policy`` on ``cfg.eval.episodes`` seeds from ``cfg.eval.seed``; write ``cfg.eval.out``."""
    entry = get_policy(cfg.policy.name)
    if entry.needs_checkpoint and cfg.checkpoint is None:
        raise ValueError(f"policy {entry.name!r} needs checkpoint=PATH")
    episodes = cfg.eval.episodes
    env = make_env(
        cfg.env,
        min(int(cfg.eval.num_envs), int(episodes)),
        int(cfg.eval.seed),
        action_type=entry.action_type,
        transforms=entry.transforms(cfg.policy) if entry.transforms else None,
        device=cfg.device,
    )
    base = base_env(env)
    policy = entry.build(cfg.policy, base.cfg, cfg.checkpoint)
    start = time.perf_counter()
    rec = run_episodes(env, policy, episodes, gamma=float(cfg.eval.gamma), progress=bool(cfg.eval.progress))
    wall = time.perf_counter() - start
    metrics = compute_metrics(rec, base.cfg.time_step, base.cfg.time_limit)
    metrics.update(
        policy=entry.name,
        scenario=cfg.env.scenario,
        num_humans=int(cfg.env.num_humans),
        robot_visible=bool(cfg.env.robot_visible),
        first_seed=int(cfg.eval.seed),
        reward_scale={
            "success": float(cfg.env.reward.success),
            "collision": float(cfg.env.reward.collision),
            "discomfort_factor": float(cfg.env.reward.discomfort_factor),
        },
        gamma=float(cfg.eval.gamma),
        wall_time_s=round(wall, 3),
        sgnav_version=sgnav.__version__,
        command="python -m sgnav.eval " + shlex.join(sys.argv[1:]),
    )
    out = write_results(cfg.eval.out, metrics, rec, base.cfg.time_step, cfg)
    log.info(
        "%s on %d %s episodes (%d humans): success %.3f, collision %.3f, timeout %.3f; wrote %s",
        entry.name,
        metrics["episodes"],
        cfg.env.scenario,
        cfg.env.num_humans,
        metrics["success_rate"],
        metrics["collision_rate"],
        metrics["timeout_rate"],
        out,
    )
    return metrics


@hydra.main(config_path=CONF_DIR, config_name="eval", version_base="1.3")
def main(cfg: DictConfig) -> None:
    torch.set_grad_enabled(False)
    evaluate(cfg)


if __name__ == "__main__":
    main()
