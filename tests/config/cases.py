"""The bad inputs the issue reported (each ran and wrote plausible results), with the error each now gives."""

from __future__ import annotations

REPORTED = [
    ("env.robot_v_pref=-1", "env.robot_v_pref = -1: must be > 0 (m/s)"),
    ("env.human_radius=nan", "env.human_radius = nan: must be a finite number"),
    ("env.time_limit=-5", "env.time_limit = -5: must be > 0 (s)"),
    ("env.time_step=0", "env.time_step = 0: must be > 0 (s)"),
]
