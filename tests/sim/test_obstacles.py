"""Static obstacles: RVO2's processing and obstacle ORCA, bit-identical to pyrvo built with the same polygons."""

from __future__ import annotations

import re

import numpy as np
import pyrvo
import pytest
import torch
from hypothesis import given, settings
from hypothesis import strategies as st

import sgnav.sim.orca as orca_mod
from sgnav.sim import orca_kernel
from sgnav.sim.obstacles import ObstacleSet, clearance
from sgnav.sim.orca import _obstacle_neighbors, _torch_obstacles, orca_velocities

DT, ND, MN, TH, THO = 0.25, 10.0, 10, 5.0, 5.0
BACKENDS = pytest.mark.parametrize("backend", ["numba", "torch"])


def star(rng, centre, vertices, r_min, r_max):
    """A simple counter-clockwise polygon: vertices at increasing angles around ``centre``, gaps under pi."""
    angle = (np.arange(vertices) + rng.uniform(-0.3, 0.3, vertices)) * 2 * np.pi / vertices + rng.uniform(0, 6.3)
    radius = rng.uniform(r_min, r_max, vertices)
    xy = np.asarray(centre) + radius[:, None] * np.stack([np.cos(angle), np.sin(angle)], -1)
    return [(float(x), float(y)) for x, y in xy]


def random_polygons(rng, count, side=5.0, segments=False):
    """Polygons (or segments) that may overlap one another, so that the tree splits edges."""
    polygons = []
    for _ in range(count):
        m = 2 if segments else int(rng.integers(2, 7))
        polygons.append(star(rng, rng.uniform(-side, side, 2), m, 0.3, 3.0))
    return polygons


def agents_near(rng, arrays, n, radius=0.31):
    """Agents at up to four radii from random vertices and edge points, some in contact with them."""
    v = rng.integers(0, arrays.num_vertices, n)
    a, b = arrays.point[v].astype(np.float64), arrays.point[arrays.next[v]].astype(np.float64)
    at = np.where(rng.uniform(size=(n, 1)) < 0.4, 0.0, rng.uniform(size=(n, 1)))
    angle = rng.uniform(0, 2 * np.pi, n)
    dist = rng.uniform(0.0, 4 * radius, n)
    pos = a + at * (b - a) + dist[:, None] * np.stack([np.cos(angle), np.sin(angle)], -1)
    return pos.astype(np.float32)


def rvo(polygons, pos, vel, radius, pref, speed, tho=THO):
    sim = pyrvo.RVOSimulator(DT, ND, MN, TH, THO, 0.3, 1.0)
    for polygon in polygons:
        sim.add_obstacle(polygon)
    sim.process_obstacles()
    tho = np.broadcast_to(tho, len(pos))
    for i in range(len(pos)):
        sim.add_agent(
            (float(pos[i][0]), float(pos[i][1])), ND, MN, TH, float(tho[i]), float(radius[i]), float(speed[i]),
            (float(vel[i][0]), float(vel[i][1])),
        )  # fmt: skip
        sim.set_agent_pref_velocity(i, (float(pref[i][0]), float(pref[i][1])))
    return sim


def rvo_velocities(polygons, *scene, **kw):
    sim = rvo(polygons, *scene, **kw)
    sim.do_step()
    return np.array([sim.get_agent_velocity(i).to_tuple() for i in range(len(scene[0]))])


def ours(obstacles, pos, vel, radius, pref, speed, dtype=torch.float32, **kw):
    args = (torch.as_tensor(np.asarray(a), dtype=dtype) for a in (pos, vel, radius, pref, speed))
    if isinstance(kw.get("time_horizon_obst"), np.ndarray):
        kw["time_horizon_obst"] = torch.as_tensor(kw["time_horizon_obst"], dtype=dtype)
    return orca_velocities(*args, time_step=DT, obstacles=obstacles, **kw).double().numpy()


def scene(rng, polygons, n, near=True):
    obstacles = ObstacleSet(polygons)
    pos = agents_near(rng, obstacles.arrays(), n) if near else rng.uniform(-6, 6, (n, 2)).astype(np.float32)
    vel = rng.uniform(-1, 1, (n, 2)).astype(np.float32)
    pref = rng.uniform(-1.2, 1.2, (n, 2)).astype(np.float32)
    return obstacles, (pos, vel, np.full(n, 0.31, np.float32), pref, np.ones(n, np.float32))


def test_processing_matches_pyrvo_including_the_split_edges():
    rng = np.random.default_rng(0)
    splits = 0
    for _ in range(60):
        polygons = random_polygons(rng, int(rng.integers(1, 7)), side=2.0)
        arrays = ObstacleSet(polygons).arrays()
        sim = rvo(polygons, *(np.zeros((0, 2)),) * 2, *(np.zeros(0),) * 1, np.zeros((0, 2)), np.zeros(0))
        count = sim.get_num_obstacle_vertices()
        assert count == arrays.num_vertices
        np.testing.assert_array_equal(
            np.array([sim.get_obstacle_vertex(i).to_tuple() for i in range(count)], np.float32), arrays.point
        )
        np.testing.assert_array_equal([sim.get_next_obstacle_vertex(i) for i in range(count)], arrays.next)
        np.testing.assert_array_equal([sim.get_prev_obstacle_vertex(i) for i in range(count)], arrays.prev)
        splits += count - sum(len(p) for p in polygons)
    assert splits > 20  # the overlapping polygons exercised the tree's splits


def test_obstacle_neighbours_and_their_order_match_pyrvo():
    """Both backends' obstacle query: the tensor one's masks and the compiled one's ranked edges."""
    rng = np.random.default_rng(1)
    compared = ties = 0
    for _ in range(40):
        obstacles, (pos, vel, radius, pref, speed) = scene(rng, random_polygons(rng, 4, side=2.0), 12)
        sim = rvo(obstacles.polygons, pos, vel, radius, pref, speed)
        sim.do_step()
        reach = torch.full((12,), THO) * torch.tensor(speed) + torch.tensor(radius)
        range_sq = reach * reach
        order, valid = _obstacle_neighbors(
            torch.tensor(pos), range_sq, _torch_obstacles(obstacles, torch.float32, torch.device("cpu"))
        )
        o = obstacles.arrays(np.float32)
        ob_d, ob_v, query = (a[0] for a in orca_kernel.obstacle_scratch(1, o.num_vertices, np.dtype(np.float32)))
        for i in range(12):
            expected = [sim.get_agent_obstacle_neighbor(i, j) for j in range(sim.get_agent_num_obstacle_neighbors(i))]
            assert order[i][valid[i]].tolist() == expected
            found = orca_kernel._obstacle_neighbors(
                pos[i, 0], pos[i, 1], range_sq[i].numpy(), o.node_edge, o.node_vertex, o.node_left, o.node_right,
                query, ob_d, ob_v,
            )  # fmt: skip
            assert ob_v[:found].tolist() == expected
            distances = ob_d[:found]  # the found edges' distances, in the order they were found
            ties += len(distances) - len(np.unique(distances))
            compared += len(expected)
    assert compared > 500
    assert ties > 20  # equal distances (an agent nearest a vertex two edges share) were ordered too


@BACKENDS
@pytest.mark.parametrize("count, segments", [(1, False), (3, False), (3, True), (12, False)])
def test_agents_near_corners_edges_and_in_contact_match_pyrvo(count, segments, backend):
    rng = np.random.default_rng(count + 10 * segments)
    changed = 0
    for _ in range(25):
        obstacles, agents = scene(rng, random_polygons(rng, count, segments=segments), 10)
        got = ours(obstacles, *agents, backend=backend)
        np.testing.assert_array_equal(got, rvo_velocities(obstacles.polygons, *agents))
        changed += int((np.abs(got - ours(None, *agents, backend=backend)).max(-1) > 0).sum())
    assert changed > 0.2 * 25 * 10  # the obstacles changed many agents' velocities


@BACKENDS
def test_dense_crowds_among_obstacles_need_the_fallback_and_match(backend, monkeypatch):
    calls = []
    if backend == "torch":
        real = orca_mod._linear_program3
        monkeypatch.setattr(orca_mod, "_linear_program3", lambda *a: calls.append(1) or real(*a))
    rng = np.random.default_rng(3)
    for _ in range(15):
        polygons = [star(rng, (0.0, 0.0), 5, 1.0, 1.5), star(rng, (3.0, 0.5), 3, 0.5, 1.0)]
        obstacles = ObstacleSet(polygons)
        pos = rng.uniform(-2.5, 4.5, (30, 2)).astype(np.float32)
        agents = (pos, *(rng.uniform(-1, 1, (30, 2)).astype(np.float32),), np.full(30, 0.31, np.float32))
        agents += (rng.uniform(-1.2, 1.2, (30, 2)).astype(np.float32), np.ones(30, np.float32))
        np.testing.assert_array_equal(ours(obstacles, *agents, backend=backend), rvo_velocities(polygons, *agents))
    assert backend == "numba" or calls


@BACKENDS
def test_per_agent_time_horizon_obst_matches_pyrvo(backend):
    rng = np.random.default_rng(4)
    for _ in range(10):
        obstacles, agents = scene(rng, random_polygons(rng, 3), 8)
        tho = rng.uniform(0.5, 8.0, 8).astype(np.float32)
        got = ours(obstacles, *agents, time_horizon_obst=tho, backend=backend)
        np.testing.assert_array_equal(got, rvo_velocities(obstacles.polygons, *agents, tho=tho))


@BACKENDS
def test_100_step_corridor_trajectories_match_pyrvo(backend):
    # Two-way flow between two walls (thin counter-clockwise rectangles) and a pillar in the middle.
    walls = [[(-8.0, 1.5), (8.0, 1.5), (8.0, 1.7), (-8.0, 1.7)], [(-8.0, -1.7), (8.0, -1.7), (8.0, -1.5), (-8.0, -1.5)]]
    polygons = [*walls, [(0.0, -0.3), (0.3, 0.0), (0.0, 0.3), (-0.3, 0.0)]]
    rng = np.random.default_rng(5)
    n = 12
    x = np.where(np.arange(n) % 2 == 0, -6.0, 6.0) + rng.uniform(-1, 1, n)
    pos = np.stack([x, rng.uniform(-1.0, 1.0, n)], -1).astype(np.float32)
    goal = np.stack([-x, pos[:, 1]], -1).astype(np.float32)
    radius, speed = np.full(n, 0.31, np.float32), np.ones(n, np.float32)
    sim = rvo(polygons, pos, np.zeros_like(pos), radius, np.zeros_like(pos), speed)
    p, v, g = torch.tensor(pos), torch.zeros(n, 2), torch.tensor(goal)
    r, s = torch.tensor(radius), torch.tensor(speed)
    obstacles = ObstacleSet(polygons)
    for _ in range(100):
        offset = g - p
        dist = torch.linalg.vector_norm(offset, dim=-1, keepdim=True)
        pref = torch.where(dist > 1, offset / dist, offset)
        for i in range(n):
            sim.set_agent_pref_velocity(i, tuple(pref[i].tolist()))
        sim.do_step()
        v = orca_velocities(p, v, r, pref, s, time_step=DT, obstacles=obstacles, backend=backend)
        p = p + v * DT
        ref = np.array([sim.get_agent_velocity(i).to_tuple() for i in range(n)], np.float32)
        np.testing.assert_array_equal(v.numpy(), ref)


def test_backends_agree_on_batches_and_the_parallel_kernel_equals_the_serial_one():
    rng = np.random.default_rng(6)
    obstacles = ObstacleSet(random_polygons(rng, 5, side=3.0))
    scenes = [scene(rng, obstacles.polygons, 10)[1] for _ in range(250)]
    t = [torch.tensor(np.stack([s[k] for s in scenes])) for k in range(5)]
    threads = torch.get_num_threads()
    try:
        torch.set_num_threads(1)
        serial = orca_velocities(*t, time_step=DT, obstacles=obstacles)
        torch.set_num_threads(2)
        parallel = orca_velocities(*t, time_step=DT, obstacles=obstacles)
    finally:
        torch.set_num_threads(threads)
    torch.testing.assert_close(parallel, serial, atol=0, rtol=0)
    batched = orca_velocities(*t, time_step=DT, obstacles=obstacles, backend="torch")
    torch.testing.assert_close(batched, serial, atol=0, rtol=0)


@BACKENDS
def test_float64_agrees_on_ordinary_scenes(backend):
    rng = np.random.default_rng(7)
    for _ in range(10):
        obstacles, agents = scene(rng, random_polygons(rng, 2), 6, near=False)
        got = ours(obstacles, *agents, dtype=torch.float64, backend=backend)
        np.testing.assert_allclose(got, rvo_velocities(obstacles.polygons, *agents), atol=1e-4, rtol=0)


@settings(max_examples=20, deadline=None)
@given(n=st.integers(2, 10), seed=st.integers(0, 10_000), backend=st.sampled_from(["numba", "torch"]))
def test_crowds_crossing_a_pillar_never_enter_it(n, seed, backend):
    rng = np.random.default_rng(seed)
    pillar = star(rng, (0.0, 0.0), int(rng.integers(3, 7)), 0.4, 1.0)
    angle = rng.permutation(np.linspace(0, 2 * np.pi, n, endpoint=False))
    pos = torch.tensor(np.stack([4 * np.cos(angle), 4 * np.sin(angle)], -1), dtype=torch.float32)
    goal = -pos + torch.tensor(rng.uniform(-0.3, 0.3, (n, 2)), dtype=torch.float32)
    body, vel = 0.3, torch.zeros(n, 2)
    r, s = torch.full((n,), body + 0.01), torch.ones(n)
    closest = np.inf
    for _ in range(80):
        offset = goal - pos
        dist = torch.linalg.vector_norm(offset, dim=-1, keepdim=True)
        pref = torch.where(dist > 1, offset / dist, offset)
        vel = orca_velocities(pos, vel, r, pref, s, time_step=DT, obstacles=[pillar], backend=backend)
        pos = pos + vel * DT
        closest = min(closest, float(clearance(pos.numpy(), [pillar]).min()))
    assert closest >= body - 1e-3


@pytest.mark.parametrize(
    "polygon, message",
    [
        ([(0.0, 0.0)], "at least 2 vertices"),
        ([(0.0, 0.0), (1.0, 0.0), (1.0, float("nan"))], "finite"),
        ([(0.0, 0.0), (0.0, 0.0), (1.0, 1.0)], "zero length"),
        ([(0.0, 0.0), (1.0, 0.0)] * 1 + [(1.0, 0.0)], "zero length"),
        ([(0.0, 0.0), (0.0, 1.0), (1.0, 1.0), (1.0, 0.0)], "counter-clockwise"),
        ([(0.0, 0.0), (1.0, 1.0), (1.0, 0.0), (0.0, 1.0)], "not a simple polygon"),
        ([(0.0, 0.0), "ab"], "(x, y) pairs"),
    ],
)
def test_bad_geometry_is_refused_with_the_reason(polygon, message):
    with pytest.raises(ValueError, match=rf"obstacle 0: .*{re.escape(message)}"):
        ObstacleSet([polygon])


def test_segments_and_polygons_are_taken_as_given():
    square = [(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)]
    obstacles = ObstacleSet([square, [(2.0, 0.0), (2.0, 3.0)]])
    arrays = obstacles.arrays()
    assert arrays.num_vertices == 6 and arrays.convex.all()
    assert obstacles == ObstacleSet(obstacles.polygons) and len(obstacles) == 2
    with pytest.raises(ValueError, match="time_horizon_obst must be finite and > 0"):
        orca_velocities(*(torch.zeros(2, 2),) * 2, torch.ones(2), torch.zeros(2, 2), torch.ones(2), time_step=DT,
                        obstacles=obstacles, time_horizon_obst=0.0)  # fmt: skip
