"""Scenario modules beyond CrowdNav's circle and square crossing, one small file each
(``sgnav.sim.scenes.layout`` says what a module provides)."""

from sgnav.sim.scenes import corridor, doorway, parallel_traffic, perpendicular_traffic

MODULES = {m.NAME: m for m in (parallel_traffic, perpendicular_traffic, corridor, doorway)}
"""The scenario modules by name."""
