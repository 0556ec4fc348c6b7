"""A 2D LiDAR on the robot: beams ray-cast against the humans' discs and the obstacles' edges.

``beams`` rays fan out over ``fov`` (the whole angle, centred on the robot's heading, as the sensor's
field of view is), at the centres of equal angular bins: beam k points at
``heading - fov / 2 + fov * (k + 0.5) / beams``, so a 360-beam, 2 pi scan has one beam per degree and an
odd count has a beam straight ahead. Each beam reports the distance (m) from the robot's centre to the
first disc or edge it meets, ``range`` when nothing is within range (no return). A beam starting inside
a disc reports 0. Returns carry Gaussian noise (``noise`` m, clipped to [0, range]); a dropped beam
(probability ``dropout``) reports no return. The draws are a pure function of the scenario seed, the step
and the beam, as the sensor's are, from a stream of their own.

social-jym's LaserNav casts against two leg discs per human and adds salt-and-pepper noise; here a human
is its disc (the body the robot collides with) and noise is Gaussian, with dropout for missed returns.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import torch
from torch import Tensor

from sgnav.sim.draws import normal_pair, uniforms
from sgnav.sim.lidar_kernel import scan_beams

# Keys the LiDAR's draws apart from the human sensor's, which use the scenario seed itself.
_STREAM = 0x4C69444152  # "LiDAR"


@dataclass(frozen=True)
class LidarConfig:
    """The scan's geometry and errors (see the module's docstring); ``beams`` 0: no LiDAR."""

    beams: int = 0
    fov: float = 2 * math.pi
    range: float = 10.0
    noise: float = 0.0
    dropout: float = 0.0

    def __post_init__(self) -> None:
        if isinstance(self.beams, bool) or not isinstance(self.beams, int) or self.beams < 0:
            raise ValueError(f"lidar beams must be an integer >= 0, got {self.beams!r}")
        if not 0 < self.fov <= 2 * math.pi:
            raise ValueError(f"lidar fov must be in (0, 2 pi] rad, got {self.fov!r}")
        if not 0 < self.range < math.inf:
            raise ValueError(f"lidar range must be a finite distance > 0 m, got {self.range!r}")
        if self.noise < 0:
            raise ValueError(f"lidar noise must be >= 0 m, got {self.noise!r}")
        if not 0 <= self.dropout < 1:
            raise ValueError(f"lidar dropout must be in [0, 1), got {self.dropout!r}")


def beam_angles(cfg: LidarConfig, dtype: torch.dtype = torch.float64, device: torch.device | str = "cpu") -> Tensor:
    """The beams' angles relative to the heading [beams] (rad), at the centres of equal bins over ``fov``."""
    k = torch.arange(cfg.beams, dtype=dtype, device=device)
    return -cfg.fov / 2 + cfg.fov * (k + 0.5) / cfg.beams


def ray_disc(origin: Tensor, direction: Tensor, centre: Tensor, radius: Tensor) -> Tensor:
    """Distance along unit rays to discs [B, N, R] (m; inf where missed).

    ``origin`` [B, 2], ``direction`` [B, R, 2] unit vectors, ``centre`` [B, N, 2], ``radius`` [B, N] (m). A ray
    starting inside a disc meets it at 0.
    """
    rel = centre - origin.unsqueeze(1)  # [B, N, 2]
    along = torch.einsum("bnc,brc->bnr", rel, direction)
    inside = ((rel * rel).sum(-1) - radius * radius).unsqueeze(-1)  # [B, N, 1], < 0 when the origin is inside
    disc = along * along - inside
    t = along - torch.sqrt(disc.clamp_min(0.0))
    t = torch.where(inside <= 0, torch.zeros_like(t), t)
    return torch.where((disc >= 0) & (t >= 0), t, torch.full_like(t, torch.inf))


def ray_segment(origin: Tensor, direction: Tensor, starts: Tensor, ends: Tensor) -> Tensor:
    """Distance along unit rays to segments [B, E, R] (m; inf where missed or parallel).

    ``origin`` [B, 2], ``direction`` [B, R, 2] unit vectors, ``starts``, ``ends`` [E, 2] (m).
    """
    edge = (ends - starts).unsqueeze(0).unsqueeze(2)  # [1, E, 1, 2]
    w = (starts.unsqueeze(0) - origin.unsqueeze(1)).unsqueeze(2)  # [B, E, 1, 2]
    d = direction.unsqueeze(1)  # [B, 1, R, 2]
    denom = d[..., 0] * edge[..., 1] - d[..., 1] * edge[..., 0]
    # origin + t d = start + s edge, solved by Cramer's rule.
    safe = torch.where(denom.abs() > 1e-12, denom, torch.ones_like(denom))
    t = (w[..., 0] * edge[..., 1] - w[..., 1] * edge[..., 0]) / safe
    s = (w[..., 0] * d[..., 1] - w[..., 1] * d[..., 0]) / safe
    hit = (denom.abs() > 1e-12) & (t >= 0) & (s >= 0) & (s <= 1)
    return torch.where(hit, t, torch.full_like(t, torch.inf))


def cast_beams_torch(
    robot_pos: Tensor, angle: Tensor, human_pos: Tensor, human_radius: Tensor, edges: tuple[Tensor, Tensor] | None
) -> Tensor:
    """The first disc or edge along each beam at world ``angle`` [B, R] (rad), [B, R] (m; inf where none)."""
    direction = torch.stack((torch.cos(angle), torch.sin(angle)), dim=-1)
    hits = torch.full(angle.shape, torch.inf, dtype=angle.dtype, device=angle.device)
    if human_pos.shape[1]:
        hits = torch.minimum(hits, ray_disc(robot_pos, direction, human_pos, human_radius).amin(1))
    if edges is not None and edges[0].shape[0]:
        starts, ends = (e.to(hits.dtype) for e in edges)
        hits = torch.minimum(hits, ray_segment(robot_pos, direction, starts, ends).amin(1))
    return hits


def scan(
    cfg: LidarConfig,
    robot_pos: Tensor,
    heading: Tensor,
    human_pos: Tensor,
    human_radius: Tensor,
    edges: tuple[Tensor, Tensor] | None,
    seed: Tensor,
    step: Tensor,
    compiled: bool | None = None,
) -> Tensor:
    """The LiDAR's ranges [B, beams] (m, in [0, range]), beams ordered by angle from the heading's right;
    ``compiled``: by the CPU kernel (``sgnav.sim.lidar_kernel``: casting, noise and dropout; None: on the
    CPU), else by tensor operations.

    ``robot_pos`` [B, 2] (m), ``heading`` [B] (rad), ``human_pos`` [B, N, 2], ``human_radius`` [B, N] (m),
    ``edges``: the obstacles' edges (starts [E, 2], ends [E, 2]) or None; ``seed``, ``step`` [B] key the draws.
    """
    offsets = beam_angles(cfg, heading.dtype, heading.device)
    seed = seed.to(torch.int64) ^ _STREAM
    if heading.device.type == "cpu" if compiled is None else compiled:
        none = np.zeros((0, 2))
        starts, ends = (e.numpy() for e in edges) if edges is not None else (none, none)
        arrays = (t.numpy() for t in (robot_pos, heading, human_pos, human_radius))
        errors = (cfg.range, cfg.noise, cfg.dropout)
        out = scan_beams(*arrays, starts, ends, offsets.numpy(), cfg.fov, errors, seed.numpy(), step.numpy())
        return torch.from_numpy(out).to(heading.dtype)
    hits = cast_beams_torch(robot_pos, heading.unsqueeze(-1) + offsets, human_pos, human_radius, edges)
    returned = hits <= cfg.range
    if cfg.noise > 0 or cfg.dropout > 0:
        u = uniforms(seed, step, cfg.beams, 3).to(hits.dtype)
        if cfg.noise > 0:
            z = normal_pair(u[..., 0], u[..., 1])[0]
            hits = (hits + cfg.noise * z).clamp(0.0, cfg.range)
        if cfg.dropout > 0:
            returned &= u[..., 2] >= cfg.dropout
    return torch.where(returned, hits, torch.full_like(hits, cfg.range))
