"""Parity of the batched ORCA with pyrvo (bit-identical to Python-RVO2) and its invariants."""

from __future__ import annotations

import numpy as np
import pyrvo
import pytest
import torch
from hypothesis import given, settings
from hypothesis import strategies as st

import sgnav.sim.orca as orca_mod
from sgnav.sim.orca import orca_velocities

DT, ND, MN, TH = 0.25, 10.0, 10, 5.0


BACKENDS = pytest.mark.parametrize("backend", ["numba", "torch"])


def rvo_sim(pos, vel, radius, max_speed, dt=DT, nd=ND, mn=MN, th=TH):
    sim = pyrvo.RVOSimulator(dt, ND, mn, TH, TH, 0.3, 1.0)
    nd, th = np.broadcast_to(nd, len(pos)), np.broadcast_to(th, len(pos))
    for i in range(len(pos)):
        sim.add_agent(
            (float(pos[i][0]), float(pos[i][1])),
            float(nd[i]),
            mn,
            float(th[i]),
            float(th[i]),
            float(radius[i]),
            float(max_speed[i]),
            (float(vel[i][0]), float(vel[i][1])),
        )
    return sim


def rvo_velocities(pos, vel, radius, pref, max_speed, **kw):
    sim = rvo_sim(pos, vel, radius, max_speed, **kw)
    for i in range(len(pos)):
        sim.set_agent_pref_velocity(i, (float(pref[i][0]), float(pref[i][1])))
    sim.do_step()
    return np.array([sim.get_agent_velocity(i).to_tuple() for i in range(len(pos))])


def ours(pos, vel, radius, pref, max_speed, dtype=torch.float32, **kw):
    args = (torch.as_tensor(np.asarray(a), dtype=dtype) for a in (pos, vel, radius, pref, max_speed))
    for name in ("neighbor_dist", "time_horizon"):
        if isinstance(kw.get(name), np.ndarray):
            kw[name] = torch.as_tensor(kw[name], dtype=dtype)
    return orca_velocities(*args, time_step=kw.pop("dt", DT), **kw).double().numpy()


def random_scene(rng, n, side):
    pos = rng.uniform(-side, side, (n, 2)).astype(np.float32)
    vel = rng.uniform(-1, 1, (n, 2)).astype(np.float32)
    pref = rng.uniform(-1.2, 1.2, (n, 2)).astype(np.float32)
    return pos, vel, np.full(n, 0.31, np.float32), pref, np.ones(n, np.float32)


@BACKENDS
@pytest.mark.parametrize("n", [2, 5, 10, 20, 50])
def test_random_scenes_match_pyrvo(n, backend):
    rng = np.random.default_rng(n)
    for _ in range(20):
        scene = random_scene(rng, n, side=rng.uniform(1.0, 8.0))
        # float32 follows RVO2's operation order with correctly rounded square roots: bit-identical.
        np.testing.assert_array_equal(ours(*scene, backend=backend), rvo_velocities(*scene))


def dense_scenes():
    rng = np.random.default_rng(7)
    # Agents packed closer than their diameters, rushing at each other.
    return [random_scene(rng, n, side=0.4 * np.sqrt(n)) for n in (10, 20, 50) for _ in range(10)]


def test_dense_scenes_need_the_infeasible_fallback(monkeypatch):
    calls = []
    original = orca_mod._linear_program3

    def counting(*args):
        calls.append(args[0].shape[0])
        return original(*args)

    monkeypatch.setattr(orca_mod, "_linear_program3", counting)
    for scene in dense_scenes():
        ours(*scene, backend="torch")
    assert sum(calls) > 20, "the dense scenes should have infeasible agents"


@BACKENDS
def test_dense_scenes_match(backend):
    for scene in dense_scenes():
        np.testing.assert_array_equal(ours(*scene, backend=backend), rvo_velocities(*scene))


@BACKENDS
def test_overlapping_agents_match(backend):
    pos = np.array([[0.0, 0.0], [0.3, 0.1], [-0.2, 0.35], [2.0, 0.0]], np.float32)
    vel = np.array([[0.5, 0.0], [-0.5, 0.0], [0.0, -0.2], [-1.0, 0.0]], np.float32)
    pref = np.array([[1.0, 0.0], [-1.0, 0.0], [0.0, -1.0], [-1.0, 0.0]], np.float32)
    radius, speed = np.full(4, 0.31, np.float32), np.ones(4, np.float32)
    expected = rvo_velocities(pos, vel, radius, pref, speed)
    np.testing.assert_array_equal(ours(pos, vel, radius, pref, speed, backend=backend), expected)


@BACKENDS
def test_zero_velocities_and_agents_at_goal_match(backend):
    rng = np.random.default_rng(3)
    pos, _, radius, _, speed = random_scene(rng, 10, side=2.0)
    zero = np.zeros_like(pos)
    pref = rng.uniform(-1, 1, pos.shape).astype(np.float32)
    pref[::2] = 0.0  # every other agent sits at its goal
    for p in (pref, zero):
        expected = rvo_velocities(pos, zero, radius, p, speed)
        np.testing.assert_array_equal(ours(pos, zero, radius, p, speed, backend=backend), expected)


@BACKENDS
def test_neighbour_selection_matches_pyrvo(backend):
    rng = np.random.default_rng(11)
    scene = random_scene(rng, 30, side=6.0)
    for nd, mn in ((3.0, 4), (1.5, 2), (10.0, 0), (10.0, 1)):
        expected = rvo_velocities(*scene, nd=nd, mn=mn)
        np.testing.assert_array_equal(ours(*scene, neighbor_dist=nd, max_neighbors=mn, backend=backend), expected)


@BACKENDS
@pytest.mark.parametrize("n, side", [(8, 2.0), (20, 3.0), (30, 6.0)])
def test_per_agent_parameters_match_pyrvo(n, side, backend):
    rng = np.random.default_rng(n)
    for _ in range(10):
        pos, vel, _, pref, _ = random_scene(rng, n, side=side)
        radius = rng.uniform(0.2, 0.5, n).astype(np.float32)
        speed = rng.uniform(0.5, 1.5, n).astype(np.float32)
        nd = rng.uniform(1.0, 8.0, n).astype(np.float32)
        th = rng.uniform(1.0, 8.0, n).astype(np.float32)
        expected = rvo_velocities(pos, vel, radius, pref, speed, nd=nd, mn=6, th=th)
        got = ours(pos, vel, radius, pref, speed, neighbor_dist=nd, time_horizon=th, max_neighbors=6, backend=backend)
        np.testing.assert_array_equal(got, expected)


def test_backends_agree_on_sees_masks_and_batches():
    rng = np.random.default_rng(12)
    scenes = [random_scene(rng, 9, side=2.0) for _ in range(12)]
    t = [torch.tensor(np.stack([s[k] for s in scenes])) for k in range(5)]
    sees = torch.tensor(rng.uniform(size=(12, 9, 9)) < 0.7)
    results = [orca_velocities(*t, time_step=DT, sees=sees, backend=b) for b in ("numba", "torch")]
    torch.testing.assert_close(results[0], results[1], atol=0, rtol=0)


@BACKENDS
@pytest.mark.parametrize("n, seed", [(5, 0), (10, 1), (20, 2), (50, 3)])
def test_100_step_trajectories_match_pyrvo(n, seed, backend):
    rng = np.random.default_rng(seed)
    angle = np.linspace(0, 2 * np.pi, n, endpoint=False) + rng.uniform(-0.1, 0.1, n)
    ring = 4.0 if n <= 10 else 0.4 * n / np.pi
    pos = np.stack([ring * np.cos(angle), ring * np.sin(angle)], -1).astype(np.float32)
    pos += rng.uniform(-0.3, 0.3, pos.shape).astype(np.float32)
    goal = -pos
    radius, speed = np.full(n, 0.31, np.float32), np.ones(n, np.float32)
    sim = rvo_sim(pos, np.zeros_like(pos), radius, speed)
    p, v = torch.tensor(pos), torch.zeros(n, 2)
    g, r, s = torch.tensor(goal), torch.tensor(radius), torch.tensor(speed)
    for _ in range(100):
        offset = g - p
        dist = torch.linalg.vector_norm(offset, dim=-1, keepdim=True)
        pref = torch.where(dist > 1, offset / dist, offset)
        for i in range(n):
            sim.set_agent_pref_velocity(i, tuple(pref[i].tolist()))
        sim.do_step()
        v = orca_velocities(p, v, r, pref, s, time_step=DT, backend=backend)
        p = p + v * DT
    ref = np.array([sim.get_agent_position(i).to_tuple() for i in range(n)])
    np.testing.assert_allclose(p.numpy(), ref, atol=1e-4, rtol=0)


@BACKENDS
def test_float64_agrees_on_ordinary_scenes(backend):
    rng = np.random.default_rng(5)
    for n in (5, 10):
        scene = random_scene(rng, n, side=4.0)
        got = ours(*scene, dtype=torch.float64, backend=backend)
        np.testing.assert_allclose(got, rvo_velocities(*scene), atol=1e-5, rtol=0)


@BACKENDS
def test_any_batch_shape_gives_per_scene_results(backend):
    rng = np.random.default_rng(2)
    scenes = [random_scene(rng, 6, side=2.5) for _ in range(6)]
    stacked = [np.stack([s[k] for s in scenes]).reshape(2, 3, *scenes[0][k].shape) for k in range(5)]
    batched = ours(*stacked, backend=backend).reshape(6, 6, 2)
    for i, s in enumerate(scenes):
        np.testing.assert_array_equal(batched[i], ours(*s, backend=backend))


def test_parallel_kernel_equals_the_serial_one():
    rng = np.random.default_rng(8)
    # Enough agents that the kernel splits the scenes over threads.
    scenes = [random_scene(rng, 10, side=2.5) for _ in range(300)]
    t = [torch.tensor(np.stack([s[k] for s in scenes])) for k in range(5)]
    threads = torch.get_num_threads()
    try:
        torch.set_num_threads(1)
        serial = orca_velocities(*t, time_step=DT)
        torch.set_num_threads(2)
        parallel = orca_velocities(*t, time_step=DT)
    finally:
        torch.set_num_threads(threads)
    torch.testing.assert_close(parallel, serial, atol=0, rtol=0)


@BACKENDS
def test_sees_mask_equals_removing_the_unseen_agent(backend):
    rng = np.random.default_rng(4)
    pos, vel, radius, pref, speed = random_scene(rng, 6, side=2.0)
    t = [torch.tensor(a) for a in (pos, vel, radius, pref, speed)]
    sees = torch.ones(6, 6, dtype=torch.bool)
    sees[:5, 5] = False  # agents 0..4 ignore agent 5
    masked = orca_velocities(*t, time_step=DT, sees=sees, backend=backend)[:5]
    removed = orca_velocities(*(x[:5] for x in t), time_step=DT, backend=backend)
    torch.testing.assert_close(masked, removed, atol=0, rtol=0)


@settings(max_examples=25, deadline=None)
@given(n=st.integers(2, 12), seed=st.integers(0, 10_000), backend=st.sampled_from(["numba", "torch"]))
def test_orca_crowds_started_apart_stay_apart(n, seed, backend):
    rng = np.random.default_rng(seed)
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
        vel = orca_velocities(pos, vel, r, pref, s, time_step=DT, backend=backend)
        pos = pos + vel * DT
        gap = torch.cdist(pos, pos) + torch.eye(n) * 1e3
        closest = min(closest, float(gap.min()))
    assert closest >= 2 * body - 1e-3


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"pos": torch.zeros(3)}, "pos must have shape"),
        ({"pos": torch.zeros(3, 2, dtype=torch.long)}, "pos must be a floating-point tensor, got torch.int64"),
        ({"vel": torch.zeros(3, 3)}, "vel must have the shape"),
        ({"radius": torch.zeros(4)}, "radius must have shape"),
        ({"max_speed": torch.zeros(3, 1)}, "max_speed must have shape"),
        ({"sees": torch.ones(3, 2, dtype=torch.bool)}, "sees must have shape"),
        ({"sees": torch.ones(3, 3)}, "sees must be a bool"),
        ({"vel": torch.zeros(3, 2, dtype=torch.float64)}, "vel is torch.float64"),
        ({"max_neighbors": -1}, "max_neighbors"),
        ({"time_step": 0.0}, "time_step"),
        ({"time_horizon": torch.ones(4)}, "time_horizon must be a float or have shape"),
        ({"neighbor_dist": float("nan")}, "neighbor_dist must be finite and > 0"),
        ({"time_horizon": torch.tensor([1.0, 0.0, 1.0])}, "time_horizon must be finite and > 0"),
        ({"backend": "cuda"}, "unknown backend"),
    ],
)
def test_bad_inputs_name_the_problem(kwargs, message):
    args = {
        "pos": torch.zeros(3, 2),
        "vel": torch.zeros(3, 2),
        "radius": torch.ones(3),
        "pref_vel": torch.zeros(3, 2),
        "max_speed": torch.ones(3),
        "time_step": DT,
    }
    args.update(kwargs)
    with pytest.raises(ValueError, match=message):
        orca_velocities(
            args.pop("pos"), args.pop("vel"), args.pop("radius"), args.pop("pref_vel"), args.pop("max_speed"), **args
        )


@pytest.mark.skipif(not torch.cuda.is_available(), reason="needs CUDA")
def test_cuda_matches_pyrvo():
    rng = np.random.default_rng(9)
    for n in (5, 20):
        for _ in range(10):
            scene = random_scene(rng, n, side=3.0)
            gpu = orca_velocities(*(torch.tensor(a).cuda() for a in scene), time_step=DT)
            # CUDA's float32 sqrt and division are correctly rounded too, but the compiler may fuse
            # multiply-adds: close to RVO2, not bit for bit.
            np.testing.assert_allclose(gpu.cpu().double().numpy(), rvo_velocities(*scene), atol=1e-5, rtol=0)


def test_numba_backend_refuses_other_dtypes_and_auto_picks_torch():
    half = torch.float16
    pos, vel, pref = (torch.zeros(3, 2, dtype=half) for _ in range(3))
    args = (pos, vel, torch.full((3,), 0.31, dtype=half), pref, torch.ones(3, dtype=half))
    with pytest.raises(ValueError, match="numba backend runs on float32/float64 CPU tensors"):
        orca_velocities(*args, time_step=DT, backend="numba")
    assert orca_velocities(*args, time_step=DT).dtype == torch.float16


@pytest.mark.skipif(not torch.cuda.is_available(), reason="needs CUDA")
def test_numba_backend_refuses_cuda_tensors():
    t = torch.zeros(3, 2, device="cuda")
    with pytest.raises(ValueError, match="numba backend runs on float32/float64 CPU tensors"):
        orca_velocities(t, t, t[:, 0], t, t[:, 0] + 1, time_step=DT, backend="numba")
