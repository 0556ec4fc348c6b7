"""Batched ORCA (optimal reciprocal collision avoidance) with RVO2's exact semantics.

``orca_velocities`` is RVO2 2.0's ``RVO::Agent::computeNeighbors`` and ``computeNewVelocity``
(the library behind Python-RVO2 and pyrvo) for agents without static obstacles: the same
half-planes (including the already-overlapping case that uses the simulator time step), the same
neighbour selection (the ``max_neighbors`` nearest agents strictly within ``neighbor_dist``, nearest
first), the same incremental linear program (``linearProgram1/2``) and the same fallback when the
half-planes have no common point (``linearProgram3``), with per-agent radius, speed limit, neighbour
distance and time horizon. Two implementations:

- ``backend="numba"`` (the default for CPU tensors): ``sgnav.sim.orca_kernel``, RVO2's scalar
  algorithm compiled, one agent at a time, scenes in parallel;
- ``backend="torch"`` (the default elsewhere, e.g. CUDA): this module's tensor version, every agent of
  every scene at once; the only Python loops run over the (at most ``max_neighbors``) constraint lines,
  as RVO2's incremental algorithm requires.

Precision: in float32 both follow RVO2's own operation order (RVO2 computes in float32 too) with
correctly rounded square roots, and the results are bit-identical to pyrvo's (0 m/s difference on
every agent of the parity tests, so 100-step trajectories coincide too). In float64 the results differ
from RVO2's float32 by rounding only in ordinary scenes (within 1e-5 m/s in the tests), but in dense,
infeasible scenes a float32 comparison in RVO2 can fall on the other side of a branch, and then the two
can differ by as much as the speed limits allow; use float32 where RVO2 parity matters.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import torch
from torch import Tensor
from torch.profiler import record_function

from sgnav.sim.obstacles import ObstacleArrays, ObstacleSet, Polygon


@dataclass(frozen=True)
class OrcaConfig:
    """ORCA parameters of the humans (CrowdNav hard-codes these; lengths m, times s)."""

    neighbor_dist: float = 10.0
    max_neighbors: int = 10
    time_horizon: float = 5.0
    radius_margin: float = 0.01
    time_horizon_obst: float = 5.0


RVO_EPSILON = 1e-5
"""RVO2's threshold below which two constraint lines count as parallel."""

_NUMPY = {torch.float16: np.float16, torch.float32: np.float32, torch.float64: np.float64}
"""The numpy precision in which the obstacles are processed for agents of each torch dtype."""


def _sqrt(x: Tensor) -> Tensor:
    # torch's vectorised float32 sqrt is off by one ulp in ~1% of cases; RVO2's std::sqrt is exact.
    # A float64 sqrt rounded to float32 is the correctly rounded float32 result.
    return torch.sqrt(x.double()).to(x.dtype) if x.dtype == torch.float32 else torch.sqrt(x)


def _det(ax: Tensor, ay: Tensor, bx: Tensor, by: Tensor) -> Tensor:
    return ax * by - ay * bx


def _check_inputs(
    pos: Tensor, vel: Tensor, radius: Tensor, pref_vel: Tensor, max_speed: Tensor, sees: Tensor | None
) -> None:
    if pos.ndim < 2 or pos.shape[-1] != 2:
        raise ValueError(f"orca_velocities: pos must have shape [..., N, 2], got {tuple(pos.shape)}")
    if not pos.is_floating_point():
        raise ValueError(f"orca_velocities: pos must be a floating-point tensor, got {pos.dtype}")
    for name, t in (("vel", vel), ("pref_vel", pref_vel)):
        if t.shape != pos.shape:
            raise ValueError(
                f"orca_velocities: {name} must have the shape of pos {tuple(pos.shape)}, got {tuple(t.shape)}"
            )
    for name, t in (("radius", radius), ("max_speed", max_speed)):
        if t.shape != pos.shape[:-1]:
            raise ValueError(
                f"orca_velocities: {name} must have shape {tuple(pos.shape[:-1])} ([..., N]), got {tuple(t.shape)}"
            )
    if sees is not None:
        expected = (*pos.shape[:-1], pos.shape[-2])
        if sees.shape != expected:
            raise ValueError(f"orca_velocities: sees must have shape {expected} ([..., N, N]), got {tuple(sees.shape)}")
        if sees.dtype != torch.bool:
            raise ValueError(f"orca_velocities: sees must be a bool tensor, got {sees.dtype}")
    for name, t in (("vel", vel), ("radius", radius), ("pref_vel", pref_vel), ("max_speed", max_speed)):
        if t.dtype != pos.dtype or t.device != pos.device:
            raise ValueError(f"orca_velocities: {name} is {t.dtype} on {t.device}, pos is {pos.dtype} on {pos.device}")


def _neighbors(pos: Tensor, sees: Tensor | None, neighbor_dist: Tensor, k: int) -> tuple[Tensor, Tensor]:
    """Indices [M, N, k] of each agent's k nearest visible neighbours (``neighbor_dist`` [M, N]) and their mask."""
    n = pos.shape[-2]
    diff = pos.unsqueeze(-3) - pos.unsqueeze(-2)
    dist_sq = diff[..., 0] * diff[..., 0] + diff[..., 1] * diff[..., 1]
    candidate = dist_sq < (neighbor_dist * neighbor_dist).unsqueeze(-1)
    candidate &= ~torch.eye(n, dtype=torch.bool, device=pos.device)
    if sees is not None:
        candidate &= sees
    key = torch.where(candidate, dist_sq, torch.full_like(dist_sq, torch.inf))
    sorted_key, idx = torch.sort(key, dim=-1, stable=True)
    return idx[..., :k], torch.isfinite(sorted_key[..., :k])


def _orca_lines(
    pos: Tensor, vel: Tensor, radius: Tensor, idx: Tensor, inv_time_horizon: Tensor, inv_time_step: Tensor
) -> tuple[Tensor, Tensor, Tensor, Tensor]:
    """ORCA half-planes (point, direction) of every agent against its neighbours, shapes [M, N, k]."""
    m, n, k = idx.shape
    # One gather of (x, y, vx, vy, r) for every neighbour slot, channel-first so each is contiguous.
    feats = torch.stack((pos[..., 0], pos[..., 1], vel[..., 0], vel[..., 1], radius))
    other = torch.gather(feats, 2, idx.reshape(1, m, n * k).expand(5, m, n * k)).reshape(5, m, n, k)
    px, py, vx, vy, r = feats.unsqueeze(-1)
    rel_px, rel_py = other[0] - px, other[1] - py
    rel_vx, rel_vy = vx - other[2], vy - other[3]
    dist_sq = rel_px * rel_px + rel_py * rel_py
    comb_r = r + other[4]
    comb_r_sq = comb_r * comb_r

    # Apart: w runs from the cut-off centre (relative position / time horizon) to the relative velocity.
    wx = rel_vx - inv_time_horizon * rel_px
    wy = rel_vy - inv_time_horizon * rel_py
    w_len_sq = wx * wx + wy * wy
    dot1 = wx * rel_px + wy * rel_py
    on_cutoff = (dot1 < 0) & (dot1 * dot1 > comb_r_sq * w_len_sq)
    w_len = _sqrt(w_len_sq)
    inv_w_len = 1.0 / w_len
    unit_wx, unit_wy = wx * inv_w_len, wy * inv_w_len
    cut_scale = comb_r * inv_time_horizon - w_len

    leg = _sqrt(torch.clamp(dist_sq - comb_r_sq, min=0))
    inv_dist_sq = 1.0 / dist_sq
    left = _det(rel_px, rel_py, wx, wy) > 0
    left_dx = (rel_px * leg - rel_py * comb_r) * inv_dist_sq
    left_dy = (rel_px * comb_r + rel_py * leg) * inv_dist_sq
    right_dx = -((rel_px * leg + rel_py * comb_r) * inv_dist_sq)
    right_dy = -((-rel_px * comb_r + rel_py * leg) * inv_dist_sq)
    leg_dx = torch.where(left, left_dx, right_dx)
    leg_dy = torch.where(left, left_dy, right_dy)
    dot2 = rel_vx * leg_dx + rel_vy * leg_dy

    dx = torch.where(on_cutoff, unit_wy, leg_dx)
    dy = torch.where(on_cutoff, -unit_wx, leg_dy)
    ux = torch.where(on_cutoff, cut_scale * unit_wx, dot2 * leg_dx - rel_vx)
    uy = torch.where(on_cutoff, cut_scale * unit_wy, dot2 * leg_dy - rel_vy)

    overlap = dist_sq <= comb_r_sq
    if bool(overlap.any()):
        # Already overlapping: project on the cut-off circle of one time step instead.
        cwx = rel_vx - inv_time_step * rel_px
        cwy = rel_vy - inv_time_step * rel_py
        cw_len = _sqrt(cwx * cwx + cwy * cwy)
        inv_cw_len = 1.0 / cw_len
        cunit_wx, cunit_wy = cwx * inv_cw_len, cwy * inv_cw_len
        col_scale = comb_r * inv_time_step - cw_len
        dx = torch.where(overlap, cunit_wy, dx)
        dy = torch.where(overlap, -cunit_wx, dy)
        ux = torch.where(overlap, col_scale * cunit_wx, ux)
        uy = torch.where(overlap, col_scale * cunit_wy, uy)
    return vx + 0.5 * ux, vy + 0.5 * uy, dx, dy


def _linear_program2(
    ptx: Tensor,
    pty: Tensor,
    dx: Tensor,
    dy: Tensor,
    valid: Tensor,
    speed: Tensor,
    opt: Tensor,
    direction_opt: bool,
) -> tuple[Tensor, Tensor]:
    """RVO2's ``linearProgram2`` over lines [L, M] (line-major, so each line is contiguous).

    Returns the result [M, 2] and the index of the line that failed [M] (L if none).
    """
    n_lines, m = ptx.shape
    optx, opty = opt[:, 0], opt[:, 1]
    if direction_opt:
        rx, ry = optx * speed, opty * speed
    else:
        norm_sq = optx * optx + opty * opty
        inv_norm = 1.0 / _sqrt(norm_sq)
        outside = norm_sq > speed * speed
        rx = torch.where(outside, optx * inv_norm * speed, optx)
        ry = torch.where(outside, opty * inv_norm * speed, opty)
    fail = torch.full((m,), n_lines, dtype=torch.long, device=ptx.device)
    for i in range(n_lines):
        violated = valid[i] & (fail == n_lines) & (_det(dx[i], dy[i], ptx[i] - rx, pty[i] - ry) > 0)
        # Only the rows whose current result violates line i need linearProgram1: solve those alone.
        rows = torch.nonzero(violated).squeeze(-1)
        if rows.numel() == 0:
            continue
        sub = (t[: i + 1].index_select(1, rows) for t in (ptx, pty, dx, dy, valid))
        ok, nx, ny = _linear_program1(*sub, speed[rows], optx[rows], opty[rows], direction_opt)
        fail = fail.index_copy(0, rows, torch.where(ok, fail[rows], i))
        rx = rx.index_copy(0, rows, torch.where(ok, nx, rx[rows]))
        ry = ry.index_copy(0, rows, torch.where(ok, ny, ry[rows]))
    return torch.stack((rx, ry), dim=-1), fail


def _linear_program1(
    ptx: Tensor,
    pty: Tensor,
    dx: Tensor,
    dy: Tensor,
    valid: Tensor,
    speed: Tensor,
    optx: Tensor,
    opty: Tensor,
    direction_opt: bool,
) -> tuple[Tensor, Tensor, Tensor]:
    """RVO2's ``linearProgram1`` for the last of lines [i + 1, M], bounded by the others and the speed circle."""
    i = ptx.shape[0] - 1
    px, py, ddx, ddy = ptx[i], pty[i], dx[i], dy[i]
    dot = px * ddx + py * ddy
    disc = dot * dot + speed * speed - (px * px + py * py)
    ok = disc >= 0
    sqrt_disc = _sqrt(torch.clamp(disc, min=0))
    t_left = -dot - sqrt_disc
    t_right = -dot + sqrt_disc
    if i > 0:
        # Earlier lines only shrink [t_left, t_right], so checking emptiness once at the end
        # gives the same verdict as RVO2's check after every line.
        prev = valid[:i]
        denom = _det(ddx, ddy, dx[:i], dy[:i])
        numer = _det(dx[:i], dy[:i], px - ptx[:i], py - pty[:i])
        parallel = torch.abs(denom) <= RVO_EPSILON
        ok &= ~(prev & parallel & (numer < 0)).any(0)
        t = numer / torch.where(parallel, torch.ones_like(denom), denom)
        bounds = prev & ~parallel
        inf = torch.full_like(t, torch.inf)
        t_right = torch.minimum(t_right, torch.where(bounds & (denom >= 0), t, inf).amin(0))
        t_left = torch.maximum(t_left, torch.where(bounds & (denom < 0), t, -inf).amax(0))
        ok &= t_left <= t_right
    if direction_opt:
        t = torch.where(optx * ddx + opty * ddy > 0, t_right, t_left)
    else:
        t = ddx * (optx - px) + ddy * (opty - py)
        t = torch.where(t < t_left, t_left, torch.where(t > t_right, t_right, t))
    return ok, px + t * ddx, py + t * ddy


def _linear_program3(
    ptx: Tensor,
    pty: Tensor,
    dx: Tensor,
    dy: Tensor,
    valid: Tensor,
    begin: Tensor,
    speed: Tensor,
    result: Tensor,
    n_obst: int = 0,
) -> Tensor:
    """RVO2's ``linearProgram3`` over lines [L, M]: the velocity that least violates the lines from ``begin``
    on, the first ``n_obst`` line slots (the obstacles') kept as hard constraints."""
    n_lines = ptx.shape[0]
    rx, ry = result[:, 0], result[:, 1]
    distance = torch.zeros_like(rx)
    for i in range(n_lines):
        active = valid[i] & (begin <= i) & (_det(dx[i], dy[i], ptx[i] - rx, pty[i] - ry) > distance)
        rows = torch.nonzero(active).squeeze(-1)
        if rows.numel() == 0:
            continue
        pix, piy, dix, diy = (t[i].index_select(0, rows) for t in (ptx, pty, dx, dy))
        hard = tuple(t[:n_obst].index_select(1, rows) for t in (ptx, pty, dx, dy, valid))
        pjx, pjy, djx, djy, vj = (t[n_obst:i].index_select(1, rows) for t in (ptx, pty, dx, dy, valid))
        det_ij = _det(dix, diy, djx, djy)
        parallel = torch.abs(det_ij) <= RVO_EPSILON
        same_dir = (dix * djx + diy * djy) > 0
        s = _det(djx, djy, pix - pjx, piy - pjy) / torch.where(parallel, torch.ones_like(det_ij), det_ij)
        proj_px = torch.where(parallel, 0.5 * (pix + pjx), pix + s * dix)
        proj_py = torch.where(parallel, 0.5 * (piy + pjy), piy + s * diy)
        ex, ey = djx - dix, djy - diy
        inv_len = 1.0 / _sqrt(ex * ex + ey * ey)
        opt = torch.stack((-diy, dix), dim=-1)
        lines = (
            torch.cat((hard[0], proj_px)),
            torch.cat((hard[1], proj_py)),
            torch.cat((hard[2], ex * inv_len)),
            torch.cat((hard[3], ey * inv_len)),
            torch.cat((hard[4], vj & ~(parallel & same_dir))),
        )
        new, fail = _linear_program2(*lines, speed[rows], opt, True)
        # A failure here is floating-point noise (RVO2's comment): the previous result is kept.
        keep = fail >= lines[0].shape[0]
        nrx = torch.where(keep, new[:, 0], rx[rows])
        nry = torch.where(keep, new[:, 1], ry[rows])
        rx, ry = rx.index_copy(0, rows, nrx), ry.index_copy(0, rows, nry)
        distance = distance.index_copy(0, rows, _det(dix, diy, pix - nrx, piy - nry))
    return torch.stack((rx, ry), dim=-1)


MAX_TREE_DEPTH = 32
"""The deepest obstacle tree the torch backend orders edges in (its traversal keys are base-3 numbers
that float64 holds exactly up to 3^33)."""


@dataclass(frozen=True)
class _TorchObstacles:
    """``ObstacleArrays`` as tensors, with what the batched tree traversal needs per node.

    in_left / in_right [V, V] float64: row A, column D is 1 when node D lies in node A's left / right
    subtree; weight [V] float64: 3^(MAX_TREE_DEPTH - depth), a node's digit in its traversal key.
    """

    point: Tensor
    direction: Tensor
    convex: Tensor
    next: Tensor
    prev: Tensor
    node_vertex: Tensor
    in_left: Tensor
    in_right: Tensor
    weight: Tensor

    @staticmethod
    def build(o: ObstacleArrays, dtype: torch.dtype, device: torch.device) -> _TorchObstacles:
        depth = int(o.node_depth.max())
        if depth > MAX_TREE_DEPTH:
            raise ValueError(
                f"orca_velocities: the obstacle tree is {depth} levels deep; the torch backend orders edges in "
                f"trees of up to {MAX_TREE_DEPTH}; use backend='numba'"
            )
        v = o.num_vertices
        in_left, in_right = np.zeros((v, v)), np.zeros((v, v))
        parent = np.full(v, -1)
        for node in range(v):
            for child in (o.node_left[node], o.node_right[node]):
                if child >= 0:
                    parent[child] = node
        for node in range(v):
            child, up = node, parent[node]
            while up >= 0:
                (in_left if o.node_left[up] == child else in_right)[up, node] = 1.0
                child, up = up, parent[up]
        weight = 3.0 ** (MAX_TREE_DEPTH - o.node_depth.astype(np.float64))

        def t(a, dt=None):
            return torch.as_tensor(a, device=device, dtype=dt)

        return _TorchObstacles(
            point=t(o.point, dtype),
            direction=t(o.direction, dtype),
            convex=t(o.convex),
            next=t(o.next),
            prev=t(o.prev),
            node_vertex=t(o.node_vertex),
            in_left=t(in_left, torch.float64),
            in_right=t(in_right, torch.float64),
            weight=t(weight, torch.float64),
        )


def _obstacle_neighbors(p: Tensor, range_sq: Tensor, geo: _TorchObstacles) -> tuple[Tensor, Tensor]:
    """RVO2's obstacle-tree query for agents at p [A, 2] (m) within ``range_sq`` [A] (m^2): the start vertices
    [A, C] of the edges each agent takes into account, nearest first, ties in the tree's order, and a mask.

    The tree's recursion becomes two masks per node: visited (every ancestor either recursed into this
    side first or had it in range) and a traversal key (base 3: near subtree, node, far subtree per level).
    """
    v1 = geo.node_vertex
    a, b = geo.point[v1], geo.point[geo.next[v1]]
    ax, ay, bx, by = a[:, 0], a[:, 1], b[:, 0], b[:, 1]
    px, py = p[:, 0:1], p[:, 1:2]
    left_of = (ax - px) * (by - ay) - (ay - py) * (bx - ax)
    ex, ey = bx - ax, by - ay
    len_sq = ex * ex + ey * ey
    near_left = left_of >= 0
    reach = left_of * left_of / len_sq < range_sq.unsqueeze(-1)
    cut = ~reach
    blocked = (~near_left & cut).double() @ geo.in_left + (near_left & cut).double() @ geo.in_right
    r = ((px - ax) * ex + (py - ay) * ey) / len_sq
    qx = torch.where(r < 0, px - ax, torch.where(r > 1, px - bx, px - (ax + r * ex)))
    qy = torch.where(r < 0, py - ay, torch.where(r > 1, py - by, py - (ay + r * ey)))
    dist_sq = qx * qx + qy * qy
    insert = (blocked == 0) & (left_of < 0) & reach & (dist_sq < range_sq.unsqueeze(-1))
    far_left, far_right = (~near_left).double(), near_left.double()
    key = geo.weight + 2 * (far_left @ (geo.in_left * geo.weight.unsqueeze(-1)))
    key = key + 2 * (far_right @ (geo.in_right * geo.weight.unsqueeze(-1)))
    by_tree = torch.argsort(key, dim=-1)
    dist = torch.where(insert, dist_sq, torch.full_like(dist_sq, torch.inf)).gather(1, by_tree)
    dist, by_dist = torch.sort(dist, dim=-1, stable=True)
    count = int(insert.sum(-1).max()) if insert.numel() else 0
    nodes = by_tree.gather(1, by_dist)[:, :count]
    return v1[nodes], torch.isfinite(dist[:, :count])


def _past_lines(rx: Tensor, ry: Tensor, r: Tensor, inv_tho: Tensor, lines: list[Tensor]) -> Tensor:
    """Whether a vertex at (rx, ry) [A] (relative, m) has its cut-off disc past each of ``lines`` [A, C]
    (RVO2's "already covered" test of an obstacle edge against the earlier obstacle lines)."""
    ptx, pty, dx, dy = lines
    ith = inv_tho.unsqueeze(-1)
    return _det(ith * rx.unsqueeze(-1) - ptx, ith * ry.unsqueeze(-1) - pty, dx, dy) - (inv_tho * r).unsqueeze(-1) >= (
        -RVO_EPSILON
    )


def _obstacle_lines(
    p: Tensor, vel: Tensor, r: Tensor, inv_tho: Tensor, order: Tensor, valid: Tensor, geo: _TorchObstacles
) -> tuple[Tensor, Tensor, Tensor, Tensor, Tensor]:
    """RVO2's obstacle ORCA lines of agents [A] for their edges ``order`` [A, C]: (point x, y, direction
    x, y) [A, C] and how many lines each agent has [A], packed from slot 0 in RVO2's order."""
    n_agents, count = order.shape
    px, py, vx, vy = p[:, 0], p[:, 1], vel[:, 0], vel[:, 1]
    buf = [p.new_zeros(n_agents, count) for _ in range(4)]
    n_lines = torch.zeros(n_agents, dtype=torch.long, device=p.device)
    slots = torch.arange(count, device=p.device)
    point, direction, convex = geo.point, geo.direction, geo.convex
    rows = torch.arange(n_agents, device=p.device)
    zero, inf = p.new_zeros(()), p.new_full((), torch.inf)
    radius_sq = r * r
    scale = r * inv_tho
    for q in range(count):
        v1 = order[:, q]
        v2 = geo.next[v1]
        r1x, r1y = point[v1, 0] - px, point[v1, 1] - py
        r2x, r2y = point[v2, 0] - px, point[v2, 1] - py
        earlier = slots < n_lines.unsqueeze(-1)

        covered = (earlier & _past_lines(r1x, r1y, r, inv_tho, buf) & _past_lines(r2x, r2y, r, inv_tho, buf)).any(-1)
        dist_sq1, dist_sq2 = r1x * r1x + r1y * r1y, r2x * r2x + r2y * r2y
        ovx, ovy = point[v2, 0] - point[v1, 0], point[v2, 1] - point[v1, 1]
        s = (-r1x * ovx + -r1y * ovy) / (ovx * ovx + ovy * ovy)
        lx, ly = -r1x - s * ovx, -r1y - s * ovy
        dist_sq_line = lx * lx + ly * ly
        cvx1, cvx2 = convex[v1], convex[v2]
        # Colliding with the first vertex, the second, or the edge itself: a line through the origin.
        hit1 = (s < 0) & (dist_sq1 <= radius_sq)
        hit2 = ~hit1 & (s > 1) & (dist_sq2 <= radius_sq)
        hit_edge = ~hit1 & ~hit2 & (s >= 0) & (s <= 1) & (dist_sq_line <= radius_sq)
        inv1 = 1.0 / _sqrt(r1y * r1y + r1x * r1x)
        inv2 = 1.0 / _sqrt(r2y * r2y + r2x * r2x)
        hit_dx = torch.where(hit1, -r1y * inv1, torch.where(hit2, -r2y * inv2, -direction[v1, 0]))
        hit_dy = torch.where(hit1, r1x * inv1, torch.where(hit2, r2x * inv2, -direction[v1, 1]))
        det2 = _det(r2x, r2y, direction[v2, 0], direction[v2, 1])
        hit_emit = (hit1 & cvx1) | (hit2 & cvx2 & (det2 >= 0)) | hit_edge
        hit = hit1 | hit2 | hit_edge
        # Otherwise the legs, both from one vertex when the edge is seen obliquely.
        oblique1 = (s < 0) & (dist_sq_line <= radius_sq)
        oblique2 = ~oblique1 & (s > 1) & (dist_sq_line <= radius_sq)
        leg_emit = ~((oblique1 & ~cvx1) | (oblique2 & ~cvx2))
        leg1 = _sqrt(dist_sq1 - radius_sq)
        leg2 = _sqrt(dist_sq2 - radius_sq)
        id1, id2 = 1.0 / dist_sq1, 1.0 / dist_sq2
        l1x, l1y = (r1x * leg1 - r1y * r) * id1, (r1x * r + r1y * leg1) * id1
        q1x, q1y = (r1x * leg1 + r1y * r) * id1, (-r1x * r + r1y * leg1) * id1
        l2x, l2y = (r2x * leg2 - r2y * r) * id2, (r2x * r + r2y * leg2) * id2
        q2x, q2y = (r2x * leg2 + r2y * r) * id2, (-r2x * r + r2y * leg2) * id2
        usual_lx = torch.where(cvx1, l1x, -direction[v1, 0])
        usual_ly = torch.where(cvx1, l1y, -direction[v1, 1])
        usual_rx = torch.where(cvx2, q2x, direction[v1, 0])
        usual_ry = torch.where(cvx2, q2y, direction[v1, 1])
        left_x = torch.where(oblique1, l1x, torch.where(oblique2, l2x, usual_lx))
        left_y = torch.where(oblique1, l1y, torch.where(oblique2, l2y, usual_ly))
        right_x = torch.where(oblique1, q1x, torch.where(oblique2, q2x, usual_rx))
        right_y = torch.where(oblique1, q1y, torch.where(oblique2, q2y, usual_ry))
        e1 = torch.where(oblique2, v2, v1)
        e2 = torch.where(oblique1, v1, v2)
        left_nb = geo.prev[e1]
        left_foreign = convex[e1] & (_det(left_x, left_y, -direction[left_nb, 0], -direction[left_nb, 1]) >= 0)
        left_x = torch.where(left_foreign, -direction[left_nb, 0], left_x)
        left_y = torch.where(left_foreign, -direction[left_nb, 1], left_y)
        right_foreign = convex[e2] & (_det(right_x, right_y, direction[e2, 0], direction[e2, 1]) <= 0)
        right_x = torch.where(right_foreign, direction[e2, 0], right_x)
        right_y = torch.where(right_foreign, direction[e2, 1], right_y)
        lcx, lcy = inv_tho * (point[e1, 0] - px), inv_tho * (point[e1, 1] - py)
        rcx, rcy = inv_tho * (point[e2, 0] - px), inv_tho * (point[e2, 1] - py)
        cvx, cvy = rcx - lcx, rcy - lcy
        one_vertex = e1 == e2
        t_cut = ((vx - lcx) * cvx + (vy - lcy) * cvy) / (cvx * cvx + cvy * cvy)
        t = torch.where(one_vertex, p.new_full((), 0.5), t_cut)
        t_left = (vx - lcx) * left_x + (vy - lcy) * left_y
        t_right = (vx - rcx) * right_x + (vy - rcy) * right_y
        on_left = ((t < 0) & (t_left < 0)) | (one_vertex & (t_left < 0) & (t_right < 0))
        on_right = ~on_left & (t > 1) & (t_right < 0)
        wx, wy = torch.where(on_left, vx - lcx, vx - rcx), torch.where(on_left, vy - lcy, vy - rcy)
        inv_w = 1.0 / _sqrt(wx * wx + wy * wy)
        ux, uy = wx * inv_w, wy * inv_w
        circle_px = torch.where(on_left, lcx, rcx) + scale * ux
        circle_py = torch.where(on_left, lcy, rcy) + scale * uy
        cqx, cqy = vx - (lcx + t * cvx), vy - (lcy + t * cvy)
        d_cut = torch.where((t < 0) | (t > 1) | one_vertex, inf, cqx * cqx + cqy * cqy)
        lqx, lqy = vx - (lcx + t_left * left_x), vy - (lcy + t_left * left_y)
        d_left = torch.where(t_left < 0, inf, lqx * lqx + lqy * lqy)
        rqx, rqy = vx - (rcx + t_right * right_x), vy - (rcy + t_right * right_y)
        d_right = torch.where(t_right < 0, inf, rqx * rqx + rqy * rqy)
        on_cut = (d_cut <= d_left) & (d_cut <= d_right)
        on_left_leg = ~on_cut & (d_left <= d_right)
        leg_dx = torch.where(on_cut, -direction[e1, 0], torch.where(on_left_leg, left_x, -right_x))
        leg_dy = torch.where(on_cut, -direction[e1, 1], torch.where(on_left_leg, left_y, -right_y))
        base_x = torch.where(on_cut | on_left_leg, lcx, rcx)
        base_y = torch.where(on_cut | on_left_leg, lcy, rcy)
        leg_px, leg_py = base_x + scale * -leg_dy, base_y + scale * leg_dx
        leg_emit &= on_left | on_right | on_cut | (on_left_leg & ~left_foreign) | (~on_left_leg & ~right_foreign)
        circle = on_left | on_right
        new_px = torch.where(hit, zero, torch.where(circle, circle_px, leg_px))
        new_py = torch.where(hit, zero, torch.where(circle, circle_py, leg_py))
        new_dx = torch.where(hit, hit_dx, torch.where(circle, uy, leg_dx))
        new_dy = torch.where(hit, hit_dy, torch.where(circle, -ux, leg_dy))
        emit = valid[:, q] & ~covered & torch.where(hit, hit_emit, leg_emit)
        slot = n_lines.clamp(max=count - 1)
        for b_, new in zip(buf, (new_px, new_py, new_dx, new_dy), strict=True):
            b_[rows, slot] = torch.where(emit, new, b_[rows, slot])
        n_lines = n_lines + emit.long()
    return (*buf, n_lines)


def _per_agent(name: str, value: float | Tensor, pos: Tensor) -> Tensor:
    """``value`` as a tensor [..., N] in the agents' dtype (a float applies to every agent)."""
    shape = pos.shape[:-1]
    if not isinstance(value, Tensor):
        if not math.isfinite(value) or value <= 0:
            raise ValueError(f"orca_velocities: {name} must be finite and > 0 for every agent, got {value!r}")
        return torch.full(shape, float(value), dtype=pos.dtype, device=pos.device)
    if value.shape != shape:
        raise ValueError(
            f"orca_velocities: {name} must be a float or have shape {tuple(shape)} ([..., N]), got {tuple(value.shape)}"
        )
    t = value.to(device=pos.device, dtype=pos.dtype)
    if not bool(torch.isfinite(t).all()) or bool((t <= 0).any()):
        raise ValueError(f"orca_velocities: {name} must be finite and > 0 for every agent")
    return t


def _kernel_velocities(
    pos: Tensor,
    vel: Tensor,
    radius: Tensor,
    pref_vel: Tensor,
    max_speed: Tensor,
    neighbor_dist: Tensor,
    time_horizon: Tensor,
    time_step: float,
    max_neighbors: int,
    sees: Tensor | None,
    obstacles: ObstacleArrays | None,
    time_horizon_obst: Tensor,
) -> Tensor:
    from sgnav.sim.orca_kernel import orca_kernel

    n = pos.shape[-2]
    m = pos.shape[:-2].numel()

    def arr(t: Tensor, *tail: int):
        return t.detach().reshape(m, n, *tail).contiguous().numpy()

    new_vel = orca_kernel(
        arr(pos, 2),
        arr(vel, 2),
        arr(radius),
        arr(pref_vel, 2),
        arr(max_speed),
        arr(neighbor_dist),
        arr(time_horizon),
        time_step,
        max_neighbors,
        None if sees is None else arr(sees, n),
        torch.get_num_threads(),
        None if obstacles is None else obstacles.kernel_fields(),
        arr(time_horizon_obst),
    )
    return torch.from_numpy(new_vel).reshape(pos.shape)


BACKENDS = ("numba", "torch")


def orca_velocities(
    pos: Tensor,
    vel: Tensor,
    radius: Tensor,
    pref_vel: Tensor,
    max_speed: Tensor,
    *,
    time_step: float,
    time_horizon: float | Tensor = 5.0,
    neighbor_dist: float | Tensor = 10.0,
    max_neighbors: int = 10,
    sees: Tensor | None = None,
    obstacles: ObstacleSet | Sequence[Polygon] | None = None,
    time_horizon_obst: float | Tensor = 5.0,
    backend: str | None = None,
) -> Tensor:
    """New ORCA velocities of all agents, equal to RVO2's ``doStep`` velocities.

    Args:
        pos: positions [..., N, 2] (m).
        vel: current velocities [..., N, 2] (m/s).
        radius: ORCA radii [..., N] (m); CrowdNav passes the body radius + 0.01.
        pref_vel: preferred velocities [..., N, 2] (m/s).
        max_speed: speed limits [..., N] (m/s).
        time_step: simulator time step (s), used when two agents already overlap.
        time_horizon: ORCA time horizon (s), one for all agents or one per agent [..., N].
        neighbor_dist: agents at this distance (m) or farther are ignored; a float or [..., N].
        max_neighbors: how many of the nearest agents each agent takes into account.
        sees: optional bool [..., N, N]; ``sees[..., i, j]`` says agent i takes agent j into account.
        obstacles: static polygons shared by every scene, as RVO2's ``addObstacle`` takes them (vertex
            lists (m), counter-clockwise; two vertices are a segment), or an ``ObstacleSet``; processed
            as ``processObstacles`` does (``sgnav.sim.obstacles``).
        time_horizon_obst: ORCA time horizon (s) against obstacles, a float or [..., N].
        backend: "numba" (the compiled CPU kernel, ``sgnav.sim.orca_kernel``; float32/float64), "torch"
            (this module's tensor version, any device and dtype), or None: numba for float32/float64 CPU
            tensors, torch otherwise.

    Returns:
        new velocities [..., N, 2] (m/s), same dtype and device as ``pos``.
    """
    _check_inputs(pos, vel, radius, pref_vel, max_speed, sees)
    if isinstance(max_neighbors, bool) or not isinstance(max_neighbors, int) or max_neighbors < 0:
        raise ValueError(f"orca_velocities: max_neighbors must be a non-negative int, got {max_neighbors!r}")
    if not time_step > 0 or not math.isfinite(time_step):
        raise ValueError(f"orca_velocities: time_step must be finite and > 0, got {time_step!r}")
    compiled = pos.device.type == "cpu" and pos.dtype in (torch.float32, torch.float64)
    if backend is None:
        backend = "numba" if compiled else "torch"
    if backend not in BACKENDS:
        raise ValueError(f"orca_velocities: unknown backend {backend!r}; expected one of {', '.join(BACKENDS)} or None")
    time_horizon = _per_agent("time_horizon", time_horizon, pos)
    neighbor_dist = _per_agent("neighbor_dist", neighbor_dist, pos)
    time_horizon_obst = _per_agent("time_horizon_obst", time_horizon_obst, pos)
    if obstacles is not None and not isinstance(obstacles, ObstacleSet):
        obstacles = ObstacleSet(obstacles)
    if not obstacles:
        obstacles = None
    if backend == "numba":
        if not compiled:
            raise ValueError(
                f"orca_velocities: the numba backend runs on float32/float64 CPU tensors, got {pos.dtype} on "
                f"{pos.device}; use backend='torch'"
            )
        with record_function("orca.kernel"):
            return _kernel_velocities(
                pos, vel, radius, pref_vel, max_speed, neighbor_dist, time_horizon, time_step, max_neighbors, sees,
                None if obstacles is None else obstacles.arrays(_NUMPY[pos.dtype]), time_horizon_obst,
            )  # fmt: skip
    batch_shape, n = pos.shape[:-2], pos.shape[-2]
    m = batch_shape.numel()
    p = pos.reshape(m, n, 2)
    k = max(min(max_neighbors, n - 1), 0)
    speed = max_speed.reshape(m * n)
    pref = pref_vel.reshape(m * n, 2)
    # Line-major [L, M*N] lines: the incremental programs walk the lines in order, each one contiguous.
    lines = [p.new_zeros(0, m * n) for _ in range(4)] + [torch.zeros(0, m * n, dtype=torch.bool, device=p.device)]
    n_obst = 0
    if obstacles is not None and m * n > 0:
        with record_function("orca.obstacles"):
            geo = _torch_obstacles(obstacles, pos.dtype, pos.device)
            flat_p, flat_v, r = p.reshape(m * n, 2), vel.reshape(m * n, 2), radius.reshape(m * n)
            tho = time_horizon_obst.reshape(m * n)
            reach = tho * speed + r
            order, found = _obstacle_neighbors(flat_p, reach * reach, geo)
            *obst_lines, count = _obstacle_lines(flat_p, flat_v, r, 1.0 / tho, order, found, geo)
            n_obst = order.shape[1]
            used = torch.arange(n_obst, device=p.device) < count.unsqueeze(-1)
            lines = [t.t().contiguous() for t in (*obst_lines, used)]
    if k > 0 and m > 0:
        # The phases are labelled for torch.profiler (``python -m sgnav.bench bench.profile=true``).
        with record_function("orca.neighbors"):
            nd = neighbor_dist.reshape(m, n)
            idx, valid = _neighbors(p, None if sees is None else sees.reshape(m, n, n), nd, k)
        with record_function("orca.half_planes"):
            # RVO2 computes the reciprocals in the agents' precision.
            inv_th = (1.0 / time_horizon).reshape(m, n, 1)
            inv_dt = p.new_ones(()) / time_step
            agent_lines = _orca_lines(p, vel.reshape(m, n, 2), radius.reshape(m, n), idx, inv_th, inv_dt)
            agent_lines = (t.reshape(m * n, k).t() for t in (*agent_lines, valid))
            lines = [torch.cat((a, b)).contiguous() for a, b in zip(lines, agent_lines, strict=True)]
    with record_function("orca.linear_program2"):
        result, fail = _linear_program2(*lines, speed, pref, direction_opt=False)
    with record_function("orca.linear_program3"):
        infeasible = torch.nonzero(fail < lines[0].shape[0]).squeeze(-1)
        if infeasible.numel() > 0:
            sub_lines = (t.index_select(1, infeasible) for t in lines)
            sub = _linear_program3(*sub_lines, fail[infeasible], speed[infeasible], result[infeasible], n_obst)
            result = result.index_copy(0, infeasible, sub)
    return result.reshape(*batch_shape, n, 2)


@functools.lru_cache(maxsize=16)
def _torch_obstacles(obstacles: ObstacleSet, dtype: torch.dtype, device: torch.device) -> _TorchObstacles:
    return _TorchObstacles.build(obstacles.arrays(_NUMPY.get(dtype, np.float32)), dtype, device)
