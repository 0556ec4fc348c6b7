"""One whole CrowdSim step per scene, compiled with numba: the humans' models (ORCA, the social force
model and its headed variant, straight lines, standing), the robot's collision (with
humans and obstacles) and goal checks, the reward, the Euler update and the next observation, scenes in parallel.

It does in one pass what ``sgnav.sim.crowd_sim.CrowdSim`` does with tensor operations on other devices,
with the same operations in the same order (float64 state, float32 ORCA as RVO2), so both give the
same episodes. Everything is updated in place; the caller owns the arrays.
"""

from __future__ import annotations

import numba
import numpy as np

from sgnav.sim.hsfm_kernel import hsfm_velocity
from sgnav.sim.human_models import HSFM, LINEAR, ORCA, SFM
from sgnav.sim.orca_kernel import (
    PAD,
    agent_velocity,
    no_obstacles,
    obstacle_scratch,
    run_parallel,
    scratch,
    worker_threads,
)
from sgnav.sim.segment_kernel import segment_distance
from sgnav.sim.sfm_kernel import MEMO, sfm_velocity

RUNNING, SUCCESS, COLLISION, TIMEOUT = 0, 1, 2, 3
"""``sgnav.sim.rewards.Outcome`` codes (numba cannot read the IntEnum)."""


@numba.njit(cache=True, error_model="numpy", _nrt=False)
def _scene_steps(
    h_pos, h_vel, h_goal, h_radius, h_v_pref, h_th, h_nd, r_pos, r_vel, steps, h_model, h_sees, h_hs, r_cmd,
    params, ints, d_min, outcome, reward, flags, robot_obs, human_obs, lo, hi, models, work, c,
):  # fmt: skip
    (dt, time_limit, margin, r_radius, r_v_pref, gx, gy, success, collision, discomfort, factor, tho) = params
    max_neighbors, visible, partial = ints[0], ints[1] != 0, ints[2] != 0
    n = h_pos.shape[1]
    a = n + 1 if visible else n
    nb_idx, nb_dsq, lines, proj, out = work[0][c], work[1][c], work[2][c], work[3][c], work[4][c]
    cand_d, cand_j = work[5][c], work[6][c]
    # The scene's agents in float32 for ORCA, as row c of the per-thread arrays.
    pos, vel, pref, radius, speed, nd_sq, inv_th, new_vel = work[7:15]
    f32 = np.float32
    k = min(max_neighbors, a - 1)
    inv_dt = f32(1.0) / f32(dt)
    eps = f32(1e-5)
    one = f32(1.0)
    no_mask = work[15]
    ob_d, ob_v, query = work[16][c], work[17][c], work[18][c]
    obst = (work[19], work[20], work[21], work[22], work[23], work[24], work[25], work[26], work[27])
    inv_tho, obst_range_sq, edges = work[28], work[29], work[30]
    sfm_p, sfm_points, sees, everyone, hsfm_p, memo = models
    f32_tho = np.float32(tho)
    for s in range(lo, hi):
        for i in range(n):
            pos[c, i, 0], pos[c, i, 1] = f32(h_pos[s, i, 0]), f32(h_pos[s, i, 1])
            vel[c, i, 0], vel[c, i, 1] = f32(h_vel[s, i, 0]), f32(h_vel[s, i, 1])
            ox, oy = h_goal[s, i, 0] - h_pos[s, i, 0], h_goal[s, i, 1] - h_pos[s, i, 1]
            dist = np.sqrt(ox * ox + oy * oy)
            if dist > 1.0:
                ox, oy = ox / dist, oy / dist
            pref[c, i, 0], pref[c, i, 1] = f32(ox), f32(oy)
            radius[c, i] = f32(h_radius[s, i] + margin)
            speed[c, i] = f32(h_v_pref[s, i])
            nd = f32(h_nd[s, i])
            nd_sq[c, i] = nd * nd
            inv_th[c, i] = one / f32(h_th[s, i])
            # RVO2's obstacle range: time_horizon_obst * max_speed + radius, squared in float32.
            reach = f32_tho * speed[c, i] + radius[c, i]
            obst_range_sq[c, i] = reach * reach
            inv_tho[c, i] = one / f32_tho
        if visible:
            # The robot joins as one more agent; its own ORCA row is never computed.
            pos[c, n, 0], pos[c, n, 1] = f32(r_pos[s, 0]), f32(r_pos[s, 1])
            vel[c, n, 0], vel[c, n, 1] = f32(r_vel[s, 0]), f32(r_vel[s, 1])
            pref[c, n, 0], pref[c, n, 1] = f32(0.0), f32(0.0)
            radius[c, n] = f32(r_radius + margin)
            speed[c, n] = f32(r_v_pref)
            nd_sq[c, n], inv_th[c, n] = one, one
            if partial:
                for i in range(n):
                    sees[c, i, n] = h_sees[s, i]
        for i in range(n):
            model = h_model[s, i]
            if model == ORCA:
                agent_velocity(
                    pos, vel, radius, pref, speed, nd_sq, inv_th, inv_dt, sees if partial else no_mask, partial, k,
                    eps, c, i, a, out, nb_idx, nb_dsq, lines, proj, cand_d, cand_j, obst, inv_tho, obst_range_sq,
                    ob_d, ob_v, query,
                )  # fmt: skip
                new_vel[c, i, 0], new_vel[c, i, 1] = np.float64(out[0]), np.float64(out[1])
            elif model == SFM:
                new_vel[c, i, 0], new_vel[c, i, 1] = sfm_velocity(
                    h_pos, h_vel, h_goal, h_radius, h_v_pref, s, i, everyone, r_pos[s, 0], r_pos[s, 1],
                    r_vel[s, 0], r_vel[s, 1], visible and h_sees[s, i], sfm_points, sfm_p[s, i], dt, memo[c],
                )  # fmt: skip
            elif model == HSFM:
                new_vel[c, i, 0], new_vel[c, i, 1] = hsfm_velocity(
                    h_pos, h_vel, h_goal, h_radius, h_v_pref, h_hs, s, i, r_pos[s, 0], r_pos[s, 1], r_vel[s, 0],
                    r_vel[s, 1], r_radius, visible and h_sees[s, i], edges, hsfm_p[s, i], dt,
                )  # fmt: skip
            elif model == LINEAR:
                lx, ly = h_goal[s, i, 0] - h_pos[s, i, 0], h_goal[s, i, 1] - h_pos[s, i, 1]
                dist = np.sqrt(lx * lx + ly * ly)
                if dist < h_v_pref[s, i] * dt:
                    new_vel[c, i, 0], new_vel[c, i, 1] = lx / dt, ly / dt
                else:
                    new_vel[c, i, 0], new_vel[c, i, 1] = lx / dist * h_v_pref[s, i], ly / dist * h_v_pref[s, i]
            else:
                new_vel[c, i, 0], new_vel[c, i, 1] = 0.0, 0.0

        cvx, cvy = r_cmd[s, 0], r_cmd[s, 1]
        px, py = r_pos[s, 0], r_pos[s, 1]
        ex, ey = px + cvx * dt, py + cvy * dt
        closest = np.inf
        for i in range(n):
            rel_px, rel_py = h_pos[s, i, 0] - px, h_pos[s, i, 1] - py
            sx, sy = (h_vel[s, i, 0] - cvx) * dt, (h_vel[s, i, 1] - cvy) * dt
            seg_sq = sx * sx + sy * sy
            u = 0.0
            if seg_sq > 0:
                u = -(rel_px * sx + rel_py * sy) / seg_sq
                u = min(max(u, 0.0), 1.0)
            cx, cy = rel_px + u * sx, rel_py + u * sy
            surface = np.sqrt(cx * cx + cy * cy) - h_radius[s, i] - r_radius
            closest = min(closest, surface)
        # The static edges, from the robot's path over the step (the humans' distance is relative motion).
        wall = np.inf
        for e in range(edges.shape[0]):
            wall = min(wall, segment_distance(px, py, ex, ey, edges[e, 0], edges[e, 1], edges[e, 2], edges[e, 3]))
        wall = wall - r_radius
        closest = min(closest, wall)
        gdx, gdy = ex - gx, ey - gy
        reached = np.sqrt(gdx * gdx + gdy * gdy) < r_radius
        if steps[s] * dt >= time_limit - 1:
            code, rew = TIMEOUT, 0.0
        elif closest < 0:
            code, rew = COLLISION, collision
        elif reached:
            code, rew = SUCCESS, success
        elif closest < discomfort:
            code, rew = RUNNING, (closest - discomfort) * factor * dt
        else:
            code, rew = RUNNING, 0.0

        r_pos[s, 0], r_pos[s, 1] = ex, ey
        r_vel[s, 0], r_vel[s, 1] = cvx, cvy
        for i in range(n):
            h_pos[s, i, 0] = h_pos[s, i, 0] + new_vel[c, i, 0] * dt
            h_pos[s, i, 1] = h_pos[s, i, 1] + new_vel[c, i, 1] * dt
            h_vel[s, i, 0], h_vel[s, i, 1] = new_vel[c, i, 0], new_vel[c, i, 1]
        steps[s] += 1
        obs_t = d_min.dtype.type
        d_min[s, 0], outcome[s, 0], reward[s, 0] = obs_t(closest), code, obs_t(rew)
        ended = code == SUCCESS or code == COLLISION
        flags[0][s, 0], flags[1][s, 0], flags[2][s, 0] = ended, code == TIMEOUT, ended or code == TIMEOUT
        flags[3][s, 0] = code == COLLISION and wall < 0
        _write_observation(h_pos, h_vel, h_radius, r_pos, r_vel, params, s, robot_obs, human_obs)


@numba.njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def _write_observation(h_pos, h_vel, h_radius, r_pos, r_vel, params, s, robot_obs, human_obs):
    """Row s of ``robot_state`` (goal, v_pref, position, velocity, radius) and ``human_states``."""
    dt_ = robot_obs.dtype.type
    robot_obs[s, 0], robot_obs[s, 1], robot_obs[s, 2] = dt_(params[5]), dt_(params[6]), dt_(params[4])
    robot_obs[s, 3], robot_obs[s, 4] = dt_(r_pos[s, 0]), dt_(r_pos[s, 1])
    robot_obs[s, 5], robot_obs[s, 6] = dt_(r_vel[s, 0]), dt_(r_vel[s, 1])
    robot_obs[s, 7] = dt_(params[3])
    for i in range(h_pos.shape[1]):
        human_obs[s, i, 0], human_obs[s, i, 1] = dt_(h_pos[s, i, 0]), dt_(h_pos[s, i, 1])
        human_obs[s, i, 2], human_obs[s, i, 3] = dt_(h_vel[s, i, 0]), dt_(h_vel[s, i, 1])
        human_obs[s, i, 4] = dt_(h_radius[s, i])


@numba.njit(cache=True, error_model="numpy", _nrt=False, parallel=True)
def _scene_steps_parallel(
    h_pos, h_vel, h_goal, h_radius, h_v_pref, h_th, h_nd, r_pos, r_vel, steps, h_model, h_sees, h_hs, r_cmd,
    params, ints, d_min, outcome, reward, flags, robot_obs, human_obs, models, work,
):  # fmt: skip
    m, chunks = h_pos.shape[0], work[0].shape[0]
    for c in numba.prange(chunks):
        _scene_steps(
            h_pos, h_vel, h_goal, h_radius, h_v_pref, h_th, h_nd, r_pos, r_vel, steps, h_model, h_sees, h_hs,
            r_cmd, params, ints, d_min, outcome, reward, flags, robot_obs, human_obs, c * m // chunks,
            (c + 1) * m // chunks, models, work, c,
        )  # fmt: skip


def step_scratch(
    num_envs: int,
    num_humans: int,
    max_neighbors: int,
    robot_visible: bool,
    threads: int,
    obstacles: tuple[np.ndarray, ...] | None = None,
    edges: np.ndarray | None = None,
) -> tuple[np.ndarray, ...]:
    """The working arrays of ``step_scenes`` for a batch: allocate once, reuse for every step.

    ``obstacles``: the scene's processed obstacles in float32, as ``orca_kernel`` takes them; ``edges``:
    their edges [E, 4] (start x, y, end x, y; m, float64) that the robot collides with."""
    agents = num_humans + int(robot_visible)
    chunks = worker_threads(threads, num_envs * max(num_humans, 1))
    k = max(min(max_neighbors, agents - 1), 0)
    f32 = np.float32
    geometry = no_obstacles(np.dtype(f32)) if obstacles is None else obstacles
    vertices = geometry[0].shape[0]
    return (
        *scratch(chunks, agents, k, np.dtype(f32), vertices),
        *(np.empty((chunks, agents + PAD, 2), f32) for _ in range(3)),
        *(np.empty((chunks, agents + PAD), f32) for _ in range(4)),
        np.empty((chunks, num_humans + PAD, 2), np.float64),
        np.ones((1, 1, 1), np.bool_),
        *obstacle_scratch(chunks, vertices, np.dtype(f32)),
        # Flat, not nested: a parallel kernel's arguments may not hold a tuple inside a tuple.
        *geometry,
        *(np.empty((chunks, agents + PAD), f32) for _ in range(2)),
        np.zeros((0, 4)) if edges is None else np.ascontiguousarray(edges, np.float64),
    )


def model_scratch(
    num_envs: int, num_humans: int, robot_visible: bool, threads: int, params: tuple[np.ndarray, ...]
) -> tuple[np.ndarray, ...]:
    """The human models' arrays of ``step_scenes``: each human's social force model parameters [B, N, 12]
    (``SfmConfig.params()`` order) and the obstacle points [P, 2], ORCA's per-chunk view of the robot (for
    humans blind to the visible robot), an all-true mask of the humans, each human's headed social force
    model parameters [B, N, 13] (``HsfmConfig.params()``) and the social forces' per-chunk memo
    ([C, N, N, MEMO], ``sgnav.sim.sfm_kernel.sfm_velocity``); ``params`` = (sfm params, sfm points,
    hsfm params). The parameter arrays are taken as they are (views of the simulator's state, updated in place
    at every reset); [1, 1, K] where no human follows the model."""
    chunks = worker_threads(threads, num_envs * max(num_humans, 1))
    agents = num_humans + int(robot_visible)
    sfm_p, points, hsfm_p = params
    for p in (sfm_p, hsfm_p):
        if p.dtype != np.float64 or p.ndim != 3 or not p.flags.c_contiguous:
            raise ValueError(f"the models' parameters must be C-contiguous float64 [B, N, K], got {p.dtype} {p.shape}")
    return (
        sfm_p,
        np.ascontiguousarray(points, np.float64),
        np.ones((chunks, agents + PAD, agents + PAD) if robot_visible else (1, 1, 1), np.bool_),
        np.ones(num_humans + PAD, np.bool_),
        hsfm_p,
        np.full((chunks, max(num_humans, 1), max(num_humans, 1), MEMO), np.nan),
    )


def step_scenes(
    state: tuple[np.ndarray, ...],
    r_cmd: np.ndarray,
    params: np.ndarray,
    ints: np.ndarray,
    results: tuple[np.ndarray, ...],
    obs: tuple[np.ndarray, np.ndarray],
    work: tuple[np.ndarray, ...],
    models: tuple[np.ndarray, ...],
) -> None:
    """Step every scene once, in place, on as many threads as ``work`` (``step_scratch``) has chunks.

    Args:
        state: (h_pos [B, N, 2], h_vel [B, N, 2], h_goal [B, N, 2], h_radius, h_v_pref, h_time_horizon,
            h_neighbor_dist [B, N], r_pos [B, 2], r_vel [B, 2], steps [B] int64, h_model [B, N] int64 (the
            human models' codes), h_sees [B, N] bool (sees the robot), h_hs [B, N, 4] (the headed social
            force model's state)); float64 (m, m/s, s).
        r_cmd: the robot's velocity for this step [B, 2] (m/s).
        params: float64 (dt, time_limit, radius_margin, robot_radius, robot_v_pref, goal_x, goal_y,
            success, collision, discomfort_dist, discomfort_factor, time_horizon_obst).
        ints: int64 (max_neighbors, robot_visible, some humans do not see the visible robot).
        results: (d_min [B, 1] and reward [B, 1] in the observation dtype, outcome [B, 1] int64, and the
            bool [B, 1] flags (terminated: success or collision, truncated: time-out, done, and
            collision_obstacle: a collision that touches an obstacle)), written.
        obs: (robot_state [B, 8], human_states [B, N, 5]) in the observation dtype, written.
        work: the working arrays.
        models: the human models' arrays (``model_scratch``, for as many threads).
    """
    d_min, outcome, reward, *flags = results
    args = (*state, r_cmd, params, ints, d_min, outcome, reward, tuple(flags), *obs)
    if work[0].shape[0] == 1:
        _scene_steps(*args, 0, state[0].shape[0], models, work, 0)
    else:
        run_parallel(_scene_steps_parallel, *args, models, work)
