"""sgnav: robot navigation in dense crowds with subgoal-guided hierarchical deep RL (SG-HDRL)."""

from __future__ import annotations

__version__ = "0.1.0"
