"""The LiDAR: ranges against analytic disc and segment intersections, parity with the per-scene numpy
reference, noise and dropout statistics, draws independent of the batch, the env's key and its stack."""

from __future__ import annotations

import math

import numpy as np
import pytest
import torch
from torchrl.envs import TransformedEnv
from torchrl.envs.utils import check_env_specs

from sgnav.envs import CrowdNavEnv
from sgnav.envs.transforms import lidar_history
from sgnav.sim.config import CrowdNavConfig
from sgnav.sim.lidar import LidarConfig, beam_angles, cast_beams_torch, scan
from sgnav.sim.lidar_reference import scan_scene
from sgnav.sim.obstacles import ObstacleSet
from sgnav.sim.scenarios import ScenarioConfig
from sgnav.sim.sensor import SensorConfig

f64 = torch.float64
PILLAR = ((1.0, -0.5), (2.0, -0.5), (2.0, 0.5), (1.0, 0.5))
WALL = ((-3.0, 2.0), (3.0, 2.0))


def cast(cfg, heading, humans=(), radius=0.5, polygons=(), robot=(0.0, 0.0)):
    """One scan from ``robot`` facing ``heading`` (rad) among discs at ``humans`` and ``polygons``."""
    pos = torch.tensor([list(humans)], dtype=f64).reshape(1, len(humans), 2)
    edges = tuple(torch.from_numpy(e) for e in ObstacleSet(polygons).edges()) if polygons else None
    zero = torch.zeros(1, dtype=torch.long)
    return scan(cfg, torch.tensor([robot], dtype=f64), torch.tensor([heading], dtype=f64), pos,
                torch.full((1, len(humans)), radius, dtype=f64), edges, zero, zero)[0]  # fmt: skip


def test_beams_sit_at_the_centres_of_equal_bins():
    assert beam_angles(LidarConfig(beams=3, fov=math.pi / 2)).tolist() == pytest.approx([-math.pi / 6, 0, math.pi / 6])
    full = beam_angles(LidarConfig(beams=4))
    assert full.tolist() == pytest.approx([-3 * math.pi / 4, -math.pi / 4, math.pi / 4, 3 * math.pi / 4])


def test_a_beam_meets_the_near_side_of_a_disc():
    ahead = LidarConfig(beams=1, fov=0.1, range=8.0)
    assert cast(ahead, 0.0, [(3.0, 0.0)]).item() == pytest.approx(2.5)  # centre on the beam: 3 - r
    assert cast(ahead, 0.0, [(3.0, 0.3)]).item() == pytest.approx(3.0 - math.sqrt(0.5**2 - 0.3**2))
    assert cast(ahead, 0.0, [(3.0, 0.6)]).item() == 8.0  # passes 0.6 m from the centre: a miss
    assert cast(ahead, 0.0, [(-3.0, 0.0)]).item() == 8.0  # behind the robot
    assert cast(ahead, 0.0, [(0.2, 0.1)]).item() == 0.0  # the robot's centre inside the disc
    assert cast(ahead, 0.0, [(3.0, 0.0), (1.5, 0.0)], radius=0.25).item() == pytest.approx(1.25)  # the nearer
    assert cast(ahead, 0.0, [(9.0, 0.0)]).item() == 8.0  # beyond the range: no return


def test_beams_meet_walls_at_the_secant_distance():
    cfg = LidarConfig(beams=3, fov=math.pi / 2, range=10.0)
    ranges = cast(cfg, math.pi / 2, polygons=[WALL])  # facing +y, the wall y = 2 from x = -3 to 3
    assert ranges.tolist() == pytest.approx([2 / math.cos(math.pi / 6), 2.0, 2 / math.cos(math.pi / 6)])
    assert cast(cfg, -math.pi / 2, polygons=[WALL]).tolist() == [10.0] * 3  # facing away
    # the pillar's left face x = 1 ahead; the beams at +-30 deg reach y = +-0.577, past its 0.5 m half-width
    pillar = cast(cfg, 0.0, polygons=[PILLAR])
    assert pillar[1].item() == pytest.approx(1.0) and pillar[[0, 2]].tolist() == [10.0, 10.0]
    # a segment's end: a beam through (3, 2) exactly still hits it, one just past misses
    hit = cast(LidarConfig(beams=1, fov=1e-6), math.atan2(2.0, 3.0), polygons=[WALL])
    assert hit.item() == pytest.approx(math.hypot(3.0, 2.0))


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_the_batched_scan_matches_the_numpy_reference(seed):
    gen = np.random.default_rng(seed)
    b, n, cfg = 16, 6, LidarConfig(beams=72, range=6.0)
    polygons = [PILLAR, WALL, ((-2.0, -2.0), (-1.0, -3.0), (-0.5, -1.5))]
    starts, ends = ObstacleSet(polygons).edges()
    robot, heading = gen.uniform(-2, 2, (b, 2)), gen.uniform(-math.pi, math.pi, b)
    humans, radius = gen.uniform(-4, 4, (b, n, 2)), gen.uniform(0.2, 0.5, (b, n))
    step = torch.zeros(b, dtype=torch.long)
    got = scan(cfg, *(torch.from_numpy(a) for a in (robot, heading, humans, radius)),
               (torch.from_numpy(starts), torch.from_numpy(ends)), step, step)  # fmt: skip
    for i in range(b):
        ref = scan_scene(robot[i], heading[i], humans[i], radius[i], starts, ends, cfg.beams, cfg.fov, cfg.range)
        np.testing.assert_allclose(got[i].numpy(), ref, rtol=0, atol=1e-9)
    assert (got < cfg.range).any() and (got == cfg.range).any()
    # the tensor path (what runs off the CPU) casts as the compiled kernel does
    angle = torch.from_numpy(heading).unsqueeze(-1) + beam_angles(cfg)
    edges = (torch.from_numpy(starts), torch.from_numpy(ends))
    tensors = cast_beams_torch(
        torch.from_numpy(robot), angle, torch.from_numpy(humans), torch.from_numpy(radius), edges
    )
    np.testing.assert_allclose(tensors.clamp_max(cfg.range).numpy(), got.numpy(), rtol=0, atol=1e-9)


@pytest.mark.parametrize(("fov", "beams"), [(2 * math.pi, 360), (2 * math.pi, 7), (math.pi, 90), (5.5, 33), (0.3, 5)])
def test_the_kernel_tests_only_the_beams_an_object_spans_and_misses_no_hit(fov, beams):
    # Narrow and wide scans whose spans wrap past +-pi, robots inside a disc and on an edge: the compiled
    # kernel (each object against the beams of its angular span) finds what casting every beam does.
    gen = np.random.default_rng(beams)
    b, n = 400, 6
    polygons = [PILLAR, WALL, ((-2.0, -2.0), (-1.0, -3.0), (-0.5, -1.5)), ((2.0, -3.0), (3.0, 2.0))]
    starts, ends = ObstacleSet(polygons).edges()
    robot, heading = gen.uniform(-4, 4, (b, 2)), gen.uniform(-math.pi, math.pi, b)
    humans, radius = gen.uniform(-5, 5, (b, n, 2)), gen.uniform(0.2, 0.5, (b, n))
    humans[:40, 0] = robot[:40] + gen.uniform(-0.15, 0.15, (40, 2))  # inside a disc
    robot[40:60] = starts[0] + gen.uniform(0, 1, (20, 1)) * (ends[0] - starts[0])  # on an edge
    cfg = LidarConfig(beams=beams, fov=fov, range=20.0)
    zero = torch.zeros(b, dtype=torch.long)
    edges = (torch.from_numpy(starts), torch.from_numpy(ends))
    tensors = (torch.from_numpy(a) for a in (robot, heading, humans, radius))
    got = scan(cfg, *tensors, edges, zero, zero)
    angle = torch.from_numpy(heading).unsqueeze(-1) + beam_angles(cfg)
    want = cast_beams_torch(torch.from_numpy(robot), angle, torch.from_numpy(humans), torch.from_numpy(radius), edges)
    want = want.clamp_max(cfg.range)
    assert torch.equal(got == cfg.range, want == cfg.range) and (got == 0).any()
    torch.testing.assert_close(got, want, rtol=0, atol=1e-9)


def test_noise_has_its_spread_and_dropout_its_rate_and_no_return_stays_at_range():
    b, cfg = 200, LidarConfig(beams=360, range=10.0, noise=0.05, dropout=0.1)
    walls = tuple(torch.tensor(e, dtype=f64) for e in ([[5.0, -50.0]], [[5.0, 50.0]]))  # x = 5 m, long
    out = scan(cfg, torch.zeros(b, 2, dtype=f64), torch.zeros(b, dtype=f64), torch.zeros(b, 0, 2, dtype=f64),
               torch.zeros(b, 0, dtype=f64), walls, torch.arange(b), torch.full((b,), 3))  # fmt: skip
    one = torch.zeros(1)
    exact = scan(LidarConfig(beams=360, range=10.0), torch.zeros(1, 2, dtype=f64), torch.zeros(1, dtype=f64),
                 torch.zeros(1, 0, 2, dtype=f64), torch.zeros(1, 0, dtype=f64), walls, one, one)  # fmt: skip
    hits = (exact < 8.0).expand(b, -1)  # beams whose exact return is well inside the range
    dropped = hits & (out == 10.0)
    assert dropped.double().sum().item() / hits.sum().item() == pytest.approx(0.1, abs=0.01)
    err = (out - exact)[hits & ~dropped]
    assert err.std().item() == pytest.approx(0.05, rel=0.03) and abs(err.mean().item()) < 0.002
    assert (out[(exact == 10.0).expand(b, -1)] == 10.0).all()  # no return: no noise


def test_the_kernel_draws_the_noise_and_dropout_of_the_tensor_path():
    b, cfg = 64, LidarConfig(beams=120, range=6.0, noise=0.05, dropout=0.1)
    gen = np.random.default_rng(4)
    starts, ends = ObstacleSet([PILLAR, WALL]).edges()
    args = [torch.from_numpy(a) for a in (gen.uniform(-2, 2, (b, 2)), gen.uniform(-3, 3, b),
                                          gen.uniform(-4, 4, (b, 5, 2)), gen.uniform(0.2, 0.5, (b, 5)))]  # fmt: skip
    keys = (torch.arange(b) + 1000, torch.full((b,), 17))
    edges = (torch.from_numpy(starts), torch.from_numpy(ends))
    kernel = scan(cfg, *args, edges, *keys, compiled=True)
    tensors = scan(cfg, *args, edges, *keys, compiled=False)
    assert torch.equal(kernel == cfg.range, tensors == cfg.range) and (kernel < cfg.range).float().mean() > 0.2
    torch.testing.assert_close(kernel, tensors, rtol=0, atol=1e-9)


def test_draws_depend_on_the_seed_and_step_not_the_batch():
    cfg = CrowdNavConfig(
        scene=ScenarioConfig(obstacles=(PILLAR, WALL)),
        sensor=SensorConfig(lidar=LidarConfig(beams=90, range=8.0, noise=0.05, dropout=0.1)),
    )
    big = CrowdNavEnv(3, 5, seed=1000, config=cfg).reset()
    one = CrowdNavEnv(1, 5, seed=1001, config=cfg).reset()
    assert torch.equal(big["lidar"][1], one["lidar"][0]) and not torch.equal(big["lidar"][0], big["lidar"][1])


@pytest.mark.parametrize("backend", ["numba", "torch"])
def test_the_env_gives_the_scan_and_the_transform_stacks_it(backend):
    lidar = LidarConfig(beams=36, range=8.0)
    cfg = CrowdNavConfig(scene=ScenarioConfig(obstacles=(PILLAR,)), sensor=SensorConfig(lidar=lidar))
    env = CrowdNavEnv(2, 5, seed=1000, config=cfg, backend=backend)
    check_env_specs(env)
    td = env.rollout(3)
    assert td["next", "lidar"].shape == (2, 3, 36) and td["next", "lidar"].dtype == torch.float32
    assert ((td["next", "lidar"] >= 0) & (td["next", "lidar"] <= 8.0)).all()
    stacked = TransformedEnv(CrowdNavEnv(2, 5, seed=1000, config=cfg, backend=backend), lidar_history(4))
    check_env_specs(stacked)
    first = stacked.reset()
    assert first["lidar_history"].shape == (2, 4, 36)
    assert torch.equal(first["lidar_history"], first["lidar"].unsqueeze(1).expand(2, 4, 36))  # padded by repeats
    first["action"] = torch.zeros(2, dtype=torch.long)
    nxt = stacked.step(first)["next"]
    assert torch.equal(nxt["lidar_history"][:, -1], nxt["lidar"])
    assert torch.equal(nxt["lidar_history"][:, -2], first["lidar"])
    assert "lidar" not in CrowdNavEnv(2, 5).observation_spec.keys()


def test_lidar_config_refuses_nonsense():
    for bad, match in (({"beams": -1}, "beams"), ({"range": math.inf}, "range"), ({"dropout": 1.0}, "dropout"),
                       ({"fov": 7.0}, "fov"), ({"noise": -0.1}, "noise")):  # fmt: skip
        with pytest.raises(ValueError, match=match):
            LidarConfig(**bad)
    with pytest.raises(ValueError, match="frames"):
        lidar_history(0)
