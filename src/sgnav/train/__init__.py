"""Training: option transitions for the high level (and, later, the two-timescale DQN loop)."""

from __future__ import annotations
