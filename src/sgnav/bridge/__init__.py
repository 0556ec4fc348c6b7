"""Zenoh bridge to real omnidirectional cars: ROS 2 CDR messages, safety functions, one node per role
(ground station, cars, their drivers to PX4/ArduPilot or ROS 2, motion capture, simulation)."""

from __future__ import annotations
