"""What the robot's sensor sees of the humans: field of view, range, occlusion, noise and dropout
(its LiDAR: ``sgnav.sim.lidar``).

A human is seen in a step when its centre lies within ``range`` of the robot's and within the field
of view (``fov``, the whole angle, centred on the robot's heading: a unicycle's or a differential
drive's own, a holonomic robot's direction of motion, the goal's at the start), when no other human's
disc and no obstacle edge crosses the line of sight from the robot's centre to its centre
(``occlusion``), and when the detection is not dropped (probability ``dropout``). A seen human's
position and velocity carry Gaussian noise (``position_noise`` m, ``velocity_noise`` m/s, each axis).
The draws are a pure function of the scenario seed, the step and the human, so an episode observes the
same whatever the batch. These are the tensor operations (any device); ``sgnav.sim.sensor_kernel`` does
:func:`visible` and :func:`observe` in one compiled pass on the CPU.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import torch
from torch import Tensor

from sgnav.sim.draws import normal_pair, uniforms
from sgnav.sim.kinematics import segment_distance
from sgnav.sim.lidar import LidarConfig


@dataclass(frozen=True)
class SensorConfig:
    """The robot's view of the humans (see the module's docstring); the defaults see everything exactly."""

    fov: float = 2 * math.pi
    range: float = math.inf
    occlusion: bool = False
    position_noise: float = 0.0
    velocity_noise: float = 0.0
    dropout: float = 0.0
    lidar: LidarConfig = LidarConfig()
    """A 2D LiDAR beside the human detector (``sgnav.sim.lidar``; none by default)."""

    def __post_init__(self) -> None:
        if not 0 < self.fov <= 2 * math.pi:
            raise ValueError(f"fov must be in (0, 2 pi] rad, got {self.fov!r}")
        if not self.range > 0:
            raise ValueError(f"range must be > 0 m, got {self.range!r}")
        if self.position_noise < 0 or self.velocity_noise < 0:
            raise ValueError("noise standard deviations must be >= 0")
        if not 0 <= self.dropout < 1:
            raise ValueError(f"dropout must be in [0, 1), got {self.dropout!r}")

    @property
    def directional(self) -> bool:
        """Whether what the robot observes depends on where it faces (a holonomic robot then faces where it
        moves)."""
        return not self.exact or self.lidar.beams > 0

    @property
    def exact(self) -> bool:
        """Whether every human is seen, exactly (CrowdNav's robot)."""
        return (
            self.fov >= 2 * math.pi
            and math.isinf(self.range)
            and not self.occlusion
            and self.position_noise == 0
            and self.velocity_noise == 0
            and self.dropout == 0
        )


def visible(
    cfg: SensorConfig,
    robot_pos: Tensor,
    heading: Tensor,
    human_pos: Tensor,
    human_radius: Tensor,
    edges: tuple[Tensor, Tensor] | None = None,
) -> Tensor:
    """Which humans the sensor can see, [B, N] (bool): within range and field of view, not occluded.

    ``robot_pos`` [B, 2] (m), ``heading`` [B] (rad), ``human_pos`` [B, N, 2], ``human_radius`` [B, N] (m);
    ``edges``: the obstacles' edges (starts [E, 2], ends [E, 2]) that block the view when occluding.
    """
    rel = human_pos - robot_pos.unsqueeze(1)
    dist = torch.linalg.vector_norm(rel, dim=-1)
    seen = dist <= cfg.range
    if cfg.fov < 2 * math.pi:
        off = torch.atan2(rel[..., 1], rel[..., 0]) - heading.unsqueeze(1)
        off = torch.atan2(torch.sin(off), torch.cos(off))
        seen &= off.abs() <= cfg.fov / 2
    if cfg.occlusion and human_pos.shape[1] > 1:
        # Human i hides human j when i is nearer and its disc crosses the sight line to j's centre.
        seg = rel.unsqueeze(1)  # [B, 1, N(j), 2]
        other = rel.unsqueeze(2)  # [B, N(i), 1, 2]
        seg_sq = (seg * seg).sum(-1).clamp_min(1e-12)
        u = ((other * seg).sum(-1) / seg_sq).clamp(0.0, 1.0)
        gap = torch.linalg.vector_norm(other - u.unsqueeze(-1) * seg, dim=-1)  # [B, i, j]
        n = human_pos.shape[1]
        hides = (gap < human_radius.unsqueeze(2)) & (dist.unsqueeze(2) < dist.unsqueeze(1))
        hides &= ~torch.eye(n, dtype=torch.bool, device=human_pos.device)
        seen &= ~hides.any(1)
    if cfg.occlusion and edges is not None and edges[0].shape[0]:
        starts, ends = (e.to(human_pos.dtype) for e in edges)
        sight = segment_distance(robot_pos[:, None, None, :], human_pos.unsqueeze(2), starts, ends)  # [B, N, E]
        seen &= ~(sight <= 0).any(-1)
    return seen


def observe(cfg: SensorConfig, seen: Tensor, human_states: Tensor, seed: Tensor, step: Tensor) -> tuple[Tensor, Tensor]:
    """The humans as the sensor reports them: (states [B, N, 5], mask [B, N]).

    ``seen`` [B, N] from :func:`visible`; ``human_states`` [B, N, 5] the true position, velocity, radius;
    ``seed``, ``step`` [B] key the draws. Dropped or unseen humans are masked out and zeroed; the radius
    is reported exactly.
    """
    noisy = cfg.position_noise > 0 or cfg.velocity_noise > 0
    if not noisy and cfg.dropout == 0:
        return torch.where(seen.unsqueeze(-1), human_states, torch.zeros_like(human_states)), seen.clone()
    u = uniforms(seed, step, human_states.shape[1], 5)
    mask = seen & (u[..., 4] >= cfg.dropout) if cfg.dropout > 0 else seen
    out = human_states.clone()
    if noisy:
        # Box-Muller: two pairs of uniforms give four independent standard normals.
        z = torch.stack((*normal_pair(u[..., 0], u[..., 1]), *normal_pair(u[..., 2], u[..., 3])), dim=-1)
        z = z.to(out.dtype)
        out[..., 0:2] += cfg.position_noise * z[..., 0:2]
        out[..., 2:4] += cfg.velocity_noise * z[..., 2:4]
    out = torch.where(mask.unsqueeze(-1), out, torch.zeros_like(out))
    return out, mask


def kernel_params(cfg: SensorConfig) -> np.ndarray:
    """``cfg`` as ``sgnav.sim.sensor_kernel.sense_scenes`` takes it: (fov rad, range m, position noise m,
    velocity noise m/s, dropout), float64."""
    return np.array([cfg.fov, cfg.range, cfg.position_noise, cfg.velocity_noise, cfg.dropout], dtype=np.float64)
