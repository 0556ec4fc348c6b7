"""RVO2's ORCA compiled for the CPU with numba: one agent at a time, scenes in parallel.

The same algorithm as ``RVO::Agent::computeNeighbors`` / ``computeNewVelocity`` of RVO2 2.0 for
agents without static obstacles, written as RVO2 writes it (scalar code, the same operation order,
the incremental ``linearProgram1/2`` with early exits and the ``linearProgram3`` fallback), so that
float32 inputs give RVO2's float32 results bit for bit. The neighbour lists are RVO2's (the
``max_neighbors`` nearest strictly within ``neighbor_dist``, nearest first; equal distances keep the
lower index). ``sgnav.sim.orca.orca_velocities`` is the public entry point.

Numba types float32 arithmetic as float32 only when every operand is float32, so the constants
below are numpy float32 scalars: a bare Python float would silently promote the arithmetic to
float64 and break RVO2 parity. No ``fastmath``: it would allow reassociation and fused multiply-adds.
"""

from __future__ import annotations

import numba
import numpy as np

ZERO = np.float32(0.0)
HALF = np.float32(0.5)
ONE = np.float32(1.0)

PAD = 16
"""Unused elements after each thread's row of the working arrays (>= 64 bytes), so that two threads
never write to one cache line (false sharing made the parallel step slower than the serial one)."""

MIN_AGENTS_PER_THREAD = 1024
"""Below this many agents in one call the kernel runs on the calling thread (a parallel launch costs more)."""


@numba.njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def _det(ax, ay, bx, by):
    return ax * by - ay * bx


@numba.njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def _linear_program1(ptx, pty, dx, dy, line, speed, optx, opty, direction_opt, eps, out):
    """RVO2's ``linearProgram1`` on line ``line`` bounded by lines [0, line); writes ``out`` on success."""
    dot = ptx[line] * dx[line] + pty[line] * dy[line]
    disc = dot * dot + speed * speed - (ptx[line] * ptx[line] + pty[line] * pty[line])
    if disc < ZERO:
        return False
    sqrt_disc = np.sqrt(disc)
    t_left = -dot - sqrt_disc
    t_right = -dot + sqrt_disc
    for i in range(line):
        denom = _det(dx[line], dy[line], dx[i], dy[i])
        numer = _det(dx[i], dy[i], ptx[line] - ptx[i], pty[line] - pty[i])
        if abs(denom) <= eps:
            if numer < ZERO:
                return False
            continue
        t = numer / denom
        if denom >= ZERO:
            t_right = min(t_right, t)
        else:
            t_left = max(t_left, t)
        if t_left > t_right:
            return False
    if direction_opt:
        t = t_right if optx * dx[line] + opty * dy[line] > ZERO else t_left
    else:
        t = dx[line] * (optx - ptx[line]) + dy[line] * (opty - pty[line])
        if t < t_left:
            t = t_left
        elif t > t_right:
            t = t_right
    out[0] = ptx[line] + t * dx[line]
    out[1] = pty[line] + t * dy[line]
    return True


@numba.njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def _linear_program2(ptx, pty, dx, dy, n_lines, speed, optx, opty, direction_opt, eps, out):
    """RVO2's ``linearProgram2`` over lines [0, n_lines); returns the failing line (n_lines if none)."""
    if direction_opt:
        out[0] = optx * speed
        out[1] = opty * speed
    else:
        norm_sq = optx * optx + opty * opty
        if norm_sq > speed * speed:
            inv_norm = ONE / np.sqrt(norm_sq)
            out[0] = optx * inv_norm * speed
            out[1] = opty * inv_norm * speed
        else:
            out[0] = optx
            out[1] = opty
    for i in range(n_lines):
        if _det(dx[i], dy[i], ptx[i] - out[0], pty[i] - out[1]) > ZERO:
            keep_x, keep_y = out[0], out[1]
            if not _linear_program1(ptx, pty, dx, dy, i, speed, optx, opty, direction_opt, eps, out):
                out[0], out[1] = keep_x, keep_y
                return i
    return n_lines


@numba.njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def _linear_program3(ptx, pty, dx, dy, n_lines, begin, speed, eps, out, proj, tmp):
    """RVO2's ``linearProgram3`` (no obstacle lines): the velocity that least violates lines [begin, n_lines)."""
    qx, qy, qdx, qdy = proj[0], proj[1], proj[2], proj[3]
    distance = ZERO
    for i in range(begin, n_lines):
        if _det(dx[i], dy[i], ptx[i] - out[0], pty[i] - out[1]) > distance:
            count = 0
            for j in range(i):
                determinant = _det(dx[i], dy[i], dx[j], dy[j])
                if abs(determinant) <= eps:
                    if dx[i] * dx[j] + dy[i] * dy[j] > ZERO:
                        continue
                    qx[count] = HALF * (ptx[i] + ptx[j])
                    qy[count] = HALF * (pty[i] + pty[j])
                else:
                    s = _det(dx[j], dy[j], ptx[i] - ptx[j], pty[i] - pty[j]) / determinant
                    qx[count] = ptx[i] + s * dx[i]
                    qy[count] = pty[i] + s * dy[i]
                ex, ey = dx[j] - dx[i], dy[j] - dy[i]
                inv_len = ONE / np.sqrt(ex * ex + ey * ey)
                qdx[count] = ex * inv_len
                qdy[count] = ey * inv_len
                count += 1
            tmp[0], tmp[1] = out[0], out[1]
            # A failure here is floating-point noise (RVO2's comment): the previous result is kept.
            if _linear_program2(qx, qy, qdx, qdy, count, speed, -dy[i], dx[i], True, eps, tmp) >= count:
                out[0], out[1] = tmp[0], tmp[1]
            distance = _det(dx[i], dy[i], ptx[i] - out[0], pty[i] - out[1])


@numba.njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def agent_velocity(
    pos, vel, radius, pref, speed, nd_sq, inv_th, inv_dt, sees, use_sees, k, eps, s, i, n, out, nb_idx, nb_dsq, lines,
    proj, cand_d, cand_j,
):  # fmt: skip
    """New velocity of agent i of the n agents of scene s, written to ``out`` [2]; the other arrays are scratch."""
    px, py = pos[s, i, 0], pos[s, i, 1]
    # RVO2 keeps the k nearest agents strictly within neighbor_dist, nearest first, by insertion with
    # strict comparisons (equal distances: first seen first). The same list, without the insertion's
    # serial shifts: each candidate's slot is its rank by (distance, index), a loop the compiler vectorises.
    range_sq = nd_sq[s, i]
    cnt = 0
    if k > 0:
        for j in range(n):
            if j == i or (use_sees and not sees[s, i, j]):
                continue
            ox, oy = px - pos[s, j, 0], py - pos[s, j, 1]
            dist_sq = ox * ox + oy * oy
            if dist_sq < range_sq:
                cand_d[cnt] = dist_sq
                cand_j[cnt] = j
                cnt += 1
    for a in range(cnt):
        da = cand_d[a]
        rank = 0
        for b in range(cnt):
            db = cand_d[b]
            rank += (db < da) | ((db == da) & (b < a))
        if rank < k:
            nb_dsq[rank] = da
            nb_idx[rank] = cand_j[a]
    count = min(cnt, k)

    ptx, pty, ldx, ldy = lines[0], lines[1], lines[2], lines[3]
    vx, vy, r, ith = vel[s, i, 0], vel[s, i, 1], radius[s, i], inv_th[s, i]
    for q in range(count):
        j = nb_idx[q]
        rel_px, rel_py = pos[s, j, 0] - px, pos[s, j, 1] - py
        rel_vx, rel_vy = vx - vel[s, j, 0], vy - vel[s, j, 1]
        dist_sq = rel_px * rel_px + rel_py * rel_py
        comb_r = r + radius[s, j]
        comb_r_sq = comb_r * comb_r
        if dist_sq > comb_r_sq:
            wx = rel_vx - ith * rel_px
            wy = rel_vy - ith * rel_py
            w_len_sq = wx * wx + wy * wy
            dot1 = wx * rel_px + wy * rel_py
            if dot1 < ZERO and dot1 * dot1 > comb_r_sq * w_len_sq:
                w_len = np.sqrt(w_len_sq)
                inv_w_len = ONE / w_len
                unit_wx, unit_wy = wx * inv_w_len, wy * inv_w_len
                ldx[q], ldy[q] = unit_wy, -unit_wx
                scale = comb_r * ith - w_len
                ux, uy = scale * unit_wx, scale * unit_wy
            else:
                leg = np.sqrt(dist_sq - comb_r_sq)
                inv_dist_sq = ONE / dist_sq
                if _det(rel_px, rel_py, wx, wy) > ZERO:
                    ldx[q] = (rel_px * leg - rel_py * comb_r) * inv_dist_sq
                    ldy[q] = (rel_px * comb_r + rel_py * leg) * inv_dist_sq
                else:
                    ldx[q] = -((rel_px * leg + rel_py * comb_r) * inv_dist_sq)
                    ldy[q] = -((-rel_px * comb_r + rel_py * leg) * inv_dist_sq)
                dot2 = rel_vx * ldx[q] + rel_vy * ldy[q]
                ux, uy = dot2 * ldx[q] - rel_vx, dot2 * ldy[q] - rel_vy
        else:
            # Already overlapping: project on the cut-off circle of one time step instead.
            wx = rel_vx - inv_dt * rel_px
            wy = rel_vy - inv_dt * rel_py
            w_len = np.sqrt(wx * wx + wy * wy)
            inv_w_len = ONE / w_len
            unit_wx, unit_wy = wx * inv_w_len, wy * inv_w_len
            ldx[q], ldy[q] = unit_wy, -unit_wx
            scale = comb_r * inv_dt - w_len
            ux, uy = scale * unit_wx, scale * unit_wy
        ptx[q] = vx + HALF * ux
        pty[q] = vy + HALF * uy

    sp = speed[s, i]
    fail = _linear_program2(ptx, pty, ldx, ldy, count, sp, pref[s, i, 0], pref[s, i, 1], False, eps, out)
    if fail < count:
        _linear_program3(ptx, pty, ldx, ldy, count, fail, sp, eps, out, proj, out[2:])


def scratch(chunks: int, agents: int, k: int, dtype: np.dtype) -> tuple[np.ndarray, ...]:
    """Working arrays of ``agent_velocity`` for ``chunks`` threads, for scenes of ``agents`` agents and
    up to k neighbours each.

    (nb_idx [C, K], nb_dsq [C, K], lines [C, 4, K], proj [C, 4, K], out [C, 4], candidate distances
    [C, A], candidate indices [C, A]), each row padded by ``PAD``: the kernels run without numba's reference counting
    (``_nrt=False``, which would otherwise cost more than the arithmetic of a small crowd), so they
    cannot allocate and take these from the caller.
    """
    width = max(k, 1) + PAD
    return (
        np.empty((chunks, width), np.int64),
        np.empty((chunks, width), dtype),
        np.empty((chunks, 4, width), dtype),
        np.empty((chunks, 4, width), dtype),
        np.empty((chunks, 4 + PAD), dtype),
        np.empty((chunks, agents + PAD), dtype),
        np.empty((chunks, agents + PAD), np.int64),
    )


@numba.njit(cache=True, error_model="numpy", _nrt=False)
def _scenes(pos, vel, radius, pref, speed, nd_sq, inv_th, inv_dt, sees, use_sees, k, eps, lo, hi, new_vel, work, c):
    """ORCA velocities of every agent of scenes [lo, hi) into ``new_vel``, with the working arrays ``work[:][c]``."""
    nb_idx, nb_dsq, lines, proj, out = work[0][c], work[1][c], work[2][c], work[3][c], work[4][c]
    cand_d, cand_j = work[5][c], work[6][c]
    n = pos.shape[1]
    for s in range(lo, hi):
        for i in range(n):
            agent_velocity(
                pos, vel, radius, pref, speed, nd_sq, inv_th, inv_dt, sees, use_sees, k, eps, s, i, n, out, nb_idx,
                nb_dsq, lines, proj, cand_d, cand_j,
            )  # fmt: skip
            new_vel[s, i, 0] = out[0]
            new_vel[s, i, 1] = out[1]


@numba.njit(cache=True, error_model="numpy", _nrt=False, parallel=True)
def _scenes_parallel(pos, vel, radius, pref, speed, nd_sq, inv_th, inv_dt, sees, use_sees, k, eps, new_vel, work):
    m, chunks = pos.shape[0], work[0].shape[0]
    for c in numba.prange(chunks):
        lo, hi = c * m // chunks, (c + 1) * m // chunks
        _scenes(pos, vel, radius, pref, speed, nd_sq, inv_th, inv_dt, sees, use_sees, k, eps, lo, hi, new_vel, work, c)


def worker_threads(threads: int, agents: int) -> int:
    """How many threads a call over ``agents`` agents uses: at most ``threads``, and a launch only pays
    off with ``MIN_AGENTS_PER_THREAD`` agents per thread."""
    return max(1, min(threads, agents // MIN_AGENTS_PER_THREAD, numba.config.NUMBA_NUM_THREADS))


def run_parallel(kernel, *args) -> None:
    """Call a ``parallel=True`` kernel on as many numba threads as its working arrays have chunks."""
    chunks = args[-1][0].shape[0]
    previous = numba.get_num_threads()
    numba.set_num_threads(chunks)
    try:
        kernel(*args)
    finally:
        numba.set_num_threads(previous)


def orca_kernel(
    pos: np.ndarray,
    vel: np.ndarray,
    radius: np.ndarray,
    pref: np.ndarray,
    speed: np.ndarray,
    neighbor_dist: np.ndarray,
    time_horizon: np.ndarray,
    time_step: float,
    max_neighbors: int,
    sees: np.ndarray | None,
    threads: int,
) -> np.ndarray:
    """ORCA velocities [M, N, 2] (m/s) of M scenes of N agents; every array C-contiguous, one float dtype.

    Shapes: pos, vel, pref [M, N, 2] (m, m/s); radius, speed, neighbor_dist, time_horizon [M, N]
    (m, m/s, m, s); sees [M, N, N] bool or None. ``threads`` caps the worker threads.
    """
    dtype = pos.dtype.type
    m, n = pos.shape[:2]
    k = max(min(max_neighbors, n - 1), 0)
    # RVO2 squares the neighbour distance and inverts the horizons in the agents' precision.
    nd_sq = neighbor_dist * neighbor_dist
    inv_th = dtype(1.0) / time_horizon
    inv_dt = dtype(1.0) / dtype(time_step)
    eps = dtype(1e-5)
    use_sees = sees is not None
    mask = sees if use_sees else np.ones((1, 1, 1), np.bool_)
    new_vel = np.empty_like(pos)
    chunks = worker_threads(threads, m * n)
    work = scratch(chunks, n, k, pos.dtype)
    args = (pos, vel, radius, pref, speed, nd_sq, inv_th, inv_dt, mask, use_sees, k, eps)
    if chunks == 1:
        _scenes(*args, 0, m, new_vel, work, 0)
    else:
        run_parallel(_scenes_parallel, *args, new_vel, work)
    return new_vel
