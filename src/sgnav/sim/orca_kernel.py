"""RVO2's ORCA compiled for the CPU with numba: one agent at a time, scenes in parallel.

The same algorithm as ``RVO::Agent::computeNeighbors`` / ``computeNewVelocity`` of RVO2 2.0, static
obstacles included, written as RVO2 writes it (scalar code, the same operation order, the obstacle
tree's traversal, the obstacles' ORCA lines before the agents', the incremental ``linearProgram1/2``
with early exits and the ``linearProgram3`` fallback that keeps the obstacle lines hard), so that
float32 inputs give RVO2's float32 results bit for bit. The neighbour lists are RVO2's (the
``max_neighbors`` nearest strictly within ``neighbor_dist``, nearest first; equal distances keep the
lower index; obstacle edges in the tree's order, nearest first). ``sgnav.sim.orca.orca_velocities`` is
the public entry point; ``sgnav.sim.obstacles`` processes the polygons.

Numba types float32 arithmetic as float32 only when every operand is float32, so the constants
below are numpy float32 scalars: a bare Python float would silently promote the arithmetic to
float64 and break RVO2 parity. No ``fastmath``: it would allow reassociation and fused multiply-adds.
"""

from __future__ import annotations

import numba
import numpy as np

from sgnav.sim.threads import on_threads, threads_for

ZERO = np.float32(0.0)
HALF = np.float32(0.5)
ONE = np.float32(1.0)
INF = np.float32(np.inf)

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
def _linear_program3(ptx, pty, dx, dy, n_lines, n_obst, begin, speed, eps, out, proj, tmp):
    """RVO2's ``linearProgram3``: the velocity that least violates lines [begin, n_lines), the first
    ``n_obst`` (the obstacles') kept as hard constraints."""
    qx, qy, qdx, qdy = proj[0], proj[1], proj[2], proj[3]
    for j in range(n_obst):
        qx[j], qy[j], qdx[j], qdy[j] = ptx[j], pty[j], dx[j], dy[j]
    distance = ZERO
    for i in range(begin, n_lines):
        if _det(dx[i], dy[i], ptx[i] - out[0], pty[i] - out[1]) > distance:
            count = n_obst
            for j in range(n_obst, i):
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
def _obstacle_neighbors(px, py, range_sq, node_edge, node_vertex, node_left, node_right, work, ob_d, ob_v):
    """RVO2's ``queryObstacleTreeRecursive`` with ``insertObstacleNeighbor``: the edges (start vertices in
    ``ob_v``) within ``range_sq`` that face the agent, nearest first, ties in the tree's order; their count.

    The recursion as two passes over the nodes (as ``sgnav.sim.orca`` does it with masks). The first
    computes, for every node, RVO2's side of its edge, squared distance to its line and to the edge, with
    no branch on them, as vectors (``node_edge``: ``ObstacleArrays.node_edge``). The second walks the nodes
    in preorder, where a parent comes before its children: a node is visited when its parent is and it
    lies on the side the parent's edge has the agent on, or the parent's line is in range; its place in the
    recursion's order is its subtree's first place plus the size of its near subtree. The edges found are
    kept without a branch on them and then ranked by (distance, place), the order RVO2's insertion with
    strict comparisons gives. ``work`` [4V + 2]: each node's first place (-1: not visited) and subtree size
    (V + 1 each, the last for a missing child), then each found edge's place and start vertex; ``ob_d``
    [4V]: the found edges' distances, then the three per node."""
    nodes = node_vertex.shape[0]
    if nodes == 0:
        return 0
    found_d, side, line, edge = ob_d[:nodes], ob_d[nodes : 2 * nodes], ob_d[2 * nodes : 3 * nodes], ob_d[3 * nodes :]
    ax_, ay_, bx_, by_, ex_, ey_, len_sq_ = (
        node_edge[0], node_edge[1], node_edge[2], node_edge[3], node_edge[4], node_edge[5], node_edge[6]
    )  # fmt: skip
    for node in range(nodes):
        ax, ay, ex, ey, len_sq = ax_[node], ay_[node], ex_[node], ey_[node], len_sq_[node]
        left_of = (ax - px) * ey - (ay - py) * ex
        r = ((px - ax) * ex + (py - ay) * ey) / len_sq
        qx = px - ax if r < ZERO else (px - bx_[node] if r > ONE else px - (ax + r * ex))
        qy = py - ay if r < ZERO else (py - by_[node] if r > ONE else py - (ay + r * ey))
        side[node] = left_of
        line[node] = left_of * left_of / len_sq
        edge[node] = qx * qx + qy * qy
    stride = nodes + 1  # one more entry each for a missing child, so that no branch depends on the agent's side
    places, starts = work[2 * stride : 2 * stride + nodes], work[2 * stride + nodes :]
    for node in range(nodes):
        work[node] = -1
    work[0], work[stride] = 0, nodes
    count = 0
    for node in range(nodes):
        first = work[node]
        left, right, total = node_left[node], node_right[node], work[stride + node]
        size_left = (right - left if right >= 0 else total - 1) if left >= 0 else 0
        left_of = side[node]
        on_left = left_of >= ZERO
        near = left if on_left else right
        far = right if on_left else left
        size_near = size_left if on_left else total - 1 - size_left
        in_range = not line[node] >= range_sq
        # An unvisited node's children are not visited either (-1).
        near_at = near if near >= 0 else nodes
        far_at = far if far >= 0 else nodes
        work[near_at], work[stride + near_at] = first, size_near
        work[far_at] = first + size_near + 1 if (in_range and first >= 0) else -1
        work[stride + far_at] = total - 1 - size_near
        dist_sq = edge[node]
        found_d[count], places[count], starts[count] = dist_sq, first + size_near, node_vertex[node]
        count += (first >= 0) & in_range & (left_of < ZERO) & (dist_sq < range_sq)
    # Places are distinct, so every rank is.
    for a in range(count):
        da, pa = found_d[a], places[a]
        rank = 0
        for b in range(count):
            db = found_d[b]
            rank += (db < da) | ((db == da) & (places[b] < pa))
        ob_v[rank] = starts[a]
    return count


@numba.njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def _vertex_legs(rx, ry, dist_sq, r, radius_sq):
    """RVO2's left and right leg directions (x, y, x, y) of the velocity obstacle of a vertex at (rx, ry)."""
    leg = np.sqrt(dist_sq - radius_sq)
    inv = ONE / dist_sq
    return (rx * leg - ry * r) * inv, (rx * r + ry * leg) * inv, (rx * leg + ry * r) * inv, (-rx * r + ry * leg) * inv


@numba.njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def _obstacle_lines(px, py, vx, vy, r, inv_tho, eps, obst, ob_v, count, ptx, pty, ldx, ldy):
    """RVO2's obstacle ORCA lines for the ``count`` edges of ``ob_v``, written from line 0; how many."""
    point, direction, convex, prev, nxt = obst[0], obst[1], obst[2], obst[4], obst[3]
    n = 0
    for q in range(count):
        v1 = ob_v[q]
        v2 = nxt[v1]
        r1x, r1y = point[v1, 0] - px, point[v1, 1] - py
        r2x, r2y = point[v2, 0] - px, point[v2, 1] - py
        covered = False
        for j in range(n):
            if (
                _det(inv_tho * r1x - ptx[j], inv_tho * r1y - pty[j], ldx[j], ldy[j]) - inv_tho * r >= -eps
                and _det(inv_tho * r2x - ptx[j], inv_tho * r2y - pty[j], ldx[j], ldy[j]) - inv_tho * r >= -eps
            ):
                covered = True
                break
        if covered:
            continue
        dist_sq1 = r1x * r1x + r1y * r1y
        dist_sq2 = r2x * r2x + r2y * r2y
        radius_sq = r * r
        ovx, ovy = point[v2, 0] - point[v1, 0], point[v2, 1] - point[v1, 1]
        s = (-r1x * ovx + -r1y * ovy) / (ovx * ovx + ovy * ovy)
        lx, ly = -r1x - s * ovx, -r1y - s * ovy
        dist_sq_line = lx * lx + ly * ly
        if s < ZERO and dist_sq1 <= radius_sq:
            # Colliding with the edge's first vertex (ignored where it is not convex).
            if convex[v1]:
                inv = ONE / np.sqrt(r1y * r1y + r1x * r1x)
                ptx[n], pty[n], ldx[n], ldy[n] = ZERO, ZERO, -r1y * inv, r1x * inv
                n += 1
            continue
        if s > ONE and dist_sq2 <= radius_sq:
            # Colliding with its second vertex (left to the next edge unless convex and facing).
            if convex[v2] and _det(r2x, r2y, direction[v2, 0], direction[v2, 1]) >= ZERO:
                inv = ONE / np.sqrt(r2y * r2y + r2x * r2x)
                ptx[n], pty[n], ldx[n], ldy[n] = ZERO, ZERO, -r2y * inv, r2x * inv
                n += 1
            continue
        if s >= ZERO and s <= ONE and dist_sq_line <= radius_sq:
            ptx[n], pty[n], ldx[n], ldy[n] = ZERO, ZERO, -direction[v1, 0], -direction[v1, 1]
            n += 1
            continue
        # No collision: the legs (both from one vertex when the edge is seen obliquely).
        if s < ZERO and dist_sq_line <= radius_sq:
            if not convex[v1]:
                continue
            v2 = v1
            left_x, left_y, right_x, right_y = _vertex_legs(r1x, r1y, dist_sq1, r, radius_sq)
        elif s > ONE and dist_sq_line <= radius_sq:
            if not convex[v2]:
                continue
            v1 = v2
            left_x, left_y, right_x, right_y = _vertex_legs(r2x, r2y, dist_sq2, r, radius_sq)
        else:
            left_x, left_y = -direction[v1, 0], -direction[v1, 1]
            if convex[v1]:
                left_x, left_y, _, _ = _vertex_legs(r1x, r1y, dist_sq1, r, radius_sq)
            right_x, right_y = direction[v1, 0], direction[v1, 1]
            if convex[v2]:
                _, _, right_x, right_y = _vertex_legs(r2x, r2y, dist_sq2, r, radius_sq)
        # A leg never points into the neighbouring edge at a convex vertex: that edge's cut-off instead,
        # and no constraint if the velocity projects on such a "foreign" leg.
        left_nb = prev[v1]
        left_foreign = right_foreign = False
        if convex[v1] and _det(left_x, left_y, -direction[left_nb, 0], -direction[left_nb, 1]) >= ZERO:
            left_x, left_y = -direction[left_nb, 0], -direction[left_nb, 1]
            left_foreign = True
        if convex[v2] and _det(right_x, right_y, direction[v2, 0], direction[v2, 1]) <= ZERO:
            right_x, right_y = direction[v2, 0], direction[v2, 1]
            right_foreign = True
        lcx, lcy = inv_tho * (point[v1, 0] - px), inv_tho * (point[v1, 1] - py)
        rcx, rcy = inv_tho * (point[v2, 0] - px), inv_tho * (point[v2, 1] - py)
        cvx, cvy = rcx - lcx, rcy - lcy
        one_vertex = v1 == v2
        t = HALF if one_vertex else ((vx - lcx) * cvx + (vy - lcy) * cvy) / (cvx * cvx + cvy * cvy)
        t_left = (vx - lcx) * left_x + (vy - lcy) * left_y
        t_right = (vx - rcx) * right_x + (vy - rcy) * right_y
        scale = r * inv_tho
        on_left = (t < ZERO and t_left < ZERO) or (one_vertex and t_left < ZERO and t_right < ZERO)
        if on_left or (t > ONE and t_right < ZERO):
            # Project on the left or the right cut-off circle.
            cx, cy = (lcx, lcy) if on_left else (rcx, rcy)
            wx, wy = vx - cx, vy - cy
            inv = ONE / np.sqrt(wx * wx + wy * wy)
            ux, uy = wx * inv, wy * inv
            ptx[n], pty[n], ldx[n], ldy[n] = cx + scale * ux, cy + scale * uy, uy, -ux
            n += 1
            continue
        dist_sq_cutoff = INF
        if not (t < ZERO or t > ONE or one_vertex):
            qx, qy = vx - (lcx + t * cvx), vy - (lcy + t * cvy)
            dist_sq_cutoff = qx * qx + qy * qy
        dist_sq_left = INF
        if not t_left < ZERO:
            qx, qy = vx - (lcx + t_left * left_x), vy - (lcy + t_left * left_y)
            dist_sq_left = qx * qx + qy * qy
        dist_sq_right = INF
        if not t_right < ZERO:
            qx, qy = vx - (rcx + t_right * right_x), vy - (rcy + t_right * right_y)
            dist_sq_right = qx * qx + qy * qy
        if dist_sq_cutoff <= dist_sq_left and dist_sq_cutoff <= dist_sq_right:
            dir_x, dir_y = -direction[v1, 0], -direction[v1, 1]
            ptx[n], pty[n] = lcx + scale * -dir_y, lcy + scale * dir_x
        elif dist_sq_left <= dist_sq_right:
            if left_foreign:
                continue
            dir_x, dir_y = left_x, left_y
            ptx[n], pty[n] = lcx + scale * -dir_y, lcy + scale * dir_x
        else:
            if right_foreign:
                continue
            dir_x, dir_y = -right_x, -right_y
            ptx[n], pty[n] = rcx + scale * -dir_y, rcy + scale * dir_x
        ldx[n], ldy[n] = dir_x, dir_y
        n += 1
    return n


@numba.njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def agent_velocity(
    pos, vel, radius, pref, speed, nd_sq, inv_th, inv_dt, sees, use_sees, k, eps, s, i, n, out, nb_idx, nb_dsq, lines,
    proj, cand_d, cand_j, obst, inv_tho, obst_range_sq, ob_d, ob_v, query,
):  # fmt: skip
    """New velocity of agent i of the n agents of scene s, written to ``out`` [2]; the other arrays are scratch.

    ``obst`` is ``sgnav.sim.obstacles.ObstacleArrays.kernel_fields()``; ``inv_tho`` and ``obst_range_sq``
    [M, N] are each agent's 1 / time_horizon_obst and (time_horizon_obst * speed + radius)^2, read only
    when there are obstacles."""
    px, py = pos[s, i, 0], pos[s, i, 1]
    vx, vy, r = vel[s, i, 0], vel[s, i, 1], radius[s, i]
    ptx, pty, ldx, ldy = lines[0], lines[1], lines[2], lines[3]
    n_obst = 0
    if obst[5].shape[0] > 0:
        found = _obstacle_neighbors(px, py, obst_range_sq[s, i], obst[8], obst[5], obst[6], obst[7], query, ob_d, ob_v)
        n_obst = _obstacle_lines(px, py, vx, vy, r, inv_tho[s, i], eps, obst, ob_v, found, ptx, pty, ldx, ldy)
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

    ith = inv_th[s, i]
    for a in range(count):
        j = nb_idx[a]
        q = n_obst + a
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
    n_lines = n_obst + count
    fail = _linear_program2(ptx, pty, ldx, ldy, n_lines, sp, pref[s, i, 0], pref[s, i, 1], False, eps, out)
    if fail < n_lines:
        _linear_program3(ptx, pty, ldx, ldy, n_lines, n_obst, fail, sp, eps, out, proj, out[2:])


def scratch(chunks: int, agents: int, k: int, dtype: np.dtype, vertices: int = 0) -> tuple[np.ndarray, ...]:
    """Working arrays of ``agent_velocity`` for ``chunks`` threads, for scenes of ``agents`` agents, up to k
    neighbours each and ``vertices`` obstacle vertices.

    (nb_idx [C, K], nb_dsq [C, K], lines [C, 4, V + K], proj [C, 4, V + K], out [C, 4], candidate
    distances [C, A], candidate indices [C, A]), each row padded by ``PAD``: the kernels run without
    numba's reference counting (``_nrt=False``, which would otherwise cost more than the arithmetic of a
    small crowd), so they cannot allocate and take these from the caller.
    """
    width = max(k, 1) + PAD
    return (
        np.empty((chunks, width), np.int64),
        np.empty((chunks, width), dtype),
        np.empty((chunks, 4, width + vertices), dtype),
        np.empty((chunks, 4, width + vertices), dtype),
        np.empty((chunks, 4 + PAD), dtype),
        np.empty((chunks, agents + PAD), dtype),
        np.empty((chunks, agents + PAD), np.int64),
    )


def obstacle_scratch(chunks: int, vertices: int, dtype: np.dtype) -> tuple[np.ndarray, ...]:
    """Working arrays of the obstacle search: (distances [C, 4V], edges [C, V], the query's nodes and found
    edges [C, 4V + 2])."""
    return (
        np.empty((chunks, 4 * vertices + PAD), dtype),
        np.empty((chunks, vertices + PAD), np.int64),
        np.empty((chunks, 4 * vertices + 2 + PAD), np.int64),
    )


def no_obstacles(dtype: np.dtype) -> tuple[np.ndarray, ...]:
    """The obstacle arrays of a scene without obstacles (V = 0), in ``agent_velocity``'s order."""
    ints = np.empty(0, np.int64)
    points = (np.empty((0, 2), dtype), np.empty((0, 2), dtype))
    return (*points, np.empty(0, np.bool_), ints, ints, ints, ints, ints, np.empty((7, 0), dtype))


@numba.njit(cache=True, error_model="numpy", _nrt=False)
def _scenes(
    pos, vel, radius, pref, speed, nd_sq, inv_th, inv_dt, sees, use_sees, k, eps, obst, inv_tho, obst_range_sq, lo,
    hi, new_vel, work, c,
):  # fmt: skip
    """ORCA velocities of every agent of scenes [lo, hi) into ``new_vel``, with the working arrays ``work[:][c]``."""
    nb_idx, nb_dsq, lines, proj, out = work[0][c], work[1][c], work[2][c], work[3][c], work[4][c]
    cand_d, cand_j, ob_d, ob_v, query = work[5][c], work[6][c], work[7][c], work[8][c], work[9][c]
    n = pos.shape[1]
    for s in range(lo, hi):
        for i in range(n):
            agent_velocity(
                pos, vel, radius, pref, speed, nd_sq, inv_th, inv_dt, sees, use_sees, k, eps, s, i, n, out, nb_idx,
                nb_dsq, lines, proj, cand_d, cand_j, obst, inv_tho, obst_range_sq, ob_d, ob_v, query,
            )  # fmt: skip
            new_vel[s, i, 0] = out[0]
            new_vel[s, i, 1] = out[1]


@numba.njit(cache=True, error_model="numpy", _nrt=False, parallel=True)
def _scenes_parallel(
    pos, vel, radius, pref, speed, nd_sq, inv_th, inv_dt, sees, use_sees, k, eps, obst, inv_tho, obst_range_sq,
    new_vel, work,
):  # fmt: skip
    m, chunks = pos.shape[0], work[0].shape[0]
    for c in numba.prange(chunks):
        lo, hi = c * m // chunks, (c + 1) * m // chunks
        _scenes(
            pos, vel, radius, pref, speed, nd_sq, inv_th, inv_dt, sees, use_sees, k, eps, obst, inv_tho,
            obst_range_sq, lo, hi, new_vel, work, c,
        )  # fmt: skip


def worker_threads(threads: int, agents: int) -> int:
    """How many threads a call over ``agents`` agents uses: at most ``threads``, and a launch only pays
    off with ``MIN_AGENTS_PER_THREAD`` agents per thread."""
    return threads_for(agents, MIN_AGENTS_PER_THREAD, threads)


def run_parallel(kernel, *args) -> None:
    """Call a ``parallel=True`` kernel on as many numba threads as its working arrays have chunks."""
    on_threads(args[-1][0].shape[0], kernel, *args)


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
    obstacles: tuple[np.ndarray, ...] | None = None,
    time_horizon_obst: np.ndarray | None = None,
) -> np.ndarray:
    """ORCA velocities [M, N, 2] (m/s) of M scenes of N agents; every array C-contiguous, one float dtype.

    Shapes: pos, vel, pref [M, N, 2] (m, m/s); radius, speed, neighbor_dist, time_horizon [M, N]
    (m, m/s, m, s); sees [M, N, N] bool or None. ``threads`` caps the worker threads. ``obstacles``:
    ``sgnav.sim.obstacles.ObstacleArrays.kernel_fields()`` in the agents' dtype, shared by every scene,
    with ``time_horizon_obst`` [M, N] (s).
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
    if obstacles is None:
        obstacles, inv_tho, obst_range_sq = no_obstacles(pos.dtype), inv_th, nd_sq
    else:
        inv_tho = dtype(1.0) / time_horizon_obst
        obst_range = time_horizon_obst * speed + radius
        obst_range_sq = obst_range * obst_range
    vertices = obstacles[0].shape[0]
    new_vel = np.empty_like(pos)
    chunks = worker_threads(threads, m * n)
    work = (*scratch(chunks, n, k, pos.dtype, vertices), *obstacle_scratch(chunks, vertices, pos.dtype))
    args = (pos, vel, radius, pref, speed, nd_sq, inv_th, inv_dt, mask, use_sees, k, eps, obstacles, inv_tho)
    if chunks == 1:
        _scenes(*args, obst_range_sq, 0, m, new_vel, work, 0)
    else:
        run_parallel(_scenes_parallel, *args, obst_range_sq, new_vel, work)
    return new_vel
