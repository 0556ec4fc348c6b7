"""Run a policy on a fixed set of episodes, all environments stepped together."""

from __future__ import annotations

import logging
import os
import shlex
import sys
import time

import numpy as np
import torch
from omegaconf import DictConfig
from tensordict.nn import TensorDictModuleBase
from torchrl.envs import EnvBase
from tqdm import tqdm

import sgnav
from sgnav.config import validate_as
from sgnav.envs.factory import base_env, make_env
from sgnav.eval.metrics import EpisodeRecords, compute_metrics
from sgnav.eval.results import write_results
from sgnav.eval.social_metrics import SocialAccumulator, SocialRecords
from sgnav.policies import get_policy
from sgnav.sim.rewards import Outcome

log = logging.getLogger("sgnav.eval")


@torch.no_grad()
def run_episodes(
    env: EnvBase, policy: TensorDictModuleBase, episodes: int, *, gamma: float = 0.9, progress: bool = False
) -> EpisodeRecords:
    """Run scenario seeds ``s .. s + episodes - 1`` to their end, where s is the env's current seed.

    The env hands out seeds in reset order; rows that start a seed beyond the set keep stepping until
    every wanted episode has finished, and their results are discarded. Returns are CrowdNav's
    ``sum_t gamma^(t * dt * v_pref) r_t`` and the plain sum; the social metrics are
    :mod:`sgnav.eval.social_metrics`'.

    Args:
        env: a CrowdNavEnv, possibly transformed; it is reset here.
        policy: module writing ``action`` from the env's observations.
        episodes: how many consecutive scenario seeds to evaluate (>= 1).
        gamma: CrowdNav's discount (per second of travel at v_pref).
        progress: show a tqdm bar.
    """
    if isinstance(episodes, bool) or not isinstance(episodes, int) or episodes < 1:
        raise ValueError(f"episodes must be a positive integer, got {episodes!r}")
    base = base_env(env)
    cfg, dt = base.cfg, base.cfg.time_step
    discount = gamma ** (dt * cfg.robot_v_pref)
    first_seed = base.next_scenario_seed
    b, dev = base.num_envs, base.device
    f64 = {"dtype": torch.float64, "device": dev}
    keys = ("ret", "ret_undiscounted", "danger_dmin_sum", "path_length")
    acc = {k: torch.zeros(b, **f64) for k in keys}
    steps = torch.zeros(b, dtype=torch.long, device=dev)
    danger_steps = torch.zeros(b, dtype=torch.long, device=dev)
    min_dmin = torch.full((b,), torch.inf, **f64)
    out = {k: np.zeros(episodes) for k in keys}
    out_steps, out_danger = np.zeros(episodes, np.int64), np.zeros(episodes, np.int64)
    out_outcome, out_min = np.zeros(episodes, np.int64), np.zeros(episodes)
    out_wall = np.zeros(episodes, bool)
    social, out_social = SocialAccumulator(b, dt, dev), SocialRecords.empty(episodes)
    recorded = np.zeros(episodes, bool)

    td = env.reset()
    bar = tqdm(total=episodes, desc="episodes", disable=not progress)
    while not recorded.all():
        td = policy(td)
        td, next_td = env.step_and_maybe_reset(td)
        nxt = td["next"]
        reward = nxt["reward"].squeeze(-1).double()
        d_min = nxt["d_min"].squeeze(-1).double()
        outcome = nxt["outcome"].squeeze(-1)
        acc["ret"] += discount ** steps.double() * reward
        acc["ret_undiscounted"] += reward
        danger = (outcome == Outcome.RUNNING) & (d_min < cfg.reward.discomfort_dist)
        danger_steps += danger.long()
        acc["danger_dmin_sum"] += torch.where(danger, d_min, 0.0)
        min_dmin = torch.minimum(min_dmin, d_min)
        moved = nxt["robot_state"][:, 3:5] - td["robot_state"][:, 3:5]
        acc["path_length"] += torch.linalg.vector_norm(moved.double(), dim=-1)
        # The social metrics judge where the humans are, not what the robot's sensor made of them.
        social.step(td["robot_state"], nxt["robot_state"], nxt.get("human_states_true", nxt["human_states"]))
        steps += 1

        done = nxt["done"].squeeze(-1)
        idx = (td["scenario_seed"] - first_seed).cpu().numpy()
        ended = done.cpu().numpy()
        if ended.any():
            rows = torch.as_tensor(np.nonzero(ended)[0], device=dev)
            values = social.finish(rows, outcome[rows] == Outcome.SUCCESS)
            keep = (idx[ended] >= 0) & (idx[ended] < episodes)
            out_social.write(idx[ended][keep], {k: v[keep] for k, v in values.items()})
        wanted = ended & (idx >= 0) & (idx < episodes)
        if wanted.any():
            ep = idx[wanted]
            rows = torch.as_tensor(np.nonzero(wanted)[0], device=dev)
            for k in keys:
                out[k][ep] = acc[k][rows].cpu().numpy()
            out_steps[ep], out_danger[ep] = steps[rows].cpu().numpy(), danger_steps[rows].cpu().numpy()
            out_outcome[ep], out_min[ep] = outcome[rows].cpu().numpy(), min_dmin[rows].cpu().numpy()
            out_wall[ep] = nxt["collision_obstacle"].squeeze(-1)[rows].cpu().numpy()
            bar.update(int((~recorded[ep]).sum()))
            recorded[ep] = True
        for k in keys:
            acc[k] = torch.where(done, 0.0, acc[k])
        steps = torch.where(done, 0, steps)
        danger_steps = torch.where(done, 0, danger_steps)
        min_dmin = torch.where(done, torch.inf, min_dmin)
        td = next_td
    bar.close()
    return EpisodeRecords(
        seed=first_seed + np.arange(episodes),
        outcome=out_outcome,
        steps=out_steps,
        ret=out["ret"],
        ret_undiscounted=out["ret_undiscounted"],
        danger_steps=out_danger,
        danger_dmin_sum=out["danger_dmin_sum"],
        min_dmin=out_min,
        path_length=out["path_length"],
        collision_obstacle=out_wall,
        social=out_social,
    )


def _relative(path: str) -> str:
    """``path`` relative to the working directory when it lies inside it (a repository's own sweeps)."""
    rel = os.path.relpath(path)
    return path if rel.startswith("..") else rel


def rerun_command() -> str:
    """The command that reruns this evaluation: the Hydra job's own config and overrides (a sweep job's,
    not its launcher's command line), or the process's arguments outside Hydra."""
    from hydra.core.hydra_config import HydraConfig

    if not HydraConfig.initialized():
        return shlex.join(["python", *sys.argv])
    hc = HydraConfig.get()
    args = [
        f"--config-dir={_relative(src.path.removeprefix('file://'))}"
        for src in hc.runtime.config_sources
        if src.provider == "command-line" and src.schema == "file"
    ]
    if hc.job.config_name != "eval":
        args.append(f"--config-name={hc.job.config_name}")
    # A sweep hands each job its overrides with interpolations escaped (``$\{...\}``); the rerun is one job.
    task = [o.replace("\\{", "{").replace("\\}", "}") for o in hc.overrides.task]
    return shlex.join(["python", "-m", "sgnav.eval", *args, *task])


def evaluate(cfg: DictConfig) -> dict:
    """Evaluate ``cfg.policy`` on ``cfg.eval.episodes`` seeds from ``cfg.eval.seed``; write ``cfg.eval.out``.
    An invalid ``cfg`` raises :class:`~sgnav.config.ConfigError` before any work."""
    validate_as(cfg, "eval")
    entry = get_policy(cfg.policy.name)
    episodes = cfg.eval.episodes
    if cfg.eval.get("threads") is not None:
        torch.set_num_threads(int(cfg.eval.threads))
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
    obstacles = base.cfg.scene.obstacles  # the scenario's walls and env.obstacles
    sees_obstacles = entry.observes_obstacles(cfg.policy)
    if obstacles and not sees_obstacles:
        log.warning("%s does not observe the scene's %d obstacles (it may drive into them)", entry.name,
                    len(obstacles))  # fmt: skip
    start = time.perf_counter()
    rec = run_episodes(env, policy, episodes, gamma=float(cfg.eval.gamma), progress=bool(cfg.eval.progress))
    wall = time.perf_counter() - start
    metrics = compute_metrics(rec, base.cfg.time_step, base.cfg.time_limit)
    metrics.update(
        policy=entry.name,
        method=cfg.eval.method or entry.name,
        sees_obstacles=sees_obstacles,
        scenario=cfg.env.scenario,
        condition=cfg.env.condition,
        num_humans=int(cfg.env.num_humans),
        num_humans_min=base.cfg.scene.num_humans_min,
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
        command=rerun_command(),
    )
    out = write_results(cfg.eval.out, metrics, rec, base.cfg.time_step, cfg)
    log.info(
        "%s on %d %s episodes (%s humans): success %.3f, collision %.3f, timeout %.3f; wrote %s",
        entry.name,
        metrics["episodes"],
        cfg.env.scenario,
        cfg.env.num_humans
        if base.cfg.scene.num_humans_min is None
        else f"{base.cfg.scene.num_humans_min}-{cfg.env.num_humans}",
        metrics["success_rate"],
        metrics["collision_rate"],
        metrics["timeout_rate"],
        out,
    )
    return metrics
