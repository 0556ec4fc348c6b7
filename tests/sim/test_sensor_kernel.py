"""The compiled sensor against the tensor path (``visible`` then ``observe``) on random scenes with walls,
every option on: the same humans seen, the same reported states."""

from __future__ import annotations

import math

import numpy as np
import pytest
import torch

from sgnav.envs import CrowdNavEnv
from sgnav.sim.config import CrowdNavConfig
from sgnav.sim.sensor import SensorConfig, kernel_params, observe, visible
from sgnav.sim.sensor_kernel import sense_scenes

from .lockstep import lockstep

f64 = torch.float64
WALLS = (torch.tensor([[2.0, -1.0], [-3.0, 1.0], [0.5, 2.5]], dtype=f64),
         torch.tensor([[2.0, 1.0], [-1.0, 2.0], [1.5, 3.5]], dtype=f64))  # fmt: skip

CONFIGS = [
    SensorConfig(fov=2 * math.pi / 3, range=4.0, occlusion=True, position_noise=0.1, velocity_noise=0.2, dropout=0.1),
    SensorConfig(fov=math.pi, occlusion=True),
    SensorConfig(range=3.0, dropout=0.3),
    SensorConfig(position_noise=0.05),
    SensorConfig(),
]


def random_scenes(b: int, n: int, seed: int):
    gen = torch.Generator().manual_seed(seed)
    robot = torch.rand(b, 2, generator=gen, dtype=f64) * 4 - 2
    heading = torch.rand(b, generator=gen, dtype=f64) * 2 * math.pi - math.pi
    humans = torch.rand(b, n, 2, generator=gen, dtype=f64) * 10 - 5
    radius = 0.2 + 0.2 * torch.rand(b, n, generator=gen, dtype=f64)
    present = torch.rand(b, n, generator=gen) < 0.9
    states = torch.cat((humans, torch.randn(b, n, 2, generator=gen, dtype=f64), radius.unsqueeze(-1)), -1)
    return robot, heading, humans, radius, present, states, torch.arange(b) * 7 + seed, torch.full((b,), 11)


@pytest.mark.parametrize("cfg", CONFIGS)
@pytest.mark.parametrize("dtype", [torch.float32, torch.float64])
def test_the_compiled_sensor_reports_what_the_tensor_path_does(cfg, dtype):
    robot, heading, humans, radius, present, states, seed, step = random_scenes(300, 8, 3)
    states = states.to(dtype)
    seen = present & visible(cfg, robot, heading, humans, radius, WALLS if cfg.occlusion else None)
    want, want_mask = observe(cfg, seen, states, seed, step)
    arrays = (t.numpy() for t in (robot, heading, humans, radius, present))
    got, mask = sense_scenes(kernel_params(cfg), cfg.occlusion, *arrays, *(w.numpy() for w in WALLS),
                             seed.numpy(), step.numpy(), states.numpy())  # fmt: skip
    assert np.array_equal(mask, want_mask.numpy())
    assert 0 < mask.mean() < 1  # the scenes have humans seen and unseen
    # Box-Muller's logarithm and cosine are the C library's here, torch's there: they differ in the last
    # place of a float64 now and then, which rounding to float32 hides.
    atol = 0 if dtype == torch.float32 else 1e-12
    np.testing.assert_allclose(got, want.numpy(), rtol=0, atol=atol)
    assert (got[~mask] == 0).all() and got.dtype == states.numpy().dtype


def test_the_compiled_sensor_runs_in_parallel_as_alone():
    cfg = CONFIGS[0]
    robot, heading, humans, radius, present, states, seed, step = random_scenes(1024, 6, 5)
    args = (kernel_params(cfg), True, *(t.numpy() for t in (robot, heading, humans, radius, present)),
            *(w.numpy() for w in WALLS), seed.numpy(), step.numpy(), states.numpy())  # fmt: skip
    threads = torch.get_num_threads()
    try:
        torch.set_num_threads(2)
        both = sense_scenes(*args)
        torch.set_num_threads(1)
        one = sense_scenes(*args)
    finally:
        torch.set_num_threads(threads)
    assert all(np.array_equal(a, b) for a, b in zip(both, one, strict=True))


def test_both_backends_observe_alike_through_the_sensor():
    cfg = CrowdNavConfig(sensor=CONFIGS[0])
    envs = [CrowdNavEnv(16, 5, seed=1000, config=cfg, backend=b) for b in ("numba", "torch")]
    gen = torch.Generator().manual_seed(2)
    for outs in lockstep(envs, (torch.randint(0, 81, (16,), generator=gen) for _ in range(30))):
        assert torch.equal(outs[0]["human_mask"], outs[1]["human_mask"])
        torch.testing.assert_close(outs[0]["human_states"], outs[1]["human_states"], rtol=0, atol=1e-6)


@pytest.mark.parametrize("fov", [0.5, 2 * math.pi / 3, math.pi, 6.0])
def test_the_field_of_view_agrees_with_the_tensor_path_at_its_edges(fov):
    """Humans at bearings from 1e-15 to 1e-3 rad either side of both edges of the field of view, and one on
    the robot: the compiled sensor's test by the bearing's cosine hands such humans to the wrapped
    bearing's test (the tensor path's), so both see the same ones."""
    gen = torch.Generator().manual_seed(11)
    b = 400
    deltas = torch.tensor([0.0, 1e-15, 1e-12, 1e-9, 1e-7, 1e-6, 1e-5, 1e-3], dtype=f64)
    deltas = torch.cat((deltas, -deltas[1:]))
    robot = torch.rand(b, 2, generator=gen, dtype=f64) * 4 - 2
    heading = torch.rand(b, generator=gen, dtype=f64) * 2 * math.pi - math.pi
    edges = torch.cat((deltas + fov / 2, deltas - fov / 2))
    bearing = heading.unsqueeze(-1) + edges
    dist = 0.1 + 3 * torch.rand(b, edges.numel(), generator=gen, dtype=f64)
    humans = robot.unsqueeze(1) + dist.unsqueeze(-1) * torch.stack((torch.cos(bearing), torch.sin(bearing)), -1)
    humans = torch.cat((humans, robot.unsqueeze(1)), 1)  # and one where the robot is
    n = humans.shape[1]
    radius = torch.full((b, n), 0.3, dtype=f64)
    present = torch.ones(b, n, dtype=torch.bool)
    cfg = SensorConfig(fov=fov, range=10.0)
    want = visible(cfg, robot, heading, humans, radius, None)
    states = torch.cat((humans, torch.zeros(b, n, 2, dtype=f64), radius.unsqueeze(-1)), -1)
    arrays = (t.numpy() for t in (robot, heading, humans, radius, present))
    no_walls = np.zeros((0, 2))
    _, mask = sense_scenes(kernel_params(cfg), False, *arrays, no_walls, no_walls, np.arange(b), np.zeros(b, np.int64),
                           states.numpy())  # fmt: skip
    assert np.array_equal(mask, want.numpy())
    near = want[:, : edges.numel()]
    assert 0.2 < near.double().mean() < 0.8  # both sides of the edges are there
