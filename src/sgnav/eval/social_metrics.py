"""The social-navigation benchmarks' metrics, accumulated step by step over a batch of episodes.

Definitions and sources (every distance between a robot and a human is between their discs' surfaces,
``|p_h - p_r| - r_h - r_r``, floored at 0, as HuNavSim measures it):

- ``spl``: success weighted by path length, ``success * min(1, |goal - start| / path length)``
  (Anderson et al. 2018, "On Evaluation of Embodied Navigation Agents"; social-jym's ``episodic_spl``).
  The straight line is the shortest path only where no wall stands in the way.
- ``path_irregularity`` (rad/m): the angle between the robot's heading and the direction to its goal,
  summed over the steps and divided by the path length (SocNavBench). A holonomic robot's heading is
  the direction it moved in that step; a step without motion keeps the previous heading, and steps
  before the first motion add nothing.
- ``jerk``, ``jerk_max`` (m/s^3): the mean and the largest norm over the episode of the third finite
  difference of the positions, ``(v_{t+1} - 2 v_t + v_{t-1}) / dt^2`` with ``v_t = (p_{t+1} - p_t) / dt``
  (social-jym's ``average_jerk``; SocNavBench); undefined under three steps.
- ``min_ttc`` (s): the smallest time to collision over the episode's steps and humans, each pair
  moving on at its current velocity until the discs touch (0 while they overlap; infinite when no
  pair is ever on a collision course) (SocNavBench's time to collision).
- ``intimate_share``, ``personal_share``, ``social_share``: the share of the steps at which the closest
  human is nearer than 0.45 m, within 0.45-1.2 m, within 1.2-3.6 m (Hall's proxemic zones as
  HuNavSim counts them).
- ``space_compliance``: the share of the steps at which every human is farther than 0.5 m
  (social-jym's ``space_compliance`` with its ``personal_space`` of 0.5 m).

A step's distances are taken at its end, after the robot and the humans moved.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch
from torch import Tensor

INTIMATE_M = 0.45
"""Hall's intimate zone ends here (m, HuNavSim's ``intimate`` distance)."""
PERSONAL_M = 1.2
"""Hall's personal zone ends here (m, HuNavSim)."""
SOCIAL_M = 3.6
"""Hall's social zone ends here (m, HuNavSim)."""
PERSONAL_SPACE_M = 0.5
"""social-jym's personal space for space compliance (m)."""

FIELDS = (
    "spl",
    "path_irregularity",
    "jerk",
    "jerk_max",
    "min_ttc",
    "intimate_share",
    "personal_share",
    "social_share",
    "space_compliance",
)
"""The per-episode social metrics, in the order ``episodes.csv`` writes them."""


@dataclass
class SocialRecords:
    """Per-episode social metrics (arrays of length E, NaN where undefined, ``min_ttc`` inf where no
    collision course ever formed); see the module's docstring for each definition."""

    spl: np.ndarray
    path_irregularity: np.ndarray
    jerk: np.ndarray
    jerk_max: np.ndarray
    min_ttc: np.ndarray
    intimate_share: np.ndarray
    personal_share: np.ndarray
    social_share: np.ndarray
    space_compliance: np.ndarray

    @classmethod
    def empty(cls, episodes: int) -> SocialRecords:
        """Records of ``episodes`` episodes, every value NaN until written."""
        return cls(**{k: np.full(episodes, np.nan) for k in FIELDS})

    def write(self, episodes: np.ndarray, values: dict[str, np.ndarray]) -> None:
        """Store ``values`` (one array per field, of the length of ``episodes``) at ``episodes``."""
        for k in FIELDS:
            getattr(self, k)[episodes] = values[k]


def time_to_collision(rel_pos: Tensor, rel_vel: Tensor, reach: Tensor) -> Tensor:
    """Time (s) until two discs touch moving at constant velocities; [..., 2], [..., 2], [...] -> [...].

    ``rel_pos``, ``rel_vel``: the other disc's position (m) and velocity (m/s) relative to this one;
    ``reach``: the sum of their radii (m). 0 while they overlap, inf when they never touch.
    """
    c = (rel_pos * rel_pos).sum(-1) - reach * reach
    b = (rel_pos * rel_vel).sum(-1)
    a = (rel_vel * rel_vel).sum(-1)
    disc = b * b - a * c
    closing = (b < 0) & (disc >= 0) & (a > 0)
    t = (-b - torch.sqrt(disc.clamp_min(0.0))) / torch.where(a > 0, a, torch.ones_like(a))
    t = torch.where(closing, t.clamp_min(0.0), torch.full_like(t, torch.inf))
    return torch.where(c <= 0, torch.zeros_like(t), t)


def _closest(x: Tensor) -> Tensor:
    """The smallest entry over the last dimension, inf where it is empty (a scene without humans)."""
    return x.amin(-1) if x.shape[-1] else x.new_full(x.shape[:-1], torch.inf)


def _angle(u: Tensor, v: Tensor) -> Tensor:
    """Unsigned angle (rad) between the vectors u and v, [..., 2] -> [...]."""
    cross = u[..., 0] * v[..., 1] - u[..., 1] * v[..., 0]
    return torch.atan2(cross.abs(), (u * v).sum(-1))


class SocialAccumulator:
    """Running per-environment sums of the social metrics, all environments stepped together.

    Feed it every step with :meth:`step`; read and clear the finished rows with :meth:`finish`.
    """

    def __init__(self, num_envs: int, time_step: float, device: torch.device | str = "cpu") -> None:
        self.dt = float(time_step)
        f64 = {"dtype": torch.float64, "device": device}
        b = num_envs
        self.start = torch.full((b, 2), torch.nan, **f64)
        self.goal = torch.zeros(b, 2, **f64)
        self.heading = torch.zeros(b, 2, **f64)
        self.has_heading = torch.zeros(b, dtype=torch.bool, device=device)
        self.turn = torch.zeros(b, **f64)
        self.length = torch.zeros(b, **f64)
        self.vel = torch.zeros(b, 2, 2, **f64)  # the last two step velocities, newest last
        self.moves = torch.zeros(b, dtype=torch.long, device=device)
        self.jerk_sum = torch.zeros(b, **f64)
        self.jerk_max = torch.zeros(b, **f64)
        self.min_ttc = torch.full((b,), torch.inf, **f64)
        self.zone_steps = torch.zeros(b, 4, **f64)  # intimate, personal, social, compliant
        self.steps = torch.zeros(b, **f64)

    def step(self, robot_before: Tensor, robot_after: Tensor, humans_after: Tensor) -> None:
        """Account one step of every environment.

        ``robot_before``, ``robot_after`` [B, 8]: ``robot_state`` before and after the step (goal 2,
        v_pref, position 2, velocity 2, radius); ``humans_after`` [B, N, 5]: ``human_states`` after it
        (position 2, velocity 2, radius).
        """
        r0, r1, h = robot_before.double(), robot_after.double(), humans_after.double()
        p0, p1, goal = r0[:, 3:5], r1[:, 3:5], r0[:, 0:2]
        first = self.start.isnan()
        self.goal = torch.where(first, goal, self.goal)
        self.start = torch.where(first, p0, self.start)
        move = p1 - p0
        dist = torch.linalg.vector_norm(move, dim=-1)
        moved = dist > 0
        self.heading = torch.where(moved.unsqueeze(-1), move, self.heading)
        self.has_heading |= moved
        to_goal = goal - p0
        counts = self.has_heading & (torch.linalg.vector_norm(to_goal, dim=-1) > 0)
        self.turn += torch.where(counts, _angle(self.heading, to_goal), 0.0)
        self.length += dist

        v = move / self.dt
        jerk = torch.linalg.vector_norm(v - 2 * self.vel[:, 1] + self.vel[:, 0], dim=-1) / self.dt**2
        has_jerk = self.moves >= 2
        self.jerk_sum += torch.where(has_jerk, jerk, 0.0)
        self.jerk_max = torch.where(has_jerk, torch.maximum(self.jerk_max, jerk), self.jerk_max)
        self.vel = torch.stack((self.vel[:, 1], v), dim=1)
        self.moves += 1

        rel_pos = h[..., 0:2] - p1.unsqueeze(1)
        rel_vel = h[..., 2:4] - r1[:, 5:7].unsqueeze(1)
        reach = h[..., 4] + r1[:, 7:8]
        self.min_ttc = torch.minimum(self.min_ttc, _closest(time_to_collision(rel_pos, rel_vel, reach)))
        gap = _closest((torch.linalg.vector_norm(rel_pos, dim=-1) - reach).clamp_min(0.0))
        zones = torch.stack(
            (gap < INTIMATE_M, (gap >= INTIMATE_M) & (gap < PERSONAL_M), (gap >= PERSONAL_M) & (gap < SOCIAL_M),
             gap > PERSONAL_SPACE_M),
            dim=-1,
        )  # fmt: skip
        self.zone_steps += zones.double()
        self.steps += 1

    def finish(self, rows: Tensor, success: Tensor) -> dict[str, np.ndarray]:
        """The metrics of the episodes that ended at ``rows`` (indices [K]), which then start afresh.

        ``success`` [K] (bool): whether each of those episodes reached its goal. Returns one array [K]
        per field of :data:`FIELDS`.
        """
        length = self.length[rows]
        straight = torch.linalg.vector_norm(self.goal[rows] - self.start[rows], dim=-1)
        ratio = torch.where(length > 0, straight / torch.where(length > 0, length, 1.0), 1.0)
        jerks = (self.moves[rows] - 2).clamp_min(0).double()
        shares = self.zone_steps[rows] / self.steps[rows].unsqueeze(-1)
        nan = torch.full_like(length, torch.nan)
        out = {
            "spl": torch.where(success, ratio.clamp(max=1.0), 0.0),
            "path_irregularity": torch.where(length > 0, self.turn[rows] / torch.where(length > 0, length, 1.0), nan),
            "jerk": torch.where(jerks > 0, self.jerk_sum[rows] / jerks.clamp_min(1.0), nan),
            "jerk_max": torch.where(jerks > 0, self.jerk_max[rows], nan),
            "min_ttc": self.min_ttc[rows],
            "intimate_share": shares[:, 0],
            "personal_share": shares[:, 1],
            "social_share": shares[:, 2],
            "space_compliance": shares[:, 3],
        }
        self._clear(rows)
        return {k: v.cpu().numpy() for k, v in out.items()}

    def _clear(self, rows: Tensor) -> None:
        self.start[rows] = torch.nan
        self.has_heading[rows] = False
        self.moves[rows] = 0
        self.min_ttc[rows] = torch.inf
        sums = (self.goal, self.heading, self.turn, self.length, self.vel, self.jerk_sum, self.jerk_max)
        for t in (*sums, self.zone_steps, self.steps):
            t[rows] = 0.0
