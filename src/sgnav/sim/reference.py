"""A CrowdNav-style reference simulator: one environment at a time, one RVO2 simulator per human.

This transcribes how CrowdNav's CrowdSim steps (``crowd_sim.py`` ``step`` and ``policy/orca.py``):
every human owns an RVO2 simulator holding itself as agent 0 and every other human it observes
(the robot only if visible), with the others' preferred velocities set to zero; it takes agent 0's
new velocity; then collisions are checked robot-vs-human with the closest approach over the step,
and every agent is moved by Euler integration. A scene's static obstacles, which CrowdNav has not,
go into every human's simulator (``add_obstacle``, ``process_obstacles``), and the robot's path over
the step is checked against their edges as the batched simulator does. It exists as the oracle for
the batched simulator's tests and as the baseline of ``sgnav.bench``; it needs ``pyrvo`` (the ``dev``
extra).
"""

from __future__ import annotations

import math

import numpy as np

from sgnav.sim.config import CrowdNavConfig
from sgnav.sim.obstacles import ObstacleSet
from sgnav.sim.rewards import Outcome
from sgnav.sim.scenarios import generate_scenes


def _point_to_segment_dist(x1: float, y1: float, x2: float, y2: float, x3: float, y3: float) -> float:
    px, py = x2 - x1, y2 - y1
    if px == 0 and py == 0:
        return math.hypot(x3 - x1, y3 - y1)
    u = ((x3 - x1) * px + (y3 - y1) * py) / (px * px + py * py)
    u = min(max(u, 0.0), 1.0)
    return math.hypot(x1 + u * px - x3, y1 + u * py - y3)


Point = tuple[float, float]


def _segment_dist(a: Point, b: Point, c: Point, d: Point) -> float:
    """Distance (m) between the segments a -> b and c -> d: zero where they cross, else the nearest endpoint."""

    def side(p, q, r):
        return (q[0] - p[0]) * (r[1] - p[1]) - (q[1] - p[1]) * (r[0] - p[0])

    if side(c, d, a) * side(c, d, b) < 0 and side(a, b, c) * side(a, b, d) < 0:
        return 0.0
    return min(
        _point_to_segment_dist(*c, *d, *a), _point_to_segment_dist(*c, *d, *b),
        _point_to_segment_dist(*a, *b, *c), _point_to_segment_dist(*a, *b, *d),
    )  # fmt: skip


def unsupported(cfg: CrowdNavConfig, robot_visible: bool) -> str | None:
    """Why ``CrowdSimReference`` cannot step scenes of ``cfg`` (None where it can): it transcribes ORCA
    humans only, and a visible robot seen by every human."""
    if cfg.humans.uses != {"orca"}:
        return f"the CrowdNav-style reference steps ORCA humans only, not {sorted(cfg.humans.uses)}"
    if robot_visible and cfg.humans.reactivity < 1:
        return "the CrowdNav-style reference has every human see a visible robot (humans.reactivity 1)"
    return None


class CrowdSimReference:
    """One CrowdNav episode at a time, stepped as CrowdSim does (Python objects, per-human RVO2)."""

    def __init__(
        self,
        num_humans: int,
        scenario: str = "circle_crossing",
        robot_visible: bool = False,
        config: CrowdNavConfig | None = None,
    ) -> None:
        import pyrvo

        self._pyrvo = pyrvo
        self.cfg = config or CrowdNavConfig()
        if (why := unsupported(self.cfg, robot_visible)) is not None:
            raise ValueError(why)
        self.num_humans, self.scenario, self.robot_visible = num_humans, scenario, robot_visible
        self.polygons = [[tuple(map(float, v)) for v in polygon] for polygon in self.cfg.scene.obstacles]
        starts, ends = ObstacleSet(self.cfg.scene.obstacles).edges()
        self.edges = [(tuple(map(float, a)), tuple(map(float, b))) for a, b in zip(starts, ends, strict=True)]
        self._sims: list = []

    def reset(self, seed: int) -> None:
        """Start scenario ``seed`` (the same scene and humans as CrowdNavEnv's)."""
        cfg, scene = self.cfg, self.cfg.scene
        sc = generate_scenes(self.scenario, [seed], self.num_humans, scene, cfg.diversity, cfg.orca, cfg.humans)
        self.robot = [*scene.robot_start, 0.0, 0.0]
        self.humans = [[*sc.human_pos[0, i], 0.0, 0.0] for i in range(self.num_humans)]
        self.goals = [tuple(sc.human_goal[0, i]) for i in range(self.num_humans)]
        attrs = sc.attributes
        self.radius = [float(r) for r in attrs.radius[0]]
        self.v_pref = [float(v) for v in attrs.v_pref[0]]
        # RVO2 stores its parameters in float32, as the batched simulator passes them.
        th_obst = float(np.float32(cfg.orca.time_horizon_obst))
        self.params = [
            (float(np.float32(nd)), cfg.orca.max_neighbors, float(np.float32(th)), th_obst)
            for nd, th in zip(attrs.neighbor_dist[0], attrs.time_horizon[0], strict=True)
        ]
        self.global_time = 0.0
        self._sims = [None] * self.num_humans

    def _human_action(self, i: int) -> tuple[float, float]:
        cfg, orca = self.cfg, self.cfg.orca
        others = [h for j, h in enumerate(self.humans) if j != i]
        r_other = [r for j, r in enumerate(self.radius) if j != i]
        if self.robot_visible:
            others.append(self.robot)
            r_other.append(cfg.scene.robot_radius)
        # Each human's own ORCA parameters; the others' only matter through their radius.
        params = self.params[i]
        sim = self._sims[i]
        me = self.humans[i]
        if sim is None:
            sim = self._pyrvo.RVOSimulator(cfg.time_step, *params, cfg.scene.human_radius, 1.0)
            for polygon in self.polygons:
                sim.add_obstacle(polygon)
            sim.process_obstacles()
            sim.add_agent((me[0], me[1]), *params, self.radius[i] + orca.radius_margin, self.v_pref[i], (me[2], me[3]))
            for o, r in zip(others, r_other, strict=True):
                sim.add_agent((o[0], o[1]), *params, r + orca.radius_margin, 1.0, (o[2], o[3]))
            self._sims[i] = sim
        else:
            sim.set_agent_position(0, (me[0], me[1]))
            sim.set_agent_velocity(0, (me[2], me[3]))
            for k, o in enumerate(others):
                sim.set_agent_position(k + 1, (o[0], o[1]))
                sim.set_agent_velocity(k + 1, (o[2], o[3]))
        gx, gy = self.goals[i][0] - me[0], self.goals[i][1] - me[1]
        speed = math.hypot(gx, gy)
        pref = (gx / speed, gy / speed) if speed > 1 else (gx, gy)
        sim.set_agent_pref_velocity(0, pref)
        for k in range(len(others)):
            sim.set_agent_pref_velocity(k + 1, (0.0, 0.0))
        sim.do_step()
        return sim.get_agent_velocity(0).to_tuple()

    def step(self, vx: float, vy: float) -> tuple[float, int, float]:
        """Move the robot at (vx, vy) m/s for one step; returns (reward, outcome code, d_min)."""
        cfg, dt = self.cfg, self.cfg.time_step
        actions = [self._human_action(i) for i in range(self.num_humans)]
        d_min, collision = math.inf, False
        rx, ry = self.robot[0], self.robot[1]
        for h, radius in zip(self.humans, self.radius, strict=True):
            px, py = h[0] - rx, h[1] - ry
            ex, ey = px + (h[2] - vx) * dt, py + (h[3] - vy) * dt
            dist = _point_to_segment_dist(px, py, ex, ey, 0.0, 0.0) - radius - cfg.scene.robot_radius
            if dist < 0:
                collision = True
                break
            d_min = min(d_min, dist)
        end = (rx + vx * dt, ry + vy * dt)
        if not collision and self.edges:
            wall = min(_segment_dist((rx, ry), end, a, b) for a, b in self.edges) - cfg.scene.robot_radius
            collision, d_min = wall < 0, min(d_min, wall)
        goal = cfg.scene.robot_goal
        reached = math.hypot(end[0] - goal[0], end[1] - goal[1]) < cfg.scene.robot_radius
        rw = cfg.reward
        if self.global_time >= cfg.time_limit - 1:
            reward, outcome = 0.0, Outcome.TIMEOUT
        elif collision:
            reward, outcome = rw.collision_penalty, Outcome.COLLISION
        elif reached:
            reward, outcome = rw.success_reward, Outcome.SUCCESS
        elif d_min < rw.discomfort_dist:
            reward, outcome = (d_min - rw.discomfort_dist) * rw.discomfort_penalty_factor * dt, Outcome.RUNNING
        else:
            reward, outcome = 0.0, Outcome.RUNNING
        self.robot = [end[0], end[1], vx, vy]
        for h, (ax, ay) in zip(self.humans, actions, strict=True):
            h[0], h[1], h[2], h[3] = h[0] + ax * dt, h[1] + ay * dt, ax, ay
        self.global_time += dt
        return reward, int(outcome), d_min

    def human_states(self) -> np.ndarray:
        """Humans' (px, py, vx, vy) [N, 4] (m, m/s)."""
        return np.array(self.humans, dtype=np.float64).reshape(self.num_humans, 4)
