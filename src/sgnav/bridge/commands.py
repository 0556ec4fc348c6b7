"""How each car's ``cmd_vel`` is written on the bus: the frame (``map``, the world; ``base_link``, the car's
body, where a ROS 2 base controller takes it, REP 103/105) and the message (``twist_stamped``, or a plain
``twist`` for controllers that want one; a Twist has no header, so it is always in base_link).
Inside sgnav every velocity is in the world frame; the conversion happens here, with the car's yaw.
"""

from __future__ import annotations

from dataclasses import dataclass

from omegaconf import DictConfig

from sgnav.bridge.messages import (
    CMD_FRAMES,
    TWIST,
    TWIST_STAMPED,
    VelocityCommand,
    decode_command,
    decode_twist,
    encode_command,
    encode_twist,
    to_body,
    to_world,
)

MESSAGES = {"twist_stamped": TWIST_STAMPED, "twist": TWIST}


@dataclass(frozen=True)
class CommandFormat:
    """One car's cmd_vel format."""

    frame: str = "map"
    message: str = "twist_stamped"

    def __post_init__(self) -> None:
        if self.frame not in CMD_FRAMES:
            raise ValueError(f"cmd frame must be one of {', '.join(CMD_FRAMES)}, got {self.frame!r}")
        if self.message not in MESSAGES:
            raise ValueError(f"cmd message must be one of {', '.join(MESSAGES)}, got {self.message!r}")
        if self.message == "twist" and self.frame != "base_link":
            raise ValueError("a plain Twist has no frame_id: it is read in base_link, so frame must be base_link")

    @property
    def ros_type(self) -> str:
        return MESSAGES[self.message]

    def encode(self, car_id: str, stamp: float, vx: float, vy: float, yaw: float) -> bytes:
        """The payload of a world-frame velocity (m/s) for a car at ``yaw`` (rad)."""
        if self.frame == "base_link":
            vx, vy = to_body(vx, vy, yaw)
        if self.message == "twist":
            return encode_twist(vx, vy)
        return encode_command(VelocityCommand(car_id, stamp, vx, vy), frame=self.frame)

    def decode(self, payload: bytes, enc: str | None, car_id: str, yaw: float, now: float) -> VelocityCommand:
        """The world-frame command in ``payload`` for a car at ``yaw``; a Twist is stamped ``now`` (it has
        no stamp). Raises :class:`~sgnav.bridge.messages.Rejected`."""
        if self.message == "twist":
            cmd = VelocityCommand(car_id, now, *decode_twist(payload, enc))
        else:
            cmd = decode_command(payload, enc, car_id, self.frame)
        if self.frame == "base_link":
            cmd = VelocityCommand(car_id, cmd.stamp, *to_world(cmd.vx, cmd.vy, yaw))
        return cmd


def command_format(cfg: DictConfig, car_id: str) -> CommandFormat:
    """The cmd_vel format of ``car_id``: ``commands.per_car[car_id]`` over ``commands.frame`` / ``.message``."""
    c = cfg.commands
    own = c.per_car.get(car_id) or {}
    return CommandFormat(frame=str(own.get("frame", c.frame)), message=str(own.get("message", c.message)))
