"""Imitation pretraining of a state-value network on ORCA-robot demonstrations (CrowdNav's IL stage).

The robot runs ORCA with a safety space (CrowdNav: 0.15 m when it is invisible) on consecutive training
scenarios; successful and collision episodes are kept (time-outs are dropped, as CrowdNav does). Each
state's target is its discounted return sum_k gamma_bar^k r_{t+k}, gamma_bar = gamma^(dt * v_pref), and
the network regresses it by MSE. The demonstrations are also returned as transitions, so the RL stage
can start its replay buffer with them as CrowdNav keeps them in its memory.
"""

from __future__ import annotations

import logging

import torch
from omegaconf import DictConfig
from tensordict import TensorDict
from torch import nn
from tqdm import tqdm

from sgnav.envs.factory import base_env, make_env
from sgnav.envs.transforms import ObstacleNodes
from sgnav.policies.orca_robot import OrcaRobot
from sgnav.sim.rewards import Outcome

log = logging.getLogger("sgnav.train")


@torch.no_grad()
def collect_demonstrations(
    env_cfg: DictConfig,
    episodes: int,
    seed: int,
    *,
    safety_space: float,
    gamma: float,
    reward_scale: float,
    num_envs: int = 500,
    progress: bool = False,
    obstacle_nodes: bool = False,
) -> TensorDict:
    """ORCA-robot episodes on scenario seeds ``seed .. seed + episodes - 1``, time-outs dropped.

    Returns transitions [M]: ``robot_state``, ``human_states``, ``("next", ...)`` of both, ``("next",
    "reward")`` (scaled by ``reward_scale``), ``("next", "terminated")`` and ``value_target`` [M, 1], the
    scaled discounted return from that state. With ``obstacle_nodes`` the states carry the env's obstacle
    points after the humans, as the network being trained reads them (``ObstacleNodes``: [M, N + K, 5]);
    the demonstrator still sees the humans alone and avoids the obstacles themselves.
    """
    if episodes < 1:
        raise ValueError(f"imitation needs at least one demonstration episode, got {episodes}")
    parts: list[TensorDict] = []
    done_eps = 0
    bar = tqdm(total=episodes, desc="demonstrations", unit="episode", disable=not progress)
    while done_eps < episodes:
        batch = min(num_envs, episodes - done_eps)
        transforms = [ObstacleNodes()] if obstacle_nodes else None
        env = make_env(env_cfg, batch, seed + done_eps, action_type="velocity", transforms=transforms)
        sim_cfg, n = base_env(env).cfg, base_env(env).num_humans
        orca = OrcaRobot(sim_cfg, safety_space)
        discount = gamma ** (sim_cfg.time_step * sim_cfg.robot_v_pref)
        td = env.reset()
        steps, alive = [], torch.ones(batch, dtype=torch.bool)
        while alive.any():
            td["action"] = orca(td["robot_state"], td["human_states"][:, :n], td["human_mask"][:, :n])
            out = env.step(td)
            nxt = out["next"]
            steps.append(
                TensorDict(
                    robot_state=td["robot_state"],
                    human_states=td["human_states"],
                    human_mask=td["human_mask"],
                    next=TensorDict(
                        robot_state=nxt["robot_state"],
                        human_states=nxt["human_states"],
                        human_mask=nxt["human_mask"],
                        reward=nxt["reward"] * reward_scale,
                        terminated=nxt["terminated"],
                    ),
                    alive=alive.clone(),
                    outcome=nxt["outcome"].squeeze(-1),
                    batch_size=[batch],
                )
            )
            alive &= ~nxt["done"].squeeze(-1)
            td = nxt.select("robot_state", "human_states", "human_mask")
        traj = torch.stack(steps, dim=1)  # [batch, S]
        ret = torch.zeros(batch, 1, dtype=traj["next", "reward"].dtype)
        targets = torch.zeros_like(traj["next", "reward"])
        for t in reversed(range(traj.shape[1])):
            ret = traj["next", "reward"][:, t] + discount * ret * (~traj["next", "terminated"][:, t])
            targets[:, t] = ret
        traj["value_target"] = targets
        final = traj["outcome"].gather(1, (traj["alive"].sum(1, keepdim=True) - 1)).squeeze(1)
        keep = traj["alive"] & (final != Outcome.TIMEOUT).unsqueeze(1)
        parts.append(traj[keep].exclude("alive", "outcome"))
        done_eps += batch
        bar.update(batch)
    bar.close()
    return torch.cat(parts)


def pretrain(
    value: nn.Module, demos: TensorDict, *, epochs: int, lr: float, momentum: float, batch_size: int
) -> list[float]:
    """Regress ``value(robot_state, human_states, human_mask)`` on ``value_target`` by MSE with SGD; mean loss
    per epoch."""
    opt = torch.optim.SGD(value.parameters(), lr=lr, momentum=momentum)
    losses = []
    for _ in range(int(epochs)):
        total, count = 0.0, 0
        for idx in torch.randperm(demos.shape[0]).split(int(batch_size)):
            batch = demos[idx]
            v = value(batch["robot_state"], batch["human_states"], batch["human_mask"])
            loss = nn.functional.mse_loss(v, batch["value_target"])
            opt.zero_grad()
            loss.backward()
            opt.step()
            total, count = total + loss.item() * len(idx), count + len(idx)
        losses.append(total / count)
    return losses


def imitation_stage(value: nn.Module, cfg: DictConfig, seed: int) -> tuple[TensorDict, list[float]]:
    """Collect ``cfg.train.imitation.episodes`` demonstrations from scenario ``seed`` and pretrain ``value``."""
    il, la = cfg.train.imitation, cfg.policy.lookahead
    demos = collect_demonstrations(
        cfg.env,
        int(il.episodes),
        seed,
        safety_space=float(il.safety_space),
        gamma=float(la.gamma),
        reward_scale=float(la.reward_scale),
        progress=bool(cfg.train.progress),
        obstacle_nodes=bool(cfg.policy.get("obstacle_nodes")),
    )
    losses = pretrain(
        value, demos, epochs=int(il.epochs), lr=float(il.lr), momentum=float(il.momentum), batch_size=int(il.batch_size)
    )
    log.info(
        "imitation: %d states from %d ORCA episodes, loss %.4f -> %.4f",
        demos.shape[0],
        int(il.episodes),
        losses[0] if losses else float("nan"),
        losses[-1] if losses else float("nan"),
    )
    return demos, losses
