"""CrowdNav's SARL value network and LM-SARL's local maps (Chen et al., ICRA 2019; CrowdNav ``sarl.py``).

Each human is paired with the robot in a robot-centric frame rotated so that +x points at the goal
(CrowdNav's ``rotate``, 13 features); LM-SARL appends a local map around each human: a grid of
``cells x cells`` squares of ``cell_size`` m in the frame of that human's velocity, holding per cell
(occupied, mean vx, mean vy) of the other humans in it (``build_occupancy_maps``). An MLP embeds every
pair, an attention MLP scores it against the crowd's mean embedding, and the attention-weighted
features with the robot's own state give V(s).
"""

from __future__ import annotations

import torch
from torch import Tensor, nn

from sgnav.models.st_ganet import mlp

SELF_FEATURES = 6
"""(distance to goal, v_pref, heading, radius, vx, vy) in the goal frame: the robot part of the pair."""
JOINT_FEATURES = 13
"""SELF_FEATURES + (px, py, vx, vy, radius, distance, radius sum) of one human in the goal frame."""


def joint_state(robot_state: Tensor, human_states: Tensor, heading: bool = False) -> Tensor:
    """CrowdNav's rotated robot-human pairs: robot_state [..., 8] (or [..., 9] with the heading),
    human_states [..., N, 5] -> [..., N, 13].

    Frame: origin at the robot, +x towards its goal. With ``heading`` the heading feature is the heading
    in that frame (rad, CrowdNav's ``theta - rot`` for a unicycle; robot_state [..., 9]); without, 0 as
    for CrowdNav's holonomic robot, whatever robot_state carries. Units m and m/s.
    """
    goal, v_pref, pos, vel, radius = robot_state[..., :8].split([2, 1, 2, 2, 1], dim=-1)
    to_goal = goal - pos
    rot = torch.atan2(to_goal[..., 1:2], to_goal[..., 0:1])
    theta = torch.zeros_like(v_pref)
    if heading:
        theta = robot_state[..., 8:9] - rot
        theta = torch.atan2(torch.sin(theta), torch.cos(theta))
    cos, sin = torch.cos(rot), torch.sin(rot)

    def rotate(v: Tensor, c: Tensor, s: Tensor) -> Tensor:
        return torch.stack((v[..., 0] * c + v[..., 1] * s, v[..., 1] * c - v[..., 0] * s), -1)

    robot = torch.cat(
        (
            torch.linalg.vector_norm(to_goal, dim=-1, keepdim=True),
            v_pref,
            theta,
            radius,
            rotate(vel, cos[..., 0], sin[..., 0]),
        ),
        -1,
    )
    n = human_states.shape[-2]
    c, s = cos.expand(*cos.shape[:-1], n), sin.expand(*sin.shape[:-1], n)
    offset = human_states[..., 0:2] - pos.unsqueeze(-2)
    h_radius = human_states[..., 4:5]
    human = torch.cat(
        (
            rotate(offset, c, s),
            rotate(human_states[..., 2:4], c, s),
            h_radius,
            torch.linalg.vector_norm(offset, dim=-1, keepdim=True),
            h_radius + radius.unsqueeze(-2),
        ),
        -1,
    )
    return torch.cat((robot.unsqueeze(-2).expand(*human.shape[:-1], SELF_FEATURES), human), -1)


def local_maps(
    human_states: Tensor, cells: int = 4, cell_size: float = 1.0, channels: int = 3, mask: Tensor | None = None
) -> Tensor:
    """LM-SARL's map around each human: human_states [..., N, 5] -> [..., N, cells * cells * channels];
    ``mask`` [..., N] (bool) leaves the humans not seen out of every map.

    The grid is centred on human i, axes along its velocity (the world axes when it stands still);
    cell index = cells * row + column, channels interleaved per cell as CrowdNav lays them out:
    1 channel (occupied), 2 (mean vx, vy of the others in the cell, in that frame) or 3 (both).
    """
    if channels not in (1, 2, 3):
        raise ValueError(f"local map channels must be 1, 2 or 3 (as CrowdNav), got {channels}")
    n = human_states.shape[-2]
    pos, vel = human_states[..., 0:2], human_states[..., 2:4]
    heading = torch.atan2(vel[..., 1], vel[..., 0])
    cos, sin = torch.cos(heading).unsqueeze(-1), torch.sin(heading).unsqueeze(-1)
    rel = pos.unsqueeze(-3) - pos.unsqueeze(-2)  # [..., i, j, 2]: human j seen from human i
    x = rel[..., 0] * cos + rel[..., 1] * sin
    y = rel[..., 1] * cos - rel[..., 0] * sin
    ix = torch.floor(x / cell_size + cells / 2)
    iy = torch.floor(y / cell_size + cells / 2)
    others = ~torch.eye(n, dtype=torch.bool, device=human_states.device)
    if mask is not None:
        others = others & mask.unsqueeze(-2)  # human j appears in i's map only when seen
    inside = (ix >= 0) & (ix < cells) & (iy >= 0) & (iy < cells) & others
    index = torch.where(inside, cells * iy + ix, 0).long()
    member = nn.functional.one_hot(index, cells * cells).to(human_states.dtype) * inside.unsqueeze(-1)  # [..., i, j, K]
    count = member.sum(-2)  # [..., i, K]
    occupied = (count > 0).to(human_states.dtype)
    vj = vel.unsqueeze(-3)  # [..., 1, j, 2]
    vx = vj[..., 0] * cos + vj[..., 1] * sin
    vy = vj[..., 1] * cos - vj[..., 0] * sin
    mean_vx = (member * vx.unsqueeze(-1)).sum(-2) / count.clamp_min(1)
    mean_vy = (member * vy.unsqueeze(-1)).sum(-2) / count.clamp_min(1)
    parts = {1: (occupied,), 2: (mean_vx, mean_vy), 3: (occupied, mean_vx, mean_vy)}[channels]
    return torch.stack(parts, -1).flatten(-2)


class SARLValue(nn.Module):
    """V(s) [..., 1] from the robot state [..., 8], the humans [..., N, 5] and optional local maps [..., N, M].

    CrowdNav's ``ValueNetwork``: e = mlp1(pair) (ReLU after the last layer), f = mlp2(e), score =
    attention([e, mean_i e]), softmax over the humans, V = mlp3([self state, sum_i w_i f_i]). With
    ``heading`` it reads the robot's heading (robot_state [..., 9], :func:`joint_state`).
    """

    def __init__(
        self,
        map_dim: int = 0,
        mlp1: tuple[int, ...] = (150, 100),
        mlp2: tuple[int, ...] = (100, 50),
        attention: tuple[int, ...] = (100, 100),
        mlp3: tuple[int, ...] = (150, 100, 100),
        global_state: bool = True,
        heading: bool = False,
    ) -> None:
        super().__init__()
        self.map_dim, self.global_state, self.heading = map_dim, global_state, heading
        self.mlp1 = mlp([JOINT_FEATURES + map_dim, *mlp1], last_activation=True)
        self.mlp2 = mlp([mlp1[-1], *mlp2])
        self.attention_mlp = mlp([mlp1[-1] * (2 if global_state else 1), *attention, 1])
        self.mlp3 = mlp([mlp2[-1] + SELF_FEATURES, *mlp3, 1])

    def forward(
        self, robot_state: Tensor, human_states: Tensor, local_map: Tensor | None = None, mask: Tensor | None = None
    ) -> Tensor:
        value, _ = self.value_and_attention(robot_state, human_states, local_map, mask)
        return value

    def value_and_attention(
        self,
        robot_state: Tensor,
        human_states: Tensor,
        local_map: Tensor | None = None,
        mask: Tensor | None = None,
    ) -> tuple[Tensor, Tensor]:
        """V [..., 1] and the attention weights over the humans [..., N]; ``mask`` [..., N] (bool, None: all)
        pools over the seen humans only (weight 0 for the others; no crowd term when none is seen)."""
        found = 0 if local_map is None else local_map.shape[-1]
        if found != self.map_dim:
            raise ValueError(f"SARLValue expects local maps of {self.map_dim} features per human, got {found}")
        pairs = joint_state(robot_state, human_states, self.heading)
        if local_map is not None:
            pairs = torch.cat((pairs, local_map.expand(*pairs.shape[:-1], self.map_dim)), -1)
        e = self.mlp1(pairs)
        f = self.mlp2(e)
        if mask is None:
            mean = e.mean(-2, keepdim=True)
        else:
            keep = mask.unsqueeze(-1).to(e.dtype)
            mean = (e * keep).sum(-2, keepdim=True) / keep.sum(-2, keepdim=True).clamp_min(1.0)
        att_in = torch.cat((e, mean.expand_as(e)), -1) if self.global_state else e
        scores = self.attention_mlp(att_in).squeeze(-1)
        if mask is not None:
            scores = scores.masked_fill(~mask, -torch.inf)
        weights = torch.softmax(scores, -1)
        if mask is not None:
            weights = torch.where(mask.any(-1, keepdim=True), weights, torch.zeros_like(weights))
        crowd = (weights.unsqueeze(-1) * f).sum(-2)
        return self.mlp3(torch.cat((pairs[..., 0, :SELF_FEATURES], crowd), -1)), weights
