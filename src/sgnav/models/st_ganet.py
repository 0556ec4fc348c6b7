"""ST-GANet: spatial-temporal graph attention network (paper §3.2).

For each of the T+1 time slices a graph attention network (its own weights) lets the robot attend
over itself and the humans of that slice; the T+1 spatial relation embeddings then run through an
LSTM in time order, and its last hidden state is the influence embedding h of the crowd on the robot.
Attention pools over the humans, so any number of humans works and the output does not depend on
their order.
"""

from __future__ import annotations

import math

import torch
from torch import Tensor, nn


def mlp(sizes: list[int], *, last_activation: bool = False) -> nn.Sequential:
    """Fully connected layers with ReLU between them (and after the last one when asked)."""
    layers: list[nn.Module] = []
    for i, (a, b) in enumerate(zip(sizes[:-1], sizes[1:], strict=True)):
        layers.append(nn.Linear(a, b))
        if i < len(sizes) - 2 or last_activation:
            layers.append(nn.ReLU())
    return nn.Sequential(*layers)


class GANet(nn.Module):
    """One time slice: the robot's query over the keys/values of {robot, humans}, then a projection.

    Implements paper Eq. 6-7: w = softmax(Q_s K^T / sqrt(d_K)), h~ = W_p sum_j w_j V_j, with
    W_q, W_k, W_v, W_p all ``dim x dim``.
    """

    def __init__(self, dim: int = 50) -> None:
        super().__init__()
        self.query = nn.Linear(dim, dim, bias=False)
        self.key = nn.Linear(dim, dim, bias=False)
        self.value = nn.Linear(dim, dim, bias=False)
        self.proj = nn.Linear(dim, dim, bias=False)
        self.scale = 1.0 / math.sqrt(dim)

    def forward(self, robot: Tensor, humans: Tensor, mask: Tensor | None = None) -> tuple[Tensor, Tensor]:
        """robot [..., D], humans [..., N, D], mask [..., N] (bool, False: not attended) -> embedding [..., D]
        and attention weights [..., N + 1].

        Weight 0 is the robot's attention to itself, weights 1.. those to the humans in input order; a
        masked-out human gets weight 0 and changes nothing.
        """
        nodes = torch.cat((robot.unsqueeze(-2), humans), dim=-2)
        q = self.query(robot).unsqueeze(-2)
        scores = (q * self.key(nodes)).sum(-1) * self.scale
        if mask is not None:
            keep = torch.cat((torch.ones_like(mask[..., :1]), mask), dim=-1)
            scores = scores.masked_fill(~keep, -torch.inf)
        weights = torch.softmax(scores, dim=-1)
        pooled = (weights.unsqueeze(-1) * self.value(nodes)).sum(-2)
        return self.proj(pooled), weights


class STGANet(nn.Module):
    """Encode robot features [..., Fr] and a human history [..., T+1, N, Fh] into h [..., hidden].

    Args:
        robot_dim: robot feature size (``sgnav.models.frames.ROBOT_FEATURES`` for the goal frame).
        human_dim: per-human feature size (``HUMAN_FEATURES``).
        history: T, the number of past frames besides the current one.
        embed_dim: size of the state embeddings and of W_q, W_k, W_v, W_p (paper: 50).
        hidden_dim: LSTM hidden size.
    """

    def __init__(self, robot_dim: int, human_dim: int, history: int = 3, embed_dim: int = 50, hidden_dim: int = 50):
        super().__init__()
        if history < 0:
            raise ValueError(f"history must be >= 0, got {history}")
        self.history = history
        self.robot_encoder = mlp([robot_dim, embed_dim], last_activation=True)
        self.human_encoder = mlp([human_dim, embed_dim], last_activation=True)
        self.ganets = nn.ModuleList(GANet(embed_dim) for _ in range(history + 1))
        self.lstm = nn.LSTM(embed_dim, hidden_dim, batch_first=True)
        self.hidden_dim = hidden_dim

    def forward(self, robot: Tensor, human_history: Tensor, mask: Tensor | None = None) -> tuple[Tensor, Tensor]:
        """Returns h [..., hidden] and the attention weights [..., T+1, N + 1] (robot first); ``mask``
        [..., T+1, N] (bool) leaves out the humans not known in a frame."""
        frames = human_history.shape[-3]
        if frames != self.history + 1:
            raise ValueError(
                f"STGANet expects {self.history + 1} frames of human history (T={self.history}), got {frames}"
            )
        r = self.robot_encoder(robot)
        h = self.human_encoder(human_history)
        masks = [None if mask is None else mask[..., k, :] for k in range(frames)]
        slices, weights = zip(*(g(r, h[..., k, :, :], masks[k]) for k, g in enumerate(self.ganets)), strict=True)
        seq = torch.stack(slices, dim=-2)
        batch = seq.shape[:-2]
        _, (h_n, _) = self.lstm(seq.reshape(-1, frames, seq.shape[-1]))
        return h_n[-1].reshape(*batch, self.hidden_dim), torch.stack(weights, dim=-2)
