"""Training: the two-timescale DQN loop, option transitions for the high level, checkpoints, logs."""

from __future__ import annotations
