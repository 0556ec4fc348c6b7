"""Robot action set, CrowdNav's continuous closest-approach distance and the segment distance for obstacles."""

from __future__ import annotations

import math

import torch
from torch import Tensor


def action_velocities(
    v_pref: float = 1.0, speed_samples: int = 5, rotation_samples: int = 16, *, dtype: torch.dtype = torch.float32
) -> Tensor:
    """CrowdNav's holonomic action set as velocities [1 + rotations * speeds, 2] (m/s).

    Index 0 stops; then rotation-major, speeds (e^(i/S) - 1)/(e - 1) * v_pref for i = 1..S,
    headings 2*pi*j/R in the world frame (``itertools.product(rotations, speeds)`` in CrowdNav).
    """
    speeds = torch.tensor(
        [(math.exp((i + 1) / speed_samples) - 1) / (math.e - 1) * v_pref for i in range(speed_samples)],
        dtype=torch.float64,
    )
    rotations = torch.arange(rotation_samples, dtype=torch.float64) * (2 * math.pi / rotation_samples)
    rot, spd = torch.meshgrid(rotations, speeds, indexing="ij")
    moves = torch.stack((spd * torch.cos(rot), spd * torch.sin(rot)), dim=-1).reshape(-1, 2)
    return torch.cat((moves.new_zeros(1, 2), moves)).to(dtype)


def closest_approach(rel_pos: Tensor, rel_vel: Tensor, dt: float) -> Tensor:
    """Smallest distance (m) to the origin of the segment rel_pos -> rel_pos + rel_vel * dt.

    Shapes [..., 2] -> [...]. This is CrowdNav's ``point_to_segment_dist`` applied to the
    human's position relative to the robot, which makes collision checking continuous in time.
    """
    seg = rel_vel * dt
    seg_sq = (seg * seg).sum(-1)
    u = -(rel_pos * seg).sum(-1) / torch.where(seg_sq > 0, seg_sq, torch.ones_like(seg_sq))
    u = torch.where(seg_sq > 0, u.clamp(0.0, 1.0), torch.zeros_like(u))
    closest = rel_pos + u.unsqueeze(-1) * seg
    return torch.linalg.vector_norm(closest, dim=-1)


def _point_segment(px: Tensor, py: Tensor, ax: Tensor, ay: Tensor, bx: Tensor, by: Tensor) -> Tensor:
    """Distance (m) from the point (px, py) to the segment a -> b (a point where a = b); components [...]."""
    abx, aby = bx - ax, by - ay
    seg_sq = abx * abx + aby * aby
    t = ((px - ax) * abx + (py - ay) * aby) / torch.where(seg_sq > 0, seg_sq, torch.ones_like(seg_sq))
    t = torch.where(seg_sq > 0, t.clamp(0.0, 1.0), torch.zeros_like(t))
    dx, dy = px - (ax + t * abx), py - (ay + t * aby)
    return torch.sqrt(dx * dx + dy * dy)


def _orient(ax: Tensor, ay: Tensor, bx: Tensor, by: Tensor, cx: Tensor, cy: Tensor) -> Tensor:
    """> 0 when c lies left of the line a -> b."""
    return (bx - ax) * (cy - ay) - (by - ay) * (cx - ax)


def segment_distance(p0: Tensor, p1: Tensor, q0: Tensor, q1: Tensor) -> Tensor:
    """Smallest distance (m) between the segments p0 -> p1 and q0 -> q1; [..., 2] each, broadcast -> [...].

    Zero where they cross; otherwise the nearest of the four endpoint-to-segment distances (which covers
    touching and overlapping segments). With p the robot's path over a step and q an obstacle edge, this
    is the continuous clearance to a static edge, as ``closest_approach`` is to a moving human.
    """
    (ax, ay), (bx, by), (cx, cy), (dx, dy) = (t.unbind(-1) for t in (p0, p1, q0, q1))
    crossing = (_orient(cx, cy, dx, dy, ax, ay) * _orient(cx, cy, dx, dy, bx, by) < 0) & (
        _orient(ax, ay, bx, by, cx, cy) * _orient(ax, ay, bx, by, dx, dy) < 0
    )
    nearest = torch.minimum(
        torch.minimum(_point_segment(ax, ay, cx, cy, dx, dy), _point_segment(bx, by, cx, cy, dx, dy)),
        torch.minimum(_point_segment(cx, cy, ax, ay, bx, by), _point_segment(dx, dy, ax, ay, bx, by)),
    )
    return torch.where(crossing, torch.zeros_like(nearest), nearest)


def preferred_velocity(pos: Tensor, goal: Tensor) -> Tensor:
    """CrowdNav's ORCA preferred velocity [..., 2]: unit vector to the goal, the raw offset within 1 m."""
    offset = goal - pos
    dist = torch.linalg.vector_norm(offset, dim=-1, keepdim=True)
    return torch.where(dist > 1.0, offset / dist.clamp_min(1e-12), offset)


def subgoal_offsets(distance: float = 2.0, *, dtype: torch.dtype = torch.float32) -> Tensor:
    """The paper's 6 high-level actions [6, 2] (m) in the goal-aligned frame (+y points at the goal).

    distance * (cos a, sin a) for a in {0, pi/4, pi/2, 3pi/4, pi}, then (0, 0) (stay).
    """
    angles = torch.arange(5, dtype=torch.float64) * (math.pi / 4)
    ring = distance * torch.stack((torch.cos(angles), torch.sin(angles)), dim=-1)
    return torch.cat((ring, ring.new_zeros(1, 2))).to(dtype)


def subgoal_position(robot_state: Tensor, subgoal: Tensor, offsets: Tensor) -> Tensor:
    """World position [..., 2] (m) of high-level action ``subgoal`` [...] taken in state ``robot_state`` [..., 8].

    The offset is rotated from the goal-aligned frame (+y towards the goal) into the world and added
    to the robot's position; the subgoal then stays fixed in the world until the next decision.
    """
    goal, pos = robot_state[..., 0:2], robot_state[..., 3:5]
    to_goal = goal - pos
    phi = torch.atan2(to_goal[..., 1], to_goal[..., 0]) - math.pi / 2
    local = offsets.to(robot_state.dtype)[subgoal.long()]
    cos, sin = torch.cos(phi), torch.sin(phi)
    world = torch.stack((cos * local[..., 0] - sin * local[..., 1], sin * local[..., 0] + cos * local[..., 1]), -1)
    return pos + world
