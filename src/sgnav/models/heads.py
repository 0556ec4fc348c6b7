"""Q-networks: an ST-GANet encoder and a three-layer head (paper §3.3-3.4)."""

from __future__ import annotations

import torch
from torch import Tensor, nn

from sgnav.models.features import HEADING_FEATURES, HUMAN_FEATURES, ROBOT_FEATURES, human_features, robot_features
from sgnav.models.st_ganet import STGANet, mlp


class STGANetQ(nn.Module):
    """Action values [..., num_actions] from the robot state, the human history and optional extras.

    h = ST-GANet(robot, history); Q = MLP([h, robot features, extras]). The low level passes the subgoal
    offset s_sg = p_sg - p (m) as ``extra`` (``extra_dim=2``); the high level passes none. With
    ``heading`` the robot state carries the heading ([..., 9]) and its features its cos and sin.
    """

    def __init__(
        self,
        num_actions: int,
        history: int = 3,
        extra_dim: int = 0,
        embed_dim: int = 50,
        hidden_dim: int = 50,
        head_sizes: tuple[int, ...] = (150, 100),
        heading: bool = False,
    ) -> None:
        super().__init__()
        self.extra_dim, self.state_dim = extra_dim, 9 if heading else 8
        robot_dim = ROBOT_FEATURES + (HEADING_FEATURES if heading else 0)
        self.encoder = STGANet(robot_dim, HUMAN_FEATURES, history, embed_dim, hidden_dim)
        self.head = mlp([hidden_dim + robot_dim + extra_dim, *head_sizes, num_actions])

    def forward(
        self, robot_state: Tensor, human_history: Tensor, mask: Tensor | None = None, extra: Tensor | None = None
    ) -> Tensor:
        """robot_state [..., 8] ([..., 9] with the heading), human_history [..., T+1, N, 5], mask
        [..., T+1, N] (bool: the human is known in that frame; None: all are), extra [..., extra_dim]
        -> Q [..., num_actions]."""
        if robot_state.shape[-1] != self.state_dim:
            raise ValueError(f"STGANetQ expects a robot_state of {self.state_dim} values, got {robot_state.shape[-1]}")
        if (extra is None) != (self.extra_dim == 0) or (extra is not None and extra.shape[-1] != self.extra_dim):
            found = None if extra is None else extra.shape[-1]
            raise ValueError(f"STGANetQ expects {self.extra_dim} extra input features, got {found}")
        rf = robot_features(robot_state)
        h, _ = self.encoder(rf, human_features(robot_state, human_history), mask)
        parts = (h, rf) if extra is None else (h, rf, extra)
        return self.head(torch.cat(parts, dim=-1))

    def attention(self, robot_state: Tensor, human_history: Tensor, mask: Tensor | None = None) -> Tensor:
        """The encoder's attention weights [..., T+1, N + 1] (robot first) for the inputs of :meth:`forward`."""
        rf = robot_features(robot_state)
        return self.encoder(rf, human_features(robot_state, human_history), mask)[1]
