"""Record whole episodes step by step (states, actions, values, subgoals, attention) for figures."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch
from omegaconf import DictConfig
from tensordict.nn import TensorDictModuleBase
from torchrl.envs import EnvBase
from torchrl.envs.utils import step_mdp

from sgnav.envs.factory import base_env, make_env
from sgnav.policies import get_policy
from sgnav.policies.attention import attention_reader
from sgnav.sim.rewards import Outcome


@dataclass
class EpisodeTrace:
    """One finished episode of S steps; positions in m, velocities in m/s, in the world frame.

    States have S + 1 rows (the start, then after each step); per-step arrays have S rows and describe
    the decision taken in state k. Optional arrays are None where the policy does not produce them.
    """

    policy: str
    seed: int
    time_step: float
    outcome: int
    goal: np.ndarray
    robot_radius: float
    human_radius: np.ndarray
    robot_pos: np.ndarray
    robot_vel: np.ndarray
    human_pos: np.ndarray
    human_vel: np.ndarray
    reward: np.ndarray
    d_min: np.ndarray
    action: np.ndarray | None = None
    action_value: np.ndarray | None = None
    v_pref: float = 1.0
    speed_samples: int = 5
    rotation_samples: int = 16
    subgoal: np.ndarray | None = None
    subgoal_pos: np.ndarray | None = None
    subgoal_value: np.ndarray | None = None
    decision: np.ndarray | None = None
    attention: np.ndarray | None = None
    """The robot's attention [S, N] over the humans; [S, N + K] for a policy reading the K obstacle points
    (``policy.obstacle_nodes``), their weights after the humans'."""
    obstacle_points: np.ndarray | None = None
    """The robot's K nearest obstacle points [S, K, 2] in state k (m; NaN in rows beyond the scene's edges),
    where the env gives them (``env.obstacle_points``)."""
    obstacles: tuple = ()
    """The scene's static polygons (``sgnav.sim.scenarios.ScenarioConfig.obstacles``; m)."""
    collision_obstacle: bool = False
    """Whether the episode's collision touched an obstacle."""

    @property
    def steps(self) -> int:
        return int(self.reward.shape[0])

    @property
    def times(self) -> np.ndarray:
        """Time of each state row (s), [S + 1]."""
        return np.arange(self.steps + 1) * self.time_step


def _true_states(td) -> dict[str, torch.Tensor]:
    """The robot's state and the humans' true states (not what a limited sensor made of them)."""
    return {
        "robot_state": td["robot_state"].clone(),
        "human_states": td.get("human_states_true", td["human_states"]).clone(),
    }


@torch.no_grad()
def record_episodes(env: EnvBase, policy: TensorDictModuleBase, name: str) -> list[EpisodeTrace]:
    """Run one episode in every row of ``env`` (a fresh reset: seeds s .. s + B - 1) and trace each.

    Rows that finish early are stepped on with the others; what follows their end is discarded.
    """
    base = base_env(env)
    cfg = base.cfg
    attention = attention_reader(policy)
    max_steps = int(round(cfg.time_limit / cfg.time_step)) + 1
    td = env.reset()
    seeds = td["scenario_seed"].cpu().numpy().copy()
    # A crowd size per episode pads the batch: each trace keeps its episode's humans only.
    present = td["human_present"].cpu().numpy().copy() if "human_present" in td.keys() else None
    states = [_true_states(td)]
    per_step: dict[str, list[torch.Tensor]] = {}
    done = torch.zeros(base.num_envs, dtype=torch.bool)
    end = np.full(base.num_envs, -1)
    for k in range(max_steps):
        td = policy(td)
        step = {"action": td["action"]}
        for key in ("action_value", "subgoal", "subgoal_pos", "subgoal_value"):
            if key in td.keys():
                step[key] = td[key]
        if "option_step" in td.keys():
            step["decision"] = td["option_step"].squeeze(-1) == 0
        if attention is not None:
            step["attention"] = attention(td)
        if "obstacle_points" in td.keys():
            points = td["obstacle_points"]
            step["obstacle_points"] = torch.where(points[..., 2:] > 0, points[..., :2], torch.nan)
        td = env.step(td)
        nxt = td["next"]
        step["reward"] = nxt["reward"].squeeze(-1)
        step["d_min"] = nxt["d_min"].squeeze(-1)
        step["outcome"] = nxt["outcome"].squeeze(-1)
        step["collision_obstacle"] = nxt["collision_obstacle"].squeeze(-1)
        for key, value in step.items():
            per_step.setdefault(key, []).append(value.detach().cpu().clone())
        states.append(_true_states(nxt))
        finished = nxt["done"].squeeze(-1).cpu() & ~done
        end[finished.numpy()] = k
        done |= finished
        if bool(done.all()):
            break
        td = step_mdp(td)
    if not bool(done.all()):
        raise RuntimeError(f"episodes did not end within {max_steps} steps")
    robot = torch.stack([s["robot_state"] for s in states], 1).double().cpu().numpy()
    humans = torch.stack([s["human_states"] for s in states], 1).double().cpu().numpy()
    arrays = {key: torch.stack(v, 1).numpy() for key, v in per_step.items()}
    traces = []
    for i in range(base.num_envs):
        s = end[i] + 1
        cols = slice(None) if present is None else present[i]
        ends = ("reward", "d_min", "outcome", "collision_obstacle")
        opt = {key: arrays[key][i, :s] for key in arrays if key not in ends}
        if opt["action"].ndim > 1:  # velocity actions: no index
            opt.pop("action")
        if "attention" in opt and present is not None:
            # The obstacle points' columns, after the humans', are never padding.
            nodes = np.ones(opt["attention"].shape[1] - present.shape[1], dtype=bool)
            opt["attention"] = opt["attention"][:, np.concatenate((present[i], nodes))]
        traces.append(
            EpisodeTrace(
                policy=name,
                seed=int(seeds[i]),
                time_step=float(cfg.time_step),
                outcome=int(arrays["outcome"][i, end[i]]),
                goal=robot[i, 0, 0:2],
                robot_radius=float(robot[i, 0, 7]),
                human_radius=humans[i, 0, cols, 4],
                robot_pos=robot[i, : s + 1, 3:5],
                robot_vel=robot[i, : s + 1, 5:7],
                human_pos=humans[i, : s + 1][:, cols, 0:2],
                human_vel=humans[i, : s + 1][:, cols, 2:4],
                reward=arrays["reward"][i, :s].astype(np.float64),
                d_min=arrays["d_min"][i, :s].astype(np.float64),
                v_pref=float(cfg.robot_v_pref),
                speed_samples=int(cfg.speed_samples),
                rotation_samples=int(cfg.rotation_samples),
                obstacles=cfg.scene.obstacles,
                collision_obstacle=bool(arrays["collision_obstacle"][i, end[i]]),
                **opt,
            )
        )
    return traces


def trace_policy(
    env_cfg: DictConfig, policy_cfg: DictConfig, checkpoint: str | None, first_seed: int, episodes: int = 1
) -> list[EpisodeTrace]:
    """Trace registered policy ``policy_cfg.name`` on scenario seeds ``first_seed .. first_seed + episodes - 1``."""
    entry = get_policy(policy_cfg.name)
    env = make_env(
        env_cfg,
        episodes,
        first_seed,
        action_type=entry.action_type,
        transforms=entry.transforms(policy_cfg) if entry.transforms else None,
    )
    policy = entry.build(policy_cfg, base_env(env).cfg, checkpoint)
    return record_episodes(env, policy, entry.name)


def outcome_name(outcome: int) -> str:
    """'success', 'collision', 'timeout' (or 'running')."""
    return Outcome(int(outcome)).name.lower()
