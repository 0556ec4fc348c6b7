"""Static obstacles as RVO2 holds them: polygons checked, processed and put in RVO2's obstacle tree.

``ObstacleSet(polygons)`` takes polygons as RVO2's ``addObstacle`` does (vertex lists, counter-clockwise;
two vertices are a segment, both of whose sides are edges) and ``arrays(dtype)`` gives what
``processObstacles`` builds from them, in the given float precision and RVO2's operation order: every
obstacle vertex (the polygons' own and the ones the tree's splits add), its edge direction, convexity,
next and previous vertex, and the BSP tree over the edges (``KdTree::buildObstacleTreeRecursive``) whose
traversal decides which edges an agent takes into account and in which order. Lengths in m.
The ORCA kernels (``sgnav.sim.orca``, ``sgnav.sim.orca_kernel``) read these arrays; this module is
plain Python, run once per scene geometry.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from functools import cache

import numpy as np

RVO_EPSILON = 1e-5
"""RVO2's tolerance of the tree's left/right test."""

Polygon = Sequence[Sequence[float]]


@dataclass(frozen=True)
class ObstacleArrays:
    """RVO2's processed obstacles in one precision; V vertices, each the start of one edge and one tree node.

    point, direction [V, 2] (m; unit); convex [V] bool; next, prev [V] vertex indices; the tree in
    preorder (node 0 is the root): node_vertex [V] (the edge a node splits on), node_left, node_right [V]
    (child nodes, -1 where none), node_depth [V] (the root is 0); node_edge [7, V]: each node's edge as the
    obstacle query reads it, start and end point, their difference and its squared length (x_a, y_a, x_b,
    y_b, x_b - x_a, y_b - y_a, and that squared; m, m^2), in rows that the query's loop reads as vectors.
    """

    point: np.ndarray
    direction: np.ndarray
    convex: np.ndarray
    next: np.ndarray
    prev: np.ndarray
    node_vertex: np.ndarray
    node_left: np.ndarray
    node_right: np.ndarray
    node_depth: np.ndarray
    node_edge: np.ndarray

    @property
    def num_vertices(self) -> int:
        return len(self.point)

    def kernel_fields(self) -> tuple[np.ndarray, ...]:
        """The arrays in the order ``sgnav.sim.orca_kernel`` takes them (its ``obst``)."""
        return (
            self.point, self.direction, self.convex, self.next, self.prev, self.node_vertex, self.node_left,
            self.node_right, self.node_edge,
        )  # fmt: skip


class _Vertex:
    """RVO2's ``Obstacle``: a vertex and the edge from it to ``next``."""

    __slots__ = ("point", "direction", "convex", "next", "prev", "id")


def _left_of(a, b, c):
    """RVO2's ``leftOf(a, b, c)``: > 0 when c lies left of the line from a to b."""
    return (a[0] - c[0]) * (b[1] - a[1]) - (a[1] - c[1]) * (b[0] - a[0])


def _normalize(v, one):
    inv = one / np.sqrt(v[0] * v[0] + v[1] * v[1])
    return (v[0] * inv, v[1] * inv)


def _segments_cross(p1, p2, q1, q2) -> bool:
    """Whether the closed segments p1p2 and q1q2 share a point (float64, exact enough to refuse bad input)."""

    def orient(a, b, c):
        return (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])

    def on(a, b, c):
        return min(a[0], b[0]) <= c[0] <= max(a[0], b[0]) and min(a[1], b[1]) <= c[1] <= max(a[1], b[1])

    d1, d2, d3, d4 = orient(q1, q2, p1), orient(q1, q2, p2), orient(p1, p2, q1), orient(p1, p2, q2)
    if ((d1 > 0) != (d2 > 0)) and ((d3 > 0) != (d4 > 0)) and 0 not in (d1, d2, d3, d4):
        return True
    touching = ((d1, q1, q2, p1), (d2, q1, q2, p2), (d3, p1, p2, q1), (d4, p1, p2, q2))
    return any(d == 0 and on(a, b, c) for d, a, b, c in touching)


def check_polygon(vertices: Polygon, index: int = 0) -> list[tuple[float, float]]:
    """``vertices`` as a list of (x, y) (m) after checking that RVO2 can take them; ValueError otherwise.

    A polygon needs at least two finite vertices, no edge of zero length, and from three vertices on it
    must be simple (no two edges meet but neighbours at their shared vertex) and counter-clockwise.
    """
    name = f"obstacle {index}"
    try:
        points = [(float(x), float(y)) for x, y in vertices]
    except (TypeError, ValueError):
        raise ValueError(f"{name}: vertices must be (x, y) pairs of numbers") from None
    if len(points) < 2:
        raise ValueError(f"{name}: needs at least 2 vertices (a segment), got {len(points)}")
    if not all(math.isfinite(c) for p in points for c in p):
        raise ValueError(f"{name}: vertices must be finite")
    n = len(points)
    edges = [(points[i], points[(i + 1) % n]) for i in range(n if n > 2 else 1)]
    if any(a == b for a, b in edges):
        raise ValueError(f"{name}: two consecutive vertices coincide (an edge of zero length)")
    if n == 2:
        return points
    area = sum(a[0] * b[1] - b[0] * a[1] for a, b in edges) / 2
    for i in range(n):
        for j in range(i + 1, n):
            if j == i + 1 or (i == 0 and j == n - 1):
                continue
            if _segments_cross(*edges[i], *edges[j]):
                raise ValueError(f"{name}: not a simple polygon (edges {i} and {j} cross or touch)")
    if area <= 0:
        raise ValueError(f"{name}: vertices must be counter-clockwise (signed area {area:g} m^2); reverse their order")
    return points


class ObstacleSet:
    """Static polygons for RVO2's ORCA (lengths m), checked on construction; ``arrays(dtype)`` processes them."""

    def __init__(self, polygons: Sequence[Polygon]):
        if isinstance(polygons, ObstacleSet):
            polygons = polygons.polygons
        self.polygons: tuple[tuple[tuple[float, float], ...], ...] = tuple(
            tuple(check_polygon(p, i)) for i, p in enumerate(polygons)
        )

    def __len__(self) -> int:
        return len(self.polygons)

    def __eq__(self, other: object) -> bool:
        return isinstance(other, ObstacleSet) and other.polygons == self.polygons

    def __hash__(self) -> int:
        return hash(self.polygons)

    def __repr__(self) -> str:
        return f"ObstacleSet({len(self.polygons)} polygons)"

    def edges(self) -> tuple[np.ndarray, np.ndarray]:
        """The polygons' edges as start and end points [E, 2] each (m, float64): a polygon of n >= 3
        vertices has n (the last closes it), a segment one. What the robot collides with."""
        starts, ends = [], []
        for polygon in self.polygons:
            closing = len(polygon) if len(polygon) > 2 else 1
            starts += [polygon[i] for i in range(closing)]
            ends += [polygon[(i + 1) % len(polygon)] for i in range(closing)]
        return np.array(starts, np.float64).reshape(-1, 2), np.array(ends, np.float64).reshape(-1, 2)

    def arrays(self, dtype: np.dtype | type = np.float32) -> ObstacleArrays:
        """RVO2's ``addObstacle`` for each polygon, then ``processObstacles``, in ``dtype`` (float32: RVO2's own)."""
        return _process(self.polygons, np.dtype(dtype).type)


@cache
def _process(polygons: tuple, real: type) -> ObstacleArrays:
    one = real(1.0)
    vertices: list[_Vertex] = []
    for polygon in polygons:
        pts = [(real(x), real(y)) for x, y in polygon]
        first, n = len(vertices), len(pts)
        for i, p in enumerate(pts):
            v = _Vertex()
            v.point, v.id = p, len(vertices)
            if i != 0:
                v.prev = vertices[-1]
                v.prev.next = v
            if i == n - 1:
                v.next = vertices[first]
                v.next.prev = v
            q = pts[0 if i == n - 1 else i + 1]
            v.direction = _normalize((q[0] - p[0], q[1] - p[1]), one)
            v.convex = True if n == 2 else bool(_left_of(pts[i - 1 if i else n - 1], p, q) >= 0)
            vertices.append(v)
    nodes: list[list] = []  # preorder [vertex id, left node, right node, depth]
    _build(list(vertices), vertices, nodes, 0, real)
    count = len(vertices)
    point = np.array([v.point for v in vertices], dtype=real).reshape(count, 2)
    direction = np.array([v.direction for v in vertices], dtype=real).reshape(count, 2)
    tree = np.array(nodes, dtype=np.int64).reshape(count, 4)
    nxt = np.array([v.next.id for v in vertices], dtype=np.int64)
    start, end = point[tree[:, 0]], point[nxt[tree[:, 0]]]
    # In ``real`` throughout: the query's float32 arithmetic is RVO2's, operation for operation.
    delta = end - start
    length_sq = delta[:, 0] * delta[:, 0] + delta[:, 1] * delta[:, 1]
    return ObstacleArrays(
        point=point,
        direction=direction,
        convex=np.array([v.convex for v in vertices], dtype=np.bool_),
        next=nxt,
        prev=np.array([v.prev.id for v in vertices], dtype=np.int64),
        node_vertex=tree[:, 0].copy(),
        node_left=tree[:, 1].copy(),
        node_right=tree[:, 2].copy(),
        node_depth=tree[:, 3].copy(),
        node_edge=np.stack([*start.T, *end.T, *delta.T, length_sq]),
    )


def _build(obstacles: list[_Vertex], vertices: list[_Vertex], nodes: list[list], depth: int, real: type) -> int:
    """RVO2's ``buildObstacleTreeRecursive``: append the subtree's nodes in preorder; its root node or -1.

    Splitting an edge that crosses the chosen line adds a vertex (appended to ``vertices``) and rewires
    ``next``/``prev``, exactly as RVO2 does, so later splits see the split edges.
    """
    if not obstacles:
        return -1
    eps = real(RVO_EPSILON)
    n = len(obstacles)
    optimal, min_left, min_right = 0, n, n
    for i, a in enumerate(obstacles):
        left = right = 0
        for j, b in enumerate(obstacles):
            if i == j:
                continue
            j1, j2 = _left_of(a.point, a.next.point, b.point), _left_of(a.point, a.next.point, b.next.point)
            if j1 >= -eps and j2 >= -eps:
                left += 1
            elif j1 <= eps and j2 <= eps:
                right += 1
            else:
                left += 1
                right += 1
            if (max(left, right), min(left, right)) >= (max(min_left, min_right), min(min_left, min_right)):
                break
        if (max(left, right), min(left, right)) < (max(min_left, min_right), min(min_left, min_right)):
            optimal, min_left, min_right = i, left, right
    a = obstacles[optimal]
    a1, a2 = a.point, a.next.point
    lefts, rights = [], []
    for j, b in enumerate(obstacles):
        if j == optimal:
            continue
        b2 = b.next
        j1, j2 = _left_of(a1, a2, b.point), _left_of(a1, a2, b2.point)
        if j1 >= -eps and j2 >= -eps:
            lefts.append(b)
        elif j1 <= eps and j2 <= eps:
            rights.append(b)
        else:
            ax, ay = a2[0] - a1[0], a2[1] - a1[1]
            t = (ax * (b.point[1] - a1[1]) - ay * (b.point[0] - a1[0])) / (
                ax * (b.point[1] - b2.point[1]) - ay * (b.point[0] - b2.point[0])
            )
            split = _Vertex()
            split.point = (b.point[0] + t * (b2.point[0] - b.point[0]), b.point[1] + t * (b2.point[1] - b.point[1]))
            split.direction, split.next, split.prev = b.direction, b2, b
            split.id, split.convex = len(vertices), True
            vertices.append(split)
            b.next = split
            b2.prev = split
            if j1 > 0:
                lefts.append(b)
                rights.append(split)
            else:
                rights.append(b)
                lefts.append(split)
    node = len(nodes)
    nodes.append([a.id, -1, -1, depth])
    nodes[node][1] = _build(lefts, vertices, nodes, depth + 1, real)
    nodes[node][2] = _build(rights, vertices, nodes, depth + 1, real)
    return node


def clearance(points: np.ndarray, polygons: Sequence[Polygon]) -> np.ndarray:
    """Distance (m) from each of ``points`` [P, 2] to the nearest obstacle edge, negative inside a polygon
    (a segment has no inside); inf without obstacles. Float64, for checking scenes, not for stepping."""
    points = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    best = np.full(len(points), np.inf)
    for polygon in polygons:
        a = np.asarray(polygon, dtype=np.float64)
        b = np.roll(a, -1, 0) if len(a) > 2 else a[::-1]
        ab = b - a
        t = np.clip(((points[:, None] - a) * ab).sum(-1) / (ab * ab).sum(-1), 0.0, 1.0)
        dist = np.linalg.norm(points[:, None] - (a + t[..., None] * ab), axis=-1).min(-1)
        if len(a) > 2:
            # Even-odd rule: a ray to +x crosses the boundary an odd number of times from inside.
            y0, y1 = a[:, 1], b[:, 1]
            px, py = points[:, :1], points[:, 1:]
            crosses = ((y0 > py) != (y1 > py)) & (
                px < a[:, 0] + (py - y0) * ab[:, 0] / np.where(ab[:, 1] == 0, 1, ab[:, 1])
            )
            dist = np.where(crosses.sum(-1) % 2 == 1, -dist, dist)
        best = np.minimum(best, dist)
    return best
