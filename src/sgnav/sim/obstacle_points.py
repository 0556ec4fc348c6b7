"""What the robot observes of the static obstacles: the closest point of each of its K nearest edges."""

from __future__ import annotations

import torch
from torch import Tensor


def nearest_edge_points(pos: Tensor, starts: Tensor, ends: Tensor, k: int) -> Tensor:
    """The closest point of each of the ``k`` obstacle edges nearest to each robot, nearest first.

    Args:
        pos: robot positions [B, 2] (m, world frame).
        starts: the edges' first end points [E, 2] (m; ``sgnav.sim.obstacles.ObstacleSet.edges``).
        ends: the edges' second end points [E, 2] (m).
        k: how many points each robot gets (>= 0).

    Returns:
        [B, k, 3]: x, y (m, world frame, as ``human_states``) and 1 for a real point; rows beyond the E
        edges are (0, 0, 0), so a policy can mask them.
    """
    b, e = pos.shape[0], starts.shape[0]
    out = pos.new_zeros(b, k, 3)
    m = min(k, e)
    if m == 0:
        return out
    ab = ends - starts
    t = (((pos.unsqueeze(1) - starts) * ab).sum(-1) / (ab * ab).sum(-1)).clamp(0.0, 1.0)
    closest = starts + t.unsqueeze(-1) * ab  # [B, E, 2]
    dist = torch.linalg.vector_norm(closest - pos.unsqueeze(1), dim=-1)
    idx = torch.topk(dist, m, dim=-1, largest=False, sorted=True).indices
    out[:, :m, :2] = closest.gather(1, idx.unsqueeze(-1).expand(b, m, 2))
    out[:, :m, 2] = 1.0
    return out
