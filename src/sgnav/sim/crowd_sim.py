"""CrowdSim: the batched simulator state and its step, without any RL interface around it.

Faithful to CrowdNav's CrowdSim: each human runs ORCA (RVO2 semantics, float32 as RVO2; the scene's
static obstacles, ``config.scene.obstacles``, avoided as RVO2 does) towards the antipode of its start,
seeing the other humans and the robot only when ``robot_visible``; humans stay at their goal and keep
taking part in ORCA. Collisions and ``d_min`` use the continuous closest approach over the step: to each
human with the humans' velocities before the step, to each obstacle edge from the robot's path (a
collision with an obstacle is flagged ``collision_obstacle``; the discomfort penalty counts obstacles
as it counts humans, through ``d_min``). Checks: time-out (a step that
starts at ``time_limit - 1`` s or later, CrowdNav's rule), collision, goal, discomfort. The state is
float64, as CrowdSim's Python floats.

On the CPU one step is one compiled pass over the scenes (``sgnav.sim.step_kernel``); elsewhere, or
with ``backend="torch"``, the same arithmetic runs as tensor operations. Both give the same episodes.
``sgnav.envs.CrowdNavEnv`` (TorchRL) and ``sgnav.envs.gym`` (gymnasium) are views of this class.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import torch
from torch import Tensor

from sgnav.sim import lidar
from sgnav.sim.config import CrowdNavConfig
from sgnav.sim.drive import KINEMATICS, action_set, clip_command, command_bounds, move
from sgnav.sim.drive_kernel import drive_scenes
from sgnav.sim.hsfm import hsfm_velocities
from sgnav.sim.human_models import HSFM, LINEAR, ORCA, SFM
from sgnav.sim.kinematics import closest_approach, preferred_velocity, segment_distance
from sgnav.sim.obstacles import ObstacleSet
from sgnav.sim.orca import BACKENDS, orca_velocities
from sgnav.sim.rewards import Outcome, outcome_and_reward
from sgnav.sim.scenarios import SCENARIOS, Scenes, check_num_humans, check_walls, generate_scenes
from sgnav.sim.sensor import kernel_params, observe, visible
from sgnav.sim.sensor_kernel import sense_scenes
from sgnav.sim.sfm import sample_edges, sfm_velocities

STATE_DTYPE = torch.float64
"""Precision of the simulated state: CrowdSim keeps it in Python floats (float64)."""
ORCA_DTYPE = torch.float32
"""Precision of the humans' ORCA: RVO2 computes in float32 (and is matched bit for bit in it)."""

NUMPY_DTYPES = {torch.float32: np.dtype(np.float32), torch.float64: np.dtype(np.float64)}
"""The observation dtypes (and their numpy twins, for the compiled step)."""

_SCENE_BLOCK = 64
"""Scenes are generated ahead in blocks of at least this many seeds (generation has a per-call cost)."""


@dataclass
class StepResult:
    """What one step returns, fresh tensors of shape [B, 1] except the observations: outcome codes
    (``Outcome``, int64), reward and d_min (m, smallest surface distance of the robot to a human or an
    obstacle during the step) in the observation dtype, terminated (success or collision), truncated
    (time-out) and done (bool); robot_state [B, 8] (or [B, 9]) and human_states [B, N, 5] as the robot's
    sensor reports them; collision_obstacle [B, 1] (bool: the step's collision touches an obstacle, whether
    or not also a human); human_mask [B, N] (bool: the human is seen, ``sgnav.sim.sensor``);
    human_states_true [B, N, 5] the true states the sensor read (human_states itself where it sees every
    human exactly)."""

    outcome: Tensor
    reward: Tensor
    d_min: Tensor
    terminated: Tensor
    truncated: Tensor
    done: Tensor
    robot_state: Tensor
    human_states: Tensor
    collision_obstacle: Tensor
    human_mask: Tensor
    human_states_true: Tensor


def _rows_of(rows: Tensor | None) -> Callable[[Tensor], Tensor]:
    """A function taking the rows ``rows`` [R] (int64) of a batched tensor, or the whole tensor for None."""
    if rows is None:
        return lambda t: t
    return lambda t: t[rows]


def _facing_the_goal(pos: np.ndarray, goal: np.ndarray) -> np.ndarray:
    """The headed social force model's start state [E, N, 4]: at rest, facing the goal."""
    state = np.zeros((*pos.shape[:-1], 4))
    state[..., 0] = np.arctan2(goal[..., 1] - pos[..., 1], goal[..., 0] - pos[..., 0])
    return state


class CrowdSim:
    """``num_envs`` independent CrowdNav episodes of ``num_humans`` humans, stepped together.

    ``actions`` [81, 2]: the robot's discrete commands for its kinematics (``cfg.robot``,
    ``sgnav.sim.drive``): CrowdNav's velocities (m/s, ``sgnav.sim.kinematics.action_velocities``) for a
    holonomic robot, (speed, rotation) for a unicycle, wheel speeds for a differential drive.
    State (float64, [B, ...], on ``device``): ``human_pos``, ``human_vel``, ``human_goal`` [B, N, 2];
    per-human ``human_radius``, ``human_v_pref``, ``human_time_horizon``, ``human_neighbor_dist`` [B, N];
    ``robot_pos``, ``robot_vel`` [B, 2], ``robot_heading`` [B] (rad; facing the goal at the start, kept
    by a holonomic robot); ``steps`` [B] (int64); each human's model ``human_model`` [B, N]
    (int64, ``sgnav.sim.human_models.MODELS``), ``human_sees_robot`` [B, N] (bool; read when
    ``robot_visible``) and ``human_hsfm`` [B, N, 4] (the headed social force model's heading (rad),
    angular rate (rad/s), forward and sideways velocity (m/s); read for its humans), ``human_present``
    [B, N] (bool: False for the padding of an episode with fewer than N humans, ``scene.num_humans_min``,
    standing far away, ``sgnav.sim.scenarios.park``). The tensors are updated in place.

    Observations: ``robot_state`` [B, 8] = goal (2), v_pref, position (2), velocity (2), radius, then
    the heading (rad) where the kinematics has one ([B, 9]); ``human_states`` [B, N, 5] = position (2),
    velocity (2), radius (m, m/s) of the humans the sensor (``cfg.sensor``) sees, zeros for the others
    (padding included); ``human_mask`` [B, N] says which (all by default). ``scenario_seed`` [B] (int64)
    keys the sensor's draws.
    """

    def __init__(
        self,
        num_envs: int,
        num_humans: int = 5,
        scenario: str = "circle_crossing",
        robot_visible: bool = False,
        config: CrowdNavConfig | None = None,
        device: str | torch.device = "cpu",
        backend: str | None = None,
    ) -> None:
        if isinstance(num_envs, bool) or not isinstance(num_envs, (int, np.integer)) or num_envs < 1:
            raise ValueError(f"num_envs must be a positive integer, got {num_envs!r}")
        check_num_humans(num_humans)
        if scenario not in SCENARIOS:
            raise ValueError(f"unknown scenario {scenario!r}; expected one of {', '.join(SCENARIOS)}")
        self.device = torch.device(device)
        if backend is None:
            backend = "numba" if self.device.type == "cpu" else "torch"
        if backend not in BACKENDS:
            raise ValueError(f"unknown backend {backend!r}; expected one of {', '.join(BACKENDS)} or None")
        if backend == "numba" and self.device.type != "cpu":
            raise ValueError(f"the numba backend runs on the CPU, not on {self.device}")
        self.cfg = config or CrowdNavConfig()
        check_walls(scenario, self.cfg.scene)
        self.num_envs, self.num_humans, self.scenario = int(num_envs), int(num_humans), scenario
        self.robot_visible, self.backend = bool(robot_visible), backend
        b, n, kw = self.num_envs, self.num_humans, {"device": self.device, "dtype": STATE_DTYPE}
        cfg, scene = self.cfg, self.cfg.scene
        self.drive = cfg.robot
        self.actions = action_set(cfg.robot, cfg.robot_v_pref, cfg.speed_samples, cfg.rotation_samples).to(self.device)
        self.robot_start = torch.tensor(scene.robot_start, **kw)
        self.robot_goal = torch.tensor(scene.robot_goal, **kw)
        self.human_pos = torch.zeros(b, n, 2, **kw)
        self.human_vel = torch.zeros(b, n, 2, **kw)
        self.human_goal = torch.zeros(b, n, 2, **kw)
        self.human_radius = torch.full((b, n), scene.human_radius, **kw)
        self.human_v_pref = torch.full((b, n), scene.human_v_pref, **kw)
        self.human_time_horizon = torch.full((b, n), cfg.orca.time_horizon, **kw)
        self.human_neighbor_dist = torch.full((b, n), cfg.orca.neighbor_dist, **kw)
        self.robot_pos = self.robot_start.expand(b, 2).clone()
        self.robot_vel = torch.zeros(b, 2, **kw)
        to_goal = self.robot_goal - self.robot_start
        self.start_heading = float(torch.atan2(to_goal[1], to_goal[0]))
        self.robot_heading = torch.full((b,), self.start_heading, **kw)
        self.sensor = cfg.sensor
        self.scenario_seed = torch.zeros(b, dtype=torch.long, device=self.device)
        self.steps = torch.zeros(b, dtype=torch.long, device=self.device)
        self.human_model = torch.full((b, n), ORCA, dtype=torch.long, device=self.device)
        self.human_sees_robot = torch.ones(b, n, dtype=torch.bool, device=self.device)
        self.human_hsfm = torch.zeros(b, n, 4, **kw)
        # Each human's own social force parameters, for the models some human may follow ([1, 1, K] otherwise).
        uses = cfg.humans.uses
        self.human_sfm_params, self.human_hsfm_params = (
            torch.tensor(model.params(), **kw).expand(*((b, n) if name in uses else (1, 1)), -1).clone()
            for name, model in (("sfm", cfg.humans.sfm), ("hsfm", cfg.humans.hsfm))
        )
        # Which humans take part in each episode; the others are padding (a crowd size per episode).
        self.human_present = torch.ones(b, n, dtype=torch.bool, device=self.device)
        self.padded = scene.num_humans_min is not None and scene.num_humans_min < n
        # Whether the observed humans differ from the true ones (a limited sensor or padding).
        self.partial_view = not cfg.sensor.exact or self.padded
        self._block_start, self._block = 0, None
        rw = cfg.reward
        self._params = np.array(
            [
                cfg.time_step,
                cfg.time_limit,
                cfg.orca.radius_margin,
                scene.robot_radius,
                cfg.robot_v_pref,
                *scene.robot_goal,
                rw.success_reward,
                rw.collision_penalty,
                rw.discomfort_dist,
                rw.discomfort_penalty_factor,
                cfg.orca.time_horizon_obst,
            ],
            dtype=np.float64,
        )
        # The scene's static polygons, avoided by the humans' ORCA as RVO2 does (None: no obstacles).
        self.obstacles = ObstacleSet(scene.obstacles) if scene.obstacles else None
        # Their edges' start and end points [E, 2] (m), which the robot collides with (None: no obstacles).
        self.edges: tuple[Tensor, Tensor] | None = None
        if self.obstacles is not None:
            self.edges = tuple(torch.from_numpy(e).to(self.device) for e in self.obstacles.edges())
        # The obstacles as the social force model feels them: their edges' sampled points [P, 2] (m).
        self.sfm_points = torch.from_numpy(
            sample_edges(*self.obstacles.edges(), cfg.humans.sfm.resolution)
            if self.obstacles is not None
            else np.zeros((0, 2))
        ).to(self.device)
        partial = self.robot_visible and cfg.humans.reactivity < 1
        self._ints = np.array([cfg.orca.max_neighbors, int(self.robot_visible), int(partial)], dtype=np.int64)
        self._state_np, self._scratch, self._sense_np, self._drive_np = None, {}, None, None
        if backend == "numba":
            if self.drive.has_heading or cfg.sensor.directional:
                (lo0, lo1), (hi0, hi1) = command_bounds(cfg.robot, cfg.robot_v_pref)
                limits = (cfg.robot.wheel_base, cfg.time_step, lo0, lo1, hi0, hi1)
                kind = KINEMATICS.index(cfg.robot.kind)
                limits = np.array(limits, dtype=np.float64)
                self._drive_np = (kind, limits, cfg.sensor.directional, self.robot_heading.numpy())
            self._state_np = tuple(t.numpy() for t in self._state())
            # The compiled sensor's arguments but the observed states: views of the state, updated in place.
            no_edges = np.zeros((0, 2))
            starts, ends = self.obstacles.edges() if self.obstacles is not None else (no_edges, no_edges)
            state = (self.robot_pos, self.robot_heading, self.human_pos, self.human_radius, self.human_present)
            self._sense_np = (
                kernel_params(cfg.sensor), cfg.sensor.occlusion, *(t.numpy() for t in state), starts, ends,
                self.scenario_seed.numpy(), self.steps.numpy(),
            )  # fmt: skip

    def _state(self) -> tuple[Tensor, ...]:
        return (
            self.human_pos,
            self.human_vel,
            self.human_goal,
            self.human_radius,
            self.human_v_pref,
            self.human_time_horizon,
            self.human_neighbor_dist,
            self.robot_pos,
            self.robot_vel,
            self.steps,
            self.human_model,
            self.human_sees_robot,
            self.human_hsfm,
        )

    def scenes(self, seeds: np.ndarray) -> Scenes:
        """The scenes of consecutive scenario seeds, generated ahead in blocks to amortise the cost."""
        lo, hi = int(seeds[0]), int(seeds[-1]) + 1
        if self._block is None or lo < self._block_start or hi > self._block_start + len(self._block.human_pos):
            count = max(hi - lo, self.num_envs, _SCENE_BLOCK)
            self._block_start = lo
            cfg = self.cfg
            self._block = generate_scenes(
                self.scenario, range(lo, lo + count), self.num_humans, cfg.scene, cfg.diversity, cfg.orca, cfg.humans
            )
        return self._block.take(seeds - self._block_start)

    def reset_rows(self, rows: Tensor, seeds: np.ndarray) -> None:
        """Start scenario ``seeds[i]`` in row ``rows[i]`` (consecutive seeds; rows [R] int64)."""
        sc = self.scenes(seeds)
        attrs = sc.attributes
        new = (sc.human_pos, sc.human_goal, attrs.radius, attrs.v_pref, attrs.time_horizon, attrs.neighbor_dist)
        if self._state_np is not None:
            # On the CPU the state's numpy views take the rows directly (a few us, not tens).
            h_pos, h_vel, h_goal, h_radius, h_v_pref, h_th, h_nd, r_pos, r_vel, steps, h_model, h_sees, h_hs = (
                self._state_np
            )
            idx = rows.numpy()
            for dst, src in zip((h_pos, h_goal, h_radius, h_v_pref, h_th, h_nd), new, strict=True):
                dst[idx] = src
            h_model[idx], h_sees[idx] = sc.model, sc.sees_robot
            for dst, src in ((self.human_sfm_params, sc.sfm_params), (self.human_hsfm_params, sc.hsfm_params)):
                if src is not None:
                    dst.numpy()[idx] = src
            h_hs[idx] = _facing_the_goal(sc.human_pos, sc.human_goal)
            h_vel[idx], r_pos[idx], r_vel[idx], steps[idx] = 0.0, self.cfg.scene.robot_start, 0.0, 0
            self.human_present[rows] = torch.from_numpy(sc.present)
            self.robot_heading[rows] = self.start_heading
            self.scenario_seed[rows] = torch.as_tensor(seeds, device=self.device)
            return
        kw = {"device": self.device, "dtype": STATE_DTYPE}
        targets = (
            self.human_pos,
            self.human_goal,
            self.human_radius,
            self.human_v_pref,
            self.human_time_horizon,
            self.human_neighbor_dist,
        )
        for dst, src in zip(targets, new, strict=True):
            dst[rows] = torch.as_tensor(src, **kw)
        self.human_model[rows] = torch.as_tensor(sc.model, device=self.device)
        self.human_sees_robot[rows] = torch.as_tensor(sc.sees_robot, device=self.device)
        self.human_present[rows] = torch.as_tensor(sc.present, device=self.device)
        self.human_hsfm[rows] = torch.as_tensor(_facing_the_goal(sc.human_pos, sc.human_goal), **kw)
        for dst, src in ((self.human_sfm_params, sc.sfm_params), (self.human_hsfm_params, sc.hsfm_params)):
            if src is not None:
                dst[rows] = torch.as_tensor(src, **kw)
        self.human_vel[rows] = 0
        self.robot_pos[rows] = self.robot_start
        self.robot_vel[rows] = 0
        self.robot_heading[rows] = self.start_heading
        self.scenario_seed[rows] = torch.as_tensor(seeds, device=self.device)
        self.steps[rows] = 0

    def set_state(self, **values: Tensor | None) -> None:
        """Overwrite parts of the running episodes' state (``human_pos=...``, ``robot_vel=...``; shapes as
        the state's), copying into the state tensors; None values are skipped."""
        for name, value in values.items():
            if value is None:
                continue
            target = getattr(self, name)
            if tuple(value.shape) != tuple(target.shape):
                raise ValueError(f"set_state: {name} must have shape {tuple(target.shape)}, got {tuple(value.shape)}")
            target.copy_(value.to(device=self.device, dtype=target.dtype))

    def sense(self, human_states: Tensor, rows: Tensor | None = None) -> tuple[Tensor, Tensor]:
        """The humans' true states [B, N, 5] as the sensor reports them, and ``human_mask`` [B, N]; ``rows``
        [R] (int64): ``human_states`` are those rows' [R, N, 5], sensed from their state alone."""
        if not self.partial_view:
            if human_states.device.type == "cpu":  # numpy allocates a small array several times quicker
                return human_states, torch.from_numpy(np.ones(human_states.shape[:2], dtype=np.bool_))
            return human_states, torch.ones(human_states.shape[:2], dtype=torch.bool, device=human_states.device)
        if self._sense_np is not None:
            params, occlusion, *per_row, starts, ends, seed, step = self._sense_np
            if rows is not None:
                idx = rows.numpy()
                per_row, seed, step = [a[idx] for a in per_row], seed[idx], step[idx]
            out, mask = sense_scenes(params, occlusion, *per_row, starts, ends, seed, step, human_states.numpy())
            return torch.from_numpy(out), torch.from_numpy(mask)
        take = _rows_of(rows)
        seen = take(self.human_present)
        if not self.sensor.exact:
            seen = seen & visible(
                self.sensor, take(self.robot_pos), take(self.robot_heading), take(self.human_pos),
                take(self.human_radius), self.edges if self.sensor.occlusion else None,
            )  # fmt: skip
        seeds, steps = take(self.scenario_seed), take(self.steps)
        return observe(self.sensor, seen.to(human_states.device), human_states, seeds, steps)

    def scan(self, rows: Tensor | None = None) -> Tensor:
        """The LiDAR's ranges [B, beams] (m, ``sgnav.sim.lidar``) from the current state; ``rows`` [R]
        (int64): those rows' alone, [R, beams]."""
        take = _rows_of(rows)
        return lidar.scan(
            self.sensor.lidar, take(self.robot_pos), take(self.robot_heading), take(self.human_pos),
            take(self.human_radius), self.edges, take(self.scenario_seed), take(self.steps),
            compiled=self.backend == "numba",
        )  # fmt: skip

    def observation(self, dtype: torch.dtype) -> tuple[Tensor, Tensor, Tensor]:
        """``robot_state`` [B, 8] (or [B, 9] with the heading), the sensed ``human_states`` [B, N, 5] in
        ``dtype`` and ``human_mask`` [B, N]."""
        return self.observe(dtype)[:3]

    def observe(self, dtype: torch.dtype, rows: Tensor | None = None) -> tuple[Tensor, Tensor, Tensor, Tensor]:
        """``observation`` and the humans' true states [B, N, 5] in ``dtype`` that the sensor read; ``rows``
        [R] (int64): those rows' alone (batch R)."""
        take = _rows_of(rows)
        robot_pos = take(self.robot_pos)
        b = robot_pos.shape[0]
        robot_state = torch.cat(
            (
                self.robot_goal.expand(b, 2),
                robot_pos.new_full((b, 1), self.cfg.robot_v_pref),
                robot_pos,
                take(self.robot_vel),
                robot_pos.new_full((b, 1), self.cfg.scene.robot_radius),
                *((take(self.robot_heading).unsqueeze(-1),) if self.drive.has_heading else ()),
            ),
            dim=-1,
        )
        true = self.true_humans(dtype, rows)
        return robot_state.to(dtype), *self.sense(true, rows), true

    def true_humans(self, dtype: torch.dtype, rows: Tensor | None = None) -> Tensor:
        """The humans' true states [B, N, 5] in ``dtype``: position (2), velocity (2), radius (m, m/s);
        ``rows`` [R] (int64): those rows' alone."""
        take = _rows_of(rows)
        parts = (take(self.human_pos), take(self.human_vel), take(self.human_radius).unsqueeze(-1))
        return torch.cat(parts, dim=-1).to(dtype)

    def human_velocities(self) -> Tensor:
        """The humans' velocities [B, N, 2] (m/s) for the current state, each by its model."""
        return self._human_step()[0]

    def _human_step(self) -> tuple[Tensor, Tensor | None]:
        """The humans' velocities [B, N, 2] (m/s) and the headed social force model's next state (None
        without such humans), for the current state."""
        cfg, n = self.cfg, self.num_humans
        hsfm_state = None
        new_vel = torch.zeros_like(self.human_vel)
        uses = cfg.humans.uses
        if "orca" in uses:
            new_vel = torch.where((self.human_model == ORCA).unsqueeze(-1), self._orca_velocities(), new_vel)
        if "sfm" in uses:
            seen = self.human_sees_robot & self.robot_visible
            feels = torch.ones(self.num_envs, n, n, dtype=torch.bool, device=self.device)
            sfm = sfm_velocities(
                self.human_pos, self.human_vel, self.human_goal, self.human_radius, self.human_v_pref, feels,
                self.robot_pos, self.robot_vel, seen, self.sfm_points, self.human_sfm_params, cfg.time_step,
            )  # fmt: skip
            new_vel = torch.where((self.human_model == SFM).unsqueeze(-1), sfm, new_vel)
        if "linear" in uses:
            to_goal = self.human_goal - self.human_pos
            dist = torch.linalg.vector_norm(to_goal, dim=-1, keepdim=True)
            step = self.human_v_pref.unsqueeze(-1) * cfg.time_step
            linear = torch.where(dist < step, to_goal / cfg.time_step, to_goal / dist * self.human_v_pref.unsqueeze(-1))
            new_vel = torch.where((self.human_model == LINEAR).unsqueeze(-1), linear, new_vel)
        if "hsfm" in uses:
            seen = self.human_sees_robot & self.robot_visible
            mean_vel, state = hsfm_velocities(
                self.human_pos, self.human_vel, self.human_goal, self.human_radius, self.human_v_pref,
                self.human_hsfm, self.robot_pos, self.robot_vel, cfg.scene.robot_radius, seen, self.edges,
                self.human_hsfm_params, cfg.humans.hsfm.max_substep, cfg.time_step,
            )  # fmt: skip
            headed = self.human_model == HSFM
            new_vel = torch.where(headed.unsqueeze(-1), mean_vel, new_vel)
            hsfm_state = torch.where(headed.unsqueeze(-1), state, self.human_hsfm)
        return new_vel, hsfm_state

    def _orca_velocities(self) -> Tensor:
        """Every human's ORCA velocity [B, N, 2] (m/s)."""
        cfg, orca = self.cfg, self.cfg.orca
        pos, vel = self.human_pos, self.human_vel
        sees = None
        radius = self.human_radius + orca.radius_margin
        pref = preferred_velocity(pos, self.human_goal)
        speed, th, nd = self.human_v_pref, self.human_time_horizon, self.human_neighbor_dist
        if self.robot_visible:
            # The robot joins as one more agent; its own ORCA row is computed and discarded.
            b = self.num_envs
            pos = torch.cat((pos, self.robot_pos.unsqueeze(1)), 1)
            vel = torch.cat((vel, self.robot_vel.unsqueeze(1)), 1)
            radius = torch.cat((radius, radius.new_full((b, 1), cfg.scene.robot_radius + orca.radius_margin)), 1)
            pref = torch.cat((pref, pref.new_zeros(b, 1, 2)), 1)
            speed = torch.cat((speed, speed.new_full((b, 1), cfg.robot_v_pref)), 1)
            th = torch.cat((th, th.new_ones(b, 1)), 1)
            nd = torch.cat((nd, nd.new_ones(b, 1)), 1)
            if cfg.humans.reactivity < 1:
                # A human that does not see the robot leaves it out of its ORCA.
                a = self.num_humans + 1
                sees = torch.ones(b, a, a, dtype=torch.bool, device=self.device)
                sees[:, : self.num_humans, self.num_humans] = self.human_sees_robot
        f32 = (t.to(ORCA_DTYPE) for t in (pos, vel, radius, pref, speed))
        new_vel = orca_velocities(
            *f32,
            time_step=cfg.time_step,
            time_horizon=th.to(ORCA_DTYPE),
            neighbor_dist=nd.to(ORCA_DTYPE),
            max_neighbors=orca.max_neighbors,
            sees=sees,
            obstacles=self.obstacles,
            time_horizon_obst=orca.time_horizon_obst,
            backend=self.backend,
        )
        return new_vel[:, : self.num_humans].to(STATE_DTYPE)

    def step(self, command: Tensor, dtype: torch.dtype = torch.float32) -> StepResult:
        """Move every episode one step by the robot's ``command`` [B, 2] (``sgnav.sim.drive``: a holonomic
        robot's velocity (m/s), taken as it is; the other kinematics' commands are clipped to their limits);
        observations in ``dtype``."""
        if dtype not in NUMPY_DTYPES:
            raise ValueError(f"observation dtype must be torch.float32 or torch.float64, got {dtype}")
        command = command.to(device=self.device, dtype=STATE_DTYPE)
        robot_vel = command
        if self._drive_np is not None:
            robot_vel = torch.from_numpy(drive_scenes(*self._drive_np, command.contiguous().numpy()))
        elif self.drive.has_heading:
            command = clip_command(self.drive, command, self.cfg.robot_v_pref)
            robot_vel, heading = move(self.drive, self.robot_heading, command, self.cfg.time_step)
            self.robot_heading.copy_(heading)
        elif self.sensor.directional:  # a holonomic robot's sensor faces where it moves
            moving = torch.linalg.vector_norm(robot_vel, dim=-1) > 0
            self.robot_heading.copy_(
                torch.where(moving, torch.atan2(robot_vel[:, 1], robot_vel[:, 0]), self.robot_heading)
            )
        if self._state_np is not None:
            return self._step_kernel(robot_vel, dtype)
        return self._step_torch(robot_vel, dtype)

    def _work(self) -> tuple[tuple[np.ndarray, ...], tuple[np.ndarray, ...]]:
        """The step kernel's working arrays and the human models' for torch's current thread count (made once
        per count)."""
        from sgnav.sim.step_kernel import model_scratch, step_scratch

        threads = torch.get_num_threads()
        if threads not in self._scratch:
            n = self.num_humans
            geometry = edges = None
            if self.obstacles is not None:
                o = self.obstacles.arrays(np.float32)
                geometry = o.kernel_fields()
                edges = np.concatenate(self.obstacles.edges(), axis=1)
            sfm = (self.human_sfm_params.numpy(), self.sfm_points.cpu().numpy(), self.human_hsfm_params.numpy())
            self._scratch[threads] = (
                step_scratch(
                    self.num_envs, n, self.cfg.orca.max_neighbors, self.robot_visible, threads, geometry, edges
                ),
                model_scratch(self.num_envs, n, self.robot_visible, threads, sfm),
            )
        return self._scratch[threads]

    def _step_kernel(self, robot_vel: Tensor, dtype: torch.dtype) -> StepResult:
        from sgnav.sim.step_kernel import step_scenes

        b, n = self.num_envs, self.num_humans
        # numpy buffers wrapped without copies: allocating them is ~5x cheaper than torch.empty at batch 1.
        obs_dtype = NUMPY_DTYPES[dtype]
        outcome = np.empty((b, 1), dtype=np.int64)
        reward, d_min = np.empty((b, 1), obs_dtype), np.empty((b, 1), obs_dtype)
        flags = [np.empty((b, 1), dtype=np.bool_) for _ in range(4)]
        robot_state, human_states = np.empty((b, 8), obs_dtype), np.empty((b, n, 5), obs_dtype)
        step_scenes(
            self._state_np,
            robot_vel.contiguous().numpy(),
            self._params,
            self._ints,
            (d_min, outcome, reward, *flags),
            (robot_state, human_states),
            *self._work(),
        )
        if self.drive.has_heading:  # numpy's copy is a few us quicker than torch.cat at batch 1
            full = np.empty((b, 9), obs_dtype)
            full[:, :8], full[:, 8] = robot_state, self.robot_heading.numpy()
            robot_state = full
        arrays = (outcome, reward, d_min, *flags[:3])
        true = torch.from_numpy(human_states)
        humans, mask = self.sense(true)
        return StepResult(*(torch.from_numpy(a) for a in arrays), torch.from_numpy(robot_state), humans,
                          torch.from_numpy(flags[3]), mask, true)  # fmt: skip

    def _step_torch(self, robot_vel: Tensor, dtype: torch.dtype) -> StepResult:
        cfg, dt = self.cfg, self.cfg.time_step
        human_vel, hsfm_state = self._human_step()
        rel_pos = self.human_pos - self.robot_pos.unsqueeze(1)
        rel_vel = self.human_vel - robot_vel.unsqueeze(1)
        surface = closest_approach(rel_pos, rel_vel, dt) - self.human_radius - cfg.scene.robot_radius
        d_min = surface.amin(-1) if self.num_humans else surface.new_full((self.num_envs,), torch.inf)
        end = self.robot_pos + robot_vel * dt
        wall = torch.full_like(d_min, torch.inf)
        if self.edges is not None:
            path = segment_distance(self.robot_pos.unsqueeze(1), end.unsqueeze(1), *self.edges)
            wall = path.amin(-1) - cfg.scene.robot_radius
        d_min = torch.minimum(d_min, wall)
        collision = d_min < 0
        reached = torch.linalg.vector_norm(end - self.robot_goal, dim=-1) < cfg.scene.robot_radius
        timeout = self.steps.to(STATE_DTYPE) * dt >= cfg.time_limit - 1
        outcome, reward = outcome_and_reward(timeout, collision, reached, d_min, dt, cfg.reward)
        self.robot_pos.copy_(end)
        self.robot_vel.copy_(robot_vel)
        self.human_pos.add_(human_vel * dt)
        self.human_vel.copy_(human_vel)
        if hsfm_state is not None:
            self.human_hsfm.copy_(hsfm_state)
        self.steps.add_(1)
        outcome = outcome.unsqueeze(-1)
        terminated = (outcome == Outcome.SUCCESS) | (outcome == Outcome.COLLISION)
        truncated = outcome == Outcome.TIMEOUT
        col = (reward.unsqueeze(-1).to(dtype), d_min.unsqueeze(-1).to(dtype))
        hit_wall = (outcome == Outcome.COLLISION) & (wall < 0).unsqueeze(-1)
        robot_state, humans, mask, true = self.observe(dtype)
        return StepResult(outcome, *col, terminated, truncated, terminated | truncated, robot_state, humans, hit_wall,
                          mask, true)  # fmt: skip
