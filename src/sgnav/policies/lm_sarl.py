"""LM-SARL and SARL (CrowdNav): a state-value network and one-step lookahead over the 81 actions.

The action is argmax_a r(s, a) + gamma^(dt * v_pref) * V(s'_a), all actions and environments in one
batch. s'_a is the robot moved by action a and the humans moved at constant velocity, or, with
``lookahead.query_env``, the simulator's true next human states (the ``human_next_states`` key that
:class:`sgnav.envs.transforms.NextHumanStates` adds; with an invisible robot they are the same for
every action). r(s, a) is the env's own reward rule for the step (continuous closest approach with the
humans' current velocities, goal test on the end position), which is exact for either choice.
"""

from __future__ import annotations

import torch
from omegaconf import DictConfig
from tensordict.nn import TensorDictModule, TensorDictSequential
from torch import Tensor, nn
from torchrl.data import Categorical
from torchrl.envs import Transform
from torchrl.modules import EGreedyModule

from sgnav.checkpoint import load_checkpoint
from sgnav.envs.transforms import NextHumanStates, ObstacleNodes
from sgnav.models.sarl import SARLValue, local_maps
from sgnav.policies.registry import register_policy
from sgnav.sim.config import CrowdNavConfig, drive_config
from sgnav.sim.drive import action_set, move
from sgnav.sim.kinematics import closest_approach
from sgnav.sim.rewards import Outcome, outcome_and_reward

VALUE_POLICIES = ("lm_sarl", "sarl")
STATE_KEYS = ["robot_state", "human_states", "human_mask"]


class StateValue(nn.Module):
    """V(s) [..., 1] from robot_state [..., 8] and human_states [..., N, 5]; builds LM-SARL's maps itself.
    With ``heading`` it reads the heading of robot_state [..., 9] (a network trained on a robot with one)."""

    def __init__(self, policy_cfg: DictConfig, heading: bool = False) -> None:
        super().__init__()
        net, lm = policy_cfg.value_net, policy_cfg.local_map
        self.map = None if lm is None else (int(lm.cells), float(lm.cell_size), int(lm.channels))
        self.net = SARLValue(
            map_dim=0 if self.map is None else self.map[0] ** 2 * self.map[2],
            mlp1=tuple(net.mlp1),
            mlp2=tuple(net.mlp2),
            attention=tuple(net.attention),
            mlp3=tuple(net.mlp3),
            global_state=bool(net.global_state),
            heading=heading,
        )

    def maps(self, human_states: Tensor, mask: Tensor | None = None) -> Tensor | None:
        """The local maps [..., N, M] of these humans (the seen ones, with ``mask`` [..., N]), None for SARL."""
        return None if self.map is None else local_maps(human_states, *self.map, mask=mask)

    def forward(self, robot_state: Tensor, human_states: Tensor, mask: Tensor | None = None) -> Tensor:
        """V [..., 1]; ``mask`` [..., N] (bool): the humans seen (None: all)."""
        return self.net(robot_state, human_states, self.maps(human_states, mask), mask)


class OneStepLookahead(nn.Module):
    """Greedy action [B] and the lookahead values [B, 81] of every action.

    Args:
        value: the state-value network.
        env_cfg: the simulated task (dt, action set, radii, reward constants).
        gamma: discount per second at v_pref (CrowdNav: 0.9).
        reward_scale: factor on the env reward, so values are in the units V was trained in.
    """

    def __init__(self, value: StateValue, env_cfg: CrowdNavConfig, gamma: float, reward_scale: float) -> None:
        super().__init__()
        self.value, self.cfg = value, env_cfg
        self.discount = gamma ** (env_cfg.time_step * env_cfg.robot_v_pref)
        self.reward_scale = reward_scale
        self.drive = env_cfg.robot
        commands = action_set(env_cfg.robot, env_cfg.robot_v_pref, env_cfg.speed_samples, env_cfg.rotation_samples)
        self.register_buffer("actions", commands.float())

    def forward(
        self,
        robot_state: Tensor,
        human_states: Tensor,
        human_mask: Tensor | None = None,
        human_next: Tensor | None = None,
    ) -> tuple[Tensor, Tensor]:
        """robot_state [B, 8] (or [B, 9] with the heading), human_states [B, N, 5], human_mask [B, N] (bool: the
        humans seen; None: all), human_next [B, N, 5] or None -> action [B], values [B, 81]. The humans not
        seen take no part: neither in the step's collision and discomfort nor in V(s')."""
        dt, scene = self.cfg.time_step, self.cfg.scene
        goal, pos, radius = robot_state[..., 0:2], robot_state[..., 3:5], robot_state[..., 7]
        b_shape = robot_state.shape[:-1]
        a = self.actions.to(robot_state.dtype)  # [A, 2]
        n_act = a.shape[0]
        vel, heading = a.expand(*b_shape, n_act, 2), None  # [B, A, 2]: each action's world velocity
        if self.drive.has_heading:
            h = robot_state[..., 8:9].expand(*b_shape, n_act).reshape(-1)
            vel, heading = move(self.drive, h, vel.reshape(-1, 2), dt)
            vel, heading = vel.reshape(*b_shape, n_act, 2), heading.reshape(*b_shape, n_act)
        end = pos.unsqueeze(-2) + vel * dt  # [B, A, 2]

        rel_pos = (human_states[..., 0:2] - pos.unsqueeze(-2)).unsqueeze(-3)  # [B, 1, N, 2]
        rel_vel = human_states[..., 2:4].unsqueeze(-3) - vel.unsqueeze(-2)  # [B, A, N, 2]
        surface = closest_approach(rel_pos, rel_vel, dt) - human_states[..., 4].unsqueeze(-2) - radius[..., None, None]
        if human_mask is not None:
            surface = surface.masked_fill(~human_mask.unsqueeze(-2), torch.inf)
        d_min = surface.amin(-1)
        reached = (end - goal.unsqueeze(-2)).norm(dim=-1) < scene.robot_radius
        no_timeout = d_min.new_zeros(d_min.shape, dtype=bool)
        outcome, reward = outcome_and_reward(no_timeout, d_min < 0, reached, d_min, dt, self.cfg.reward)
        terminal = (outcome == Outcome.SUCCESS) | (outcome == Outcome.COLLISION)

        if human_next is None:
            human_next = human_states.clone()
            human_next[..., 0:2] = human_states[..., 0:2] + human_states[..., 2:4] * dt
        next_robot = robot_state.unsqueeze(-2).expand(*b_shape, n_act, robot_state.shape[-1]).clone()
        next_robot[..., 3:5] = end
        next_robot[..., 5:7] = vel
        if heading is not None:
            next_robot[..., 8] = heading
        humans = human_next.unsqueeze(-3).expand(*b_shape, n_act, *human_next.shape[-2:])
        maps = self.value.maps(human_next, human_mask)
        mask = None if human_mask is None else human_mask.unsqueeze(-2).expand(*b_shape, n_act, human_mask.shape[-1])
        v_next = self.value.net(next_robot, humans, None if maps is None else maps.unsqueeze(-3), mask).squeeze(-1)
        values = self.reward_scale * reward + self.discount * v_next * (~terminal)
        return values.argmax(-1), values


def build_value(policy_cfg: DictConfig, heading: bool = False) -> StateValue:
    """A fresh value network for ``lm_sarl`` or ``sarl`` as configured in the ``policy`` group; ``heading``:
    trained on a robot with a heading, which it reads."""
    if policy_cfg.name not in VALUE_POLICIES:
        raise ValueError(f"{policy_cfg.name!r} is not a value-network policy ({', '.join(VALUE_POLICIES)})")
    return StateValue(policy_cfg, heading)


def lookahead_policy(
    value: StateValue,
    policy_cfg: DictConfig,
    env_cfg: CrowdNavConfig,
    *,
    explore: bool = False,
    query_env: bool | None = None,
) -> tuple[TensorDictSequential, EGreedyModule]:
    """The acting policy (``action``, ``action_value``) and its epsilon-greedy module (in the policy only
    with ``explore``); ``query_env`` overrides ``policy_cfg.lookahead.query_env``."""
    la = policy_cfg.lookahead
    module = OneStepLookahead(value, env_cfg, float(la.gamma), float(la.reward_scale))
    query = bool(la.query_env) if query_env is None else query_env
    in_keys = [*STATE_KEYS, *(["human_next_states"] if query else [])]
    spec = Categorical(module.actions.shape[0])
    greedy = EGreedyModule(spec, eps_init=1.0, eps_end=0.1, annealing_num_steps=1)
    parts = [TensorDictModule(module, in_keys=in_keys, out_keys=["action", "action_value"])]
    return TensorDictSequential(*parts, *([greedy] if explore else [])), greedy


def env_transforms(policy_cfg: DictConfig) -> list[Transform]:
    """With ``lookahead.query_env`` the env adds the humans' true next states, with ``obstacle_nodes`` the
    obstacle points as static humans (after them, so the points stay put in the next states too)."""
    out: list[Transform] = [NextHumanStates()] if policy_cfg.lookahead.query_env else []
    return out + ([ObstacleNodes()] if policy_cfg.get("obstacle_nodes") else [])


def _build(name: str, policy_cfg: DictConfig, env_cfg: CrowdNavConfig, checkpoint: str | None):
    if checkpoint is None:
        raise ValueError(f"policy {name!r} is learned: pass checkpoint=PATH")
    ckpt = load_checkpoint(checkpoint, expected_policy=name)
    ckpt.check_obstacle_nodes(policy_cfg)
    # V(s) carries over to other kinematics: the lookahead moves the robot by this env's. A network
    # trained on a holonomic robot reads no heading.
    value = build_value(ckpt.config.policy, drive_config(getattr(ckpt.config.env, "robot", None)).has_heading)
    ckpt.load_nets({"value": value})
    # gamma and the reward scale are the units the network was trained in; query_env is how to act now.
    return lookahead_policy(value, ckpt.config.policy, env_cfg, query_env=bool(policy_cfg.lookahead.query_env))[0]


@register_policy("lm_sarl", action_type="discrete", transforms=env_transforms, needs_checkpoint=True)
def build_lm_sarl(policy_cfg: DictConfig, env_cfg: CrowdNavConfig, checkpoint: str | None) -> TensorDictSequential:
    """Greedy LM-SARL (value network with local maps) from a checkpoint."""
    return _build("lm_sarl", policy_cfg, env_cfg, checkpoint)


@register_policy("sarl", action_type="discrete", transforms=env_transforms, needs_checkpoint=True)
def build_sarl(policy_cfg: DictConfig, env_cfg: CrowdNavConfig, checkpoint: str | None) -> TensorDictSequential:
    """Greedy SARL (value network without local maps) from a checkpoint."""
    return _build("sarl", policy_cfg, env_cfg, checkpoint)
