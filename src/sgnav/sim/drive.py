"""How the robot's commands move it: holonomic (CrowdNav's), unicycle (CrowdNav's, with RGL's rotation
limit) or differential drive (social-jym's wheels).

Every kinematics has a command of two numbers per step:

- ``holonomic``: the velocity (vx, vy) in the world frame (m/s), at most v_pref in norm;
- ``unicycle``: (v, r): turn the heading by r (rad, within +-rotation_limit), then drive straight at
  speed v (m/s, 0..v_pref) along the new heading for the step, as CrowdNav's ``ActionRot``;
- ``diff_drive``: the wheel speeds (v_left, v_right) (m/s, each within +-v_pref): forward speed
  (v_l + v_r) / 2 and angular rate (v_r - v_l) / wheel_base held over the step, which moves the robot
  along an arc; its end is exact and the step's straight segment is the arc's chord (the collision check
  follows the chord).

The simulator moves the robot at one world velocity per step (its position update and the continuous
collision check are CrowdNav's), so each command becomes that velocity and a new heading.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import torch
from torch import Tensor

from sgnav.sim.kinematics import action_velocities

KINEMATICS = ("holonomic", "unicycle", "diff_drive")


@dataclass(frozen=True)
class DriveConfig:
    """The robot's kinematics: ``kind`` one of :data:`KINEMATICS`; ``rotation_limit`` (rad per step) the
    unicycle's largest heading change (RGL's rotation_constraint, pi/3); ``wheel_base`` (m) the
    differential drive's distance between its wheels (social-jym's 0.7 m, a TurtleBot 4's)."""

    kind: str = "holonomic"
    rotation_limit: float = math.pi / 3
    wheel_base: float = 0.7

    def __post_init__(self) -> None:
        if self.kind not in KINEMATICS:
            raise ValueError(f"unknown kinematics {self.kind!r}; expected one of {', '.join(KINEMATICS)}")
        if not 0 < self.rotation_limit <= math.pi:
            raise ValueError(f"rotation_limit must be in (0, pi] rad, got {self.rotation_limit!r}")
        if not self.wheel_base > 0:
            raise ValueError(f"wheel_base must be > 0 m, got {self.wheel_base!r}")

    @property
    def has_heading(self) -> bool:
        """Whether the robot has a heading of its own (``robot_state`` then carries it)."""
        return self.kind != "holonomic"


def crowdnav_speeds(v_pref: float, speed_samples: int) -> list[float]:
    """CrowdNav's exponentially spaced speeds (e^(i/S) - 1) / (e - 1) * v_pref, i = 1..S (m/s)."""
    return [(math.exp((i + 1) / speed_samples) - 1) / (math.e - 1) * v_pref for i in range(speed_samples)]


def unicycle_actions(
    v_pref: float, rotation_limit: float, speed_samples: int = 5, rotation_samples: int = 16
) -> Tensor:
    """The unicycle's discrete commands (v, r) [1 + R * S, 2] (m/s, rad): index 0 stops, then
    rotation-major CrowdNav's speeds for each of R rotations evenly from -rotation_limit to +rotation_limit
    (CrowdNav's ``build_action_space`` for a unicycle, with RGL's limit)."""
    speeds = torch.tensor(crowdnav_speeds(v_pref, speed_samples), dtype=torch.float64)
    rotations = torch.linspace(-rotation_limit, rotation_limit, rotation_samples, dtype=torch.float64)
    rot, spd = torch.meshgrid(rotations, speeds, indexing="ij")
    moves = torch.stack((spd, rot), dim=-1).reshape(-1, 2)
    return torch.cat((moves.new_zeros(1, 2), moves))


def diff_drive_actions(v_pref: float, wheel_base: float, samples: int = 9) -> Tensor:
    """The differential drive's discrete commands as wheel speeds (v_left, v_right) [samples^2, 2] (m/s).

    social-jym's "triangle" action set: forward speeds v evenly over [0, v_pref] and angular rates w
    evenly over +-2 v_pref / wheel_base in 2 * samples - 1 values, kept where both wheels stay within
    v_pref (``|w| <= 2 (v_pref - v) / wheel_base``): samples^2 commands (81 for 9), index 0 standing still.
    """
    speeds = torch.linspace(0.0, v_pref, samples, dtype=torch.float64)
    rates = torch.linspace(-2 * v_pref / wheel_base, 2 * v_pref / wheel_base, 2 * samples - 1, dtype=torch.float64)
    rows = []
    for j, v in enumerate(speeds):
        # speed j keeps the 2 (samples - j) - 1 middle rates
        for w in rates[j : 2 * samples - 1 - j]:
            rows.append((v - w * wheel_base / 2, v + w * wheel_base / 2))
    actions = torch.tensor(rows, dtype=torch.float64)
    stop = int(torch.nonzero((actions == 0).all(-1))[0])
    order = [stop, *(i for i in range(actions.shape[0]) if i != stop)]
    return actions[order]


def action_set(cfg: DriveConfig, v_pref: float, speed_samples: int = 5, rotation_samples: int = 16) -> Tensor:
    """The kinematics' 81 discrete commands [A, 2] (float64): CrowdNav's holonomic velocities
    (``sgnav.sim.kinematics.action_velocities``), :func:`unicycle_actions` or :func:`diff_drive_actions`."""
    if cfg.kind == "unicycle":
        return unicycle_actions(v_pref, cfg.rotation_limit, speed_samples, rotation_samples)
    if cfg.kind == "diff_drive":
        return diff_drive_actions(v_pref, cfg.wheel_base)
    return action_velocities(v_pref, speed_samples, rotation_samples, dtype=torch.float64)


def command_bounds(cfg: DriveConfig, v_pref: float) -> tuple[tuple[float, float], tuple[float, float]]:
    """The continuous command's box ((low_0, low_1), (high_0, high_1)) of a kinematics (m/s, rad)."""
    if cfg.kind == "unicycle":
        return (0.0, -cfg.rotation_limit), (v_pref, cfg.rotation_limit)
    return (-v_pref, -v_pref), (v_pref, v_pref)


def clip_command(cfg: DriveConfig, command: Tensor, v_pref: float) -> Tensor:
    """A command [B, 2] brought within the kinematics' limits: a holonomic velocity scaled to norm
    v_pref at most, a unicycle's speed and rotation and a differential drive's wheel speeds clamped."""
    if cfg.kind == "holonomic":
        speed = torch.linalg.vector_norm(command, dim=-1, keepdim=True)
        return torch.where(speed > v_pref, command * (v_pref / speed.clamp_min(1e-12)), command)
    (lo0, lo1), (hi0, hi1) = command_bounds(cfg, v_pref)
    return torch.stack((command[:, 0].clamp(lo0, hi0), command[:, 1].clamp(lo1, hi1)), dim=-1)


def move(cfg: DriveConfig, heading: Tensor, command: Tensor, dt: float) -> tuple[Tensor, Tensor]:
    """The world velocity [B, 2] (m/s) held over the step and the heading after it [B] (rad, in (-pi, pi])
    of commands [B, 2] within their limits, from headings [B]. A holonomic robot keeps its heading."""
    if cfg.kind == "holonomic":
        return command, heading
    if cfg.kind == "unicycle":
        new = heading + command[:, 1]
        vel = command[:, 0:1] * torch.stack((torch.cos(new), torch.sin(new)), dim=-1)
        return vel, torch.atan2(torch.sin(new), torch.cos(new))
    v = (command[:, 0] + command[:, 1]) / 2
    w = (command[:, 1] - command[:, 0]) / cfg.wheel_base
    new = heading + w * dt
    turning = w.abs() > 1e-9
    safe_w = torch.where(turning, w, torch.ones_like(w))
    # The arc's end: (v / w) (sin new - sin old, cos old - cos new); straight ahead without turning.
    arc = (v / safe_w).unsqueeze(-1) * torch.stack(
        (torch.sin(new) - torch.sin(heading), torch.cos(heading) - torch.cos(new)), dim=-1
    )
    line = (v * dt).unsqueeze(-1) * torch.stack((torch.cos(heading), torch.sin(heading)), dim=-1)
    vel = torch.where(turning.unsqueeze(-1), arc, line) / dt
    return vel, torch.atan2(torch.sin(new), torch.cos(new))


def track(cfg: DriveConfig, heading: Tensor, velocity: Tensor, v_pref: float, dt: float) -> Tensor:
    """The command [B, 2] that follows a desired world velocity [B, 2] (m/s) from headings [B] (rad).

    Holonomic: the velocity itself (norm at most v_pref). Unicycle: turn towards the velocity's direction
    as far as the rotation limit allows, then drive at its speed times the cosine of what is left of the
    heading error (0 when still facing more than 90 deg away). Differential drive: the angular rate that
    closes the heading error in one step, within the wheels' limit, and the forward speed that leaves the
    wheels within v_pref, times the same cosine (social-jym's heading controller, with the cosine).
    A desired velocity of 0 stops the robot where it faces.
    """
    if cfg.kind == "holonomic":
        return clip_command(cfg, velocity, v_pref)
    speed = torch.linalg.vector_norm(velocity, dim=-1).clamp(max=v_pref)
    error = torch.atan2(velocity[:, 1], velocity[:, 0]) - heading
    error = torch.atan2(torch.sin(error), torch.cos(error))
    error = torch.where(speed > 0, error, torch.zeros_like(error))
    if cfg.kind == "unicycle":
        r = error.clamp(-cfg.rotation_limit, cfg.rotation_limit)
        v = speed * torch.cos(error - r).clamp_min(0.0)
        return torch.stack((v, r), dim=-1)
    w_max = 2 * v_pref / cfg.wheel_base
    w = (error / dt).clamp(-w_max, w_max)
    left = (error - w * dt).abs()
    v = torch.minimum(speed * torch.cos(left).clamp_min(0.0), v_pref - w.abs() * cfg.wheel_base / 2)
    return torch.stack((v - w * cfg.wheel_base / 2, v + w * cfg.wheel_base / 2), dim=-1)
