"""Per-scene references for the new scenes and humans: one scene at a time, its crowd stepped by the
library each model comes from, as a user of that library would loop over scenes.

ORCA humans: one RVO2 simulator per scene (pyrvo, the dev extra) holding every human and the scene's
obstacles (``add_obstacle``, ``process_obstacles``), stepped with ``do_step``; social-force humans: one
pysocialforce ``Simulator`` per scene (the dev extra), stepped with ``step_once``. Only the humans are
stepped (no robot, no reward), so a ratio against the full env step favours the reference. The bench
(``sgnav.bench``) times them beside the compiled step.
"""

from __future__ import annotations

import contextlib
import logging
import tempfile
from pathlib import Path
from types import ModuleType

import numpy as np

from sgnav.sim.config import CrowdNavConfig
from sgnav.sim.obstacles import ObstacleSet
from sgnav.sim.scenarios import generate_scenes


def import_pysocialforce() -> ModuleType:
    """pysocialforce, imported without its side effects: its import sets the root logger to DEBUG, adds a
    stderr handler to it and opens ``file.log`` in the working directory, then imports matplotlib's pyplot
    (whose debug messages would then reach every handler); here the log file goes to a temporary folder,
    matplotlib stays quiet and the root logger is put back as it was."""
    root, mpl = logging.getLogger(), logging.getLogger("matplotlib")
    level, mpl_level, handlers = root.level, mpl.level, list(root.handlers)
    mpl.setLevel(logging.WARNING)
    try:
        with tempfile.TemporaryDirectory() as scratch, contextlib.chdir(scratch):
            import pysocialforce
    finally:
        for handler in [h for h in root.handlers if h not in handlers]:
            root.removeHandler(handler)
            handler.close()
        root.setLevel(level)
        mpl.setLevel(mpl_level)
    return pysocialforce


class SceneReference:
    """``num_humans`` humans of ``scenario``, all ORCA or all social force (``cfg.humans.model``)."""

    def __init__(self, scenario: str, num_humans: int, cfg: CrowdNavConfig) -> None:
        if cfg.humans.model not in ("orca", "sfm"):
            raise ValueError(f"no per-scene reference for human model {cfg.humans.model!r} (orca or sfm)")
        if cfg.humans.model == "sfm" and cfg.diversity.spreads:
            raise ValueError("pysocialforce has one set of parameters for every human: no env.diversity.sfm spread")
        self.scenario, self.num_humans, self.cfg = scenario, num_humans, cfg
        self._toml = None
        if cfg.humans.model == "sfm":
            # pysocialforce reads its time step from its config's root.
            self._toml = Path(tempfile.mkdtemp()) / "sfm.toml"
            self._toml.write_text(f"step_width = {cfg.time_step}\n[scene]\nenable_group = false\n")

    def reset(self, seed: int) -> None:
        """Start scenario ``seed``: the same starts, goals and attributes as the batched simulator's."""
        cfg = self.cfg
        sc = generate_scenes(self.scenario, [seed], self.num_humans, cfg.scene, cfg.diversity, cfg.orca, cfg.humans)
        pos, self.goal = sc.human_pos[0], sc.human_goal[0]
        attrs, orca = sc.attributes, cfg.orca
        if self._toml is not None:
            pysocialforce = import_pysocialforce()
            starts, ends = ObstacleSet(cfg.scene.obstacles).edges() if cfg.scene.obstacles else ((), ())
            lines = [(a[0], b[0], a[1], b[1]) for a, b in zip(starts, ends, strict=True)] or None
            # pysocialforce's top speed is 1.3 x the first state's speed: start at v_pref / 1.3 towards the goal.
            heading = self.goal - pos
            speed = attrs.v_pref[0] / 1.3 / np.maximum(np.linalg.norm(heading, axis=-1), 1e-9)
            state = np.concatenate([pos, heading * speed[:, None], self.goal], 1)
            self.sim = pysocialforce.Simulator(state, obstacles=lines, config_file=str(self._toml))
            return
        import pyrvo

        self.sim = pyrvo.RVOSimulator(cfg.time_step, orca.neighbor_dist, orca.max_neighbors, orca.time_horizon,
                                      orca.time_horizon_obst, cfg.scene.human_radius, 1.0)  # fmt: skip
        for polygon in cfg.scene.obstacles:
            self.sim.add_obstacle([tuple(map(float, v)) for v in polygon])
        self.sim.process_obstacles()
        for i in range(self.num_humans):
            self.sim.add_agent(
                tuple(map(float, pos[i])), float(attrs.neighbor_dist[0, i]), orca.max_neighbors,
                float(attrs.time_horizon[0, i]), orca.time_horizon_obst, float(attrs.radius[0, i]) + orca.radius_margin,
                float(attrs.v_pref[0, i]), (0.0, 0.0),
            )  # fmt: skip

    def step(self) -> None:
        """Move every human one step."""
        if self._toml is not None:
            self.sim.step_once()
            return
        for i in range(self.num_humans):
            px, py = self.sim.get_agent_position(i).to_tuple()
            gx, gy = self.goal[i, 0] - px, self.goal[i, 1] - py
            dist = float(np.hypot(gx, gy))
            self.sim.set_agent_pref_velocity(i, (gx / dist, gy / dist) if dist > 1 else (gx, gy))
        self.sim.do_step()
