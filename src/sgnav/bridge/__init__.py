"""Zenoh bridge to real omnidirectional cars: ROS 2 CDR messages, safety functions, car nodes."""

from __future__ import annotations
