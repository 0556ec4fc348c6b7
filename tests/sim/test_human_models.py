"""The human models: the social force model against pysocialforce on random scenes with obstacles, a
social force by hand, straight-line and standing humans, mixtures and reactivity drawn per episode from
the scenario seed, both simulator backends on mixed crowds, and each human's own social force parameters."""

from __future__ import annotations

import dataclasses
import importlib.util
import math

import numba
import numpy as np
import pytest
import torch

from sgnav.sim import human_models
from sgnav.sim.config import CrowdNavConfig
from sgnav.sim.crowd_sim import CrowdSim
from sgnav.sim.human_models import (
    LINEAR,
    MODELS,
    ORCA,
    SALT,
    SFM,
    STATIC,
    HsfmConfig,
    HumanModelConfig,
    SfmConfig,
    draw_models,
)
from sgnav.sim.humans import DiversityConfig, HsfmSpread, SfmSpread, TruncatedGaussian
from sgnav.sim.obstacles import ObstacleSet
from sgnav.sim.scenarios import ScenarioConfig, generate_scenes, with_walls
from sgnav.sim.scene_reference import SceneReference, import_pysocialforce
from sgnav.sim.sfm_kernel import MEMO, NONE, RELAX, _angle_between

if importlib.util.find_spec("pysocialforce") is None:
    pytest.skip("needs pysocialforce (the dev extra)", allow_module_level=True)
psf = import_pysocialforce()
F64 = torch.float64


def sim_with(n, obstacles=(), backend="numba", scenario="circle_crossing", envs=1, visible=False, **humans):
    scene = with_walls(scenario, ScenarioConfig(obstacles=obstacles, square_width=12.0))
    cfg = CrowdNavConfig(scene=scene, humans=HumanModelConfig(**humans))
    sim = CrowdSim(envs, n, scenario, robot_visible=visible, config=cfg, backend=backend)
    sim.reset_rows(torch.arange(envs), np.arange(1000, 1000 + envs))
    return sim


def random_polygons(rng):
    """A convex pillar, a thin wall (polygon) and a 2-vertex segment, placed at random."""
    cx, cy = rng.uniform(-2, 2, 2)
    pillar = [(cx - 0.4, cy - 0.3), (cx + 0.4, cy - 0.3), (cx + 0.2, cy + 0.5), (cx - 0.3, cy + 0.4)]
    wx = rng.uniform(-4, 4)
    # Edges of at least 1 / resolution: pysocialforce fails on shorter ones (no points: vstack of an empty line).
    wall = [(wx, -3.0), (wx + 0.15, -3.0), (wx + 0.15, -1.0), (wx, -1.0)]
    ax, ay, bx, by = rng.uniform(-5, 5, 4)
    return (tuple(pillar), tuple(wall), ((ax, ay), (bx, by)))


@pytest.mark.parametrize("backend", ["numba", "torch"])
@pytest.mark.parametrize("seed", range(4))
def test_sfm_matches_pysocialforce_on_random_scenes_with_obstacles(tmp_path, seed, backend):
    rng = np.random.default_rng(seed)
    n, dt, steps = int(rng.integers(2, 9)), 0.25, 60
    polygons = random_polygons(rng)
    sim = sim_with(n, polygons, backend, model="sfm")
    pos, goal = rng.uniform(-5, 5, (n, 2)), rng.uniform(-5, 5, (n, 2))
    top = rng.uniform(0.6, 1.4, n)
    heading = rng.uniform(0, 2 * np.pi, n)
    # pysocialforce's top speed is 1.3 x the first state's speed; ours is v_pref.
    vel = np.stack([np.cos(heading), np.sin(heading)], -1) * (top / 1.3)[:, None]
    radius = np.full(n, 0.35)  # pysocialforce's agent_radius, one for all
    sim.set_state(
        human_pos=torch.tensor(pos[None]), human_vel=torch.tensor(vel[None]), human_goal=torch.tensor(goal[None]),
        human_v_pref=torch.tensor(top[None]), human_radius=torch.tensor(radius[None]),
        robot_pos=torch.tensor([[50.0, 50.0]], dtype=F64),
    )  # fmt: skip
    # pysocialforce reads step_width from its config's root (its [scene] step_width is ignored).
    toml = tmp_path / "sfm.toml"
    toml.write_text(f"step_width = {dt}\n[scene]\nenable_group = false\n")
    starts, ends = ObstacleSet(polygons).edges()
    lines = [(a[0], b[0], a[1], b[1]) for a, b in zip(starts, ends, strict=True)]
    ref = psf.Simulator(np.concatenate([pos, vel, goal], 1), obstacles=lines, config_file=str(toml))
    worst = 0.0
    for _ in range(steps):
        sim.step(torch.zeros(1, 2, dtype=F64))
        ref.step_once()
        worst = max(worst, float(np.abs(sim.human_pos[0].numpy() - ref.peds.pos()).max()))
        worst = max(worst, float(np.abs(sim.human_vel[0].numpy() - ref.peds.vel()).max()))
    assert worst < 1e-12


@numba.njit
def _angles(v):
    unused = np.full(MEMO, np.nan)
    return np.array([_angle_between(v[k, 0], v[k, 1], v[k, 2], v[k, 3], unused, NONE) for k in range(v.shape[0])])


def test_the_interaction_angle_is_pysocialforces_difference_of_two_atan2():
    # Unit e and t in every pair of half-planes, on atan2's cut with either sign of zero included.
    rng = np.random.default_rng(0)
    v = rng.normal(size=(100_000, 4))
    v[:1000, 1], v[1000:2000, 3], v[2000:3000, 1], v[3000:4000, 3] = 0.0, -0.0, -0.0, 0.0
    v[:4000:2, [0, 2]] = -np.abs(v[:4000:2, [0, 2]])  # half of those on the cut's side (x < 0)
    v[:, :2] /= np.hypot(v[:, 0], v[:, 1])[:, None]
    v[:, 2:] /= np.hypot(v[:, 2], v[:, 3])[:, None]
    reference = np.arctan2(v[:, 3], v[:, 2]) - np.arctan2(v[:, 1], v[:, 0])
    np.testing.assert_allclose(_angles(v), reference, rtol=0, atol=2e-15)


def test_one_social_force_by_hand():
    # Two humans at rest 1 m apart on the x axis, goals straight up: e = (-1, 0), t = e, theta = 0.
    sim = sim_with(2, model="sfm")
    sim.set_state(
        human_pos=torch.tensor([[[0.0, 0.0], [1.0, 0.0]]], dtype=F64),
        human_vel=torch.zeros(1, 2, 2, dtype=F64),
        human_goal=torch.tensor([[[0.0, 10.0], [1.0, 10.0]]], dtype=F64),
        robot_pos=torch.tensor([[50.0, 50.0]], dtype=F64),
    )
    sim.step(torch.zeros(1, 2, dtype=F64))
    c, dt = SfmConfig(), 0.25
    b = c.gamma * 1.0
    push = c.social_factor * math.exp(-1.0 / b)  # f_v * t with theta = 0, no sideways force
    desired = 1.0 / c.relaxation_time  # towards (0, 1) at v_pref 1 from rest
    expected = np.array([[-push * dt, desired * dt], [push * dt, desired * dt]])
    np.testing.assert_allclose(sim.human_vel[0].numpy(), expected, rtol=1e-14)


@pytest.mark.parametrize("backend", ["numba", "torch"])
def test_linear_humans_walk_straight_and_stop_on_their_goal(backend):
    sim = sim_with(3, backend=backend, model="linear")
    start, goal = sim.human_pos.clone(), sim.human_goal.clone()
    for _ in range(40):
        sim.step(torch.zeros(1, 2, dtype=F64))
        # Every position lies on the segment from start to goal.
        along, off = goal - start, sim.human_pos - start
        cross = along[..., 0] * off[..., 1] - along[..., 1] * off[..., 0]
        assert float(cross.abs().max()) < 1e-9
    torch.testing.assert_close(sim.human_pos, goal, rtol=0, atol=1e-12)
    assert float(sim.human_vel.abs().max()) == 0.0


def test_static_humans_never_move_but_count_for_the_others():
    sim = sim_with(4, model="static", visible=True)
    start = sim.human_pos.clone()
    for _ in range(20):
        sim.step(torch.full((1, 2), 0.5, dtype=F64))
    torch.testing.assert_close(sim.human_pos, start, rtol=0, atol=0)


def test_mixtures_are_drawn_per_episode_from_the_scenario_seed():
    cfg = HumanModelConfig(model="mixture", mixture=(0.4, 0.3, 0.1, 0.1, 0.1), reactivity=0.25)
    model, sees = draw_models(np.arange(4000), 10, cfg)
    shares = np.bincount(model.reshape(-1), minlength=4) / model.size
    np.testing.assert_allclose(shares, cfg.mixture, atol=0.01)
    assert abs(sees.mean() - 0.25) < 0.01
    alone = draw_models(np.array([1234]), 10, cfg)
    np.testing.assert_array_equal(alone[0][0], model[1234])
    np.testing.assert_array_equal(alone[1][0], sees[1234])
    # A model of share 0 is never drawn; the scenes carry the draws.
    model, _ = draw_models(np.arange(2000), 6, HumanModelConfig(model="mixture", mixture=(0.7, 0.0, 0.3, 0.0, 0.0)))
    assert set(np.unique(model)) == {ORCA, LINEAR}
    scenes = generate_scenes("corridor", [7, 8], 5, with_walls("corridor", ScenarioConfig()), humans=cfg)
    np.testing.assert_array_equal(scenes.model, draw_models(np.array([7, 8]), 5, cfg)[0])


def test_model_draws_are_numpys_stream_and_a_sure_draw_reads_none(monkeypatch):
    # Human j's model reads uniform j of RandomState([seed, SALT]), whether it sees the robot uniform N + j.
    cfg = HumanModelConfig(model="mixture", mixture=(0.5, 0.5, 0.0, 0.0, 0.0), reactivity=0.3)
    model, sees = draw_models(np.array([5, 91]), 4, cfg)
    for row, seed in enumerate((5, 91)):
        u = np.random.RandomState([seed, SALT]).random_sample(8)
        np.testing.assert_array_equal(model[row], np.where(u[:4] < 0.5, ORCA, SFM))
        np.testing.assert_array_equal(sees[row], u[4:] < 0.3)

    # One model and a reactivity of 0 or 1 need no uniform: every human the same, and no stream is read.
    def no_stream(*_):
        raise AssertionError("draw_models read a stream it needs nothing from")

    monkeypatch.setattr(human_models, "salted_uniforms", no_stream)
    for reactivity in (0.0, 1.0):
        model, sees = draw_models(np.arange(50), 3, HumanModelConfig(model="linear", reactivity=reactivity))
        assert (model == LINEAR).all() and (sees == (reactivity == 1.0)).all()


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"model": "rvo"}, "unknown human model 'rvo'"),
        ({"model": "mixture", "mixture": (0.5, 0.4, 0.0, 0.0, 0.0)}, "summing to 1"),
        ({"mixture": (1.0, 0.0, 0.0)}, "one share >= 0 per model"),
        ({"reactivity": 1.5}, "reactivity must be a probability"),
    ],
)
def test_bad_human_model_configs_are_refused(kwargs, match):
    with pytest.raises(ValueError, match=match):
        HumanModelConfig(**kwargs)


def test_reactivity_zero_is_an_invisible_robot_and_one_a_visible_one():
    def run(visible, reactivity):
        sim = sim_with(5, visible=visible, envs=4, reactivity=reactivity)
        for _ in range(30):
            sim.step(torch.tensor([[0.0, 1.0]] * 4, dtype=F64))
        return sim.human_pos

    torch.testing.assert_close(run(True, 0.0), run(False, 1.0), rtol=0, atol=0)
    assert not torch.equal(run(True, 1.0), run(False, 1.0))
    half = run(True, 0.5)
    assert not torch.equal(half, run(True, 1.0)) and not torch.equal(half, run(False, 1.0))


def test_both_backends_agree_on_mixed_crowds_with_obstacles_and_partial_reactivity():
    pillar = ((-0.5, -0.5), (0.5, -0.5), (0.5, 0.5), (-0.5, 0.5))
    kw = {"model": "mixture", "mixture": (0.2, 0.2, 0.2, 0.2, 0.2), "reactivity": 0.5, "visible": True}
    sims = [sim_with(6, (pillar,), backend, "corridor", envs=8, **kw) for backend in ("numba", "torch")]
    models = sims[0].human_model
    assert set(models.unique().tolist()) == set(range(len(MODELS)))
    start = sims[0].human_pos.clone()
    for _ in range(60):
        for sim in sims:
            sim.step(torch.tensor([[0.0, 0.8]] * 8, dtype=F64))
    torch.testing.assert_close(sims[0].human_pos, sims[1].human_pos, rtol=0, atol=1e-9)
    still = models == STATIC
    torch.testing.assert_close(sims[0].human_pos[still], start[still], rtol=0, atol=0)
    assert float((sims[0].human_pos[models == SFM] - start[models == SFM]).abs().max()) > 0.5


def test_sfm_parameters_are_checked():
    with pytest.raises(ValueError, match="relaxation_time must be finite and > 0"):
        SfmConfig(relaxation_time=0.0)
    assert dataclasses.asdict(SfmConfig())["social_factor"] == 5.1


def hsfm_sim(positions, goals, headings, backend="numba", **hsfm):
    """One scene of headed social force humans at rest with the given headings (rad); robot far away."""
    n = len(positions)
    cfg = CrowdNavConfig(humans=HumanModelConfig(model="hsfm", hsfm=HsfmConfig(**hsfm)))
    sim = CrowdSim(1, n, config=cfg, backend=backend)
    sim.reset_rows(torch.arange(1), np.arange(1000, 1001))
    state = torch.zeros(1, n, 4, dtype=F64)
    state[0, :, 0] = torch.tensor(headings, dtype=F64)
    sim.set_state(
        human_pos=torch.tensor([positions], dtype=F64), human_goal=torch.tensor([goals], dtype=F64),
        human_vel=torch.zeros(1, n, 2, dtype=F64), human_hsfm=state, robot_pos=torch.tensor([[50.0, 50.0]], dtype=F64),
    )  # fmt: skip
    return sim


@pytest.mark.parametrize("backend", ["numba", "torch"])
def test_hsfm_a_lone_human_facing_its_goal_accelerates_as_euler_on_the_desired_force(backend):
    sim = hsfm_sim([(0.0, 0.0)], [(0.0, 10.0)], [math.pi / 2], backend)
    sim.step(torch.zeros(1, 2, dtype=F64))
    c = HsfmConfig()
    n, h = 25, 0.25 / 25  # 0.25 s in sub-steps of 0.01 s
    q = 1 - h / c.tau  # v_k = v_pref (1 - q^k) m/s, moving with the velocity before each sub-step
    travelled = h * (n - (1 - q**n) / (1 - q))
    np.testing.assert_allclose(sim.human_pos[0, 0].numpy(), [0.0, travelled], rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(sim.human_hsfm[0, 0, 2].item(), 1 - q**n, rtol=1e-12)  # forward velocity
    assert abs(sim.human_hsfm[0, 0, 1].item()) < 1e-12  # no turning


@pytest.mark.parametrize("backend", ["numba", "torch"])
def test_hsfm_a_human_facing_away_turns_before_it_walks(backend):
    # Facing +x with the goal straight up: one sub-step of 0.25 s.
    sim = hsfm_sim([(0.0, 0.0)], [(0.0, 10.0)], [0.0], backend, max_substep=0.25)
    sim.step(torch.zeros(1, 2, dtype=F64))
    c = HsfmConfig()
    force = c.mass * 1.0 / c.tau  # the desired force from rest, |f| (N), along +y
    omega = 0.25 * c.k_lambda * force * (math.pi / 2)  # -k_theta (theta - theta_0) / I, theta - theta_0 = -pi/2
    np.testing.assert_allclose(sim.human_hsfm[0, 0, 1].item(), omega, rtol=1e-12)
    assert float(sim.human_pos.abs().max()) == 0.0  # it had no velocity to move with
    # The force along the heading is zero (up to cos(pi/2)) and there is nothing to push it sideways.
    assert abs(sim.human_hsfm[0, 0, 2].item()) < 1e-12 and sim.human_hsfm[0, 0, 3].item() == 0.0


@pytest.mark.parametrize("backend", ["numba", "torch"])
def test_hsfm_a_neighbour_pushes_sideways_and_turns_the_heading(backend):
    # Human 0 faces its goal (+y); human 1 stands 1 m to its right (+x), out of contact (radii 0.3 m).
    sim = hsfm_sim([(0.0, 0.0), (1.0, 0.0)], [(0.0, 10.0), (1.0, -10.0)], [math.pi / 2, -math.pi / 2], backend,
                   max_substep=0.25)  # fmt: skip
    sim.step(torch.zeros(1, 2, dtype=F64))
    c, h = HsfmConfig(), 0.25
    push = c.a * math.exp((0.6 - 1.0) / c.b)  # Helbing's repulsion, towards -x
    desired = c.mass * 1.0 / c.tau  # towards +y
    inertia = c.mass * 0.3**2 / 2
    fx, fy = -push, desired
    turn = math.atan2(fy, fx) - math.pi / 2  # theta_0 - theta
    k_theta = inertia * c.k_lambda * math.hypot(fx, fy)
    expected = [
        math.pi / 2,  # the heading moves with the old angular rate (0)
        h * k_theta * turn / inertia,  # angular rate
        h * desired / c.mass,  # forward velocity: the force along the heading
        h * c.k_o * push / c.mass,  # sideways velocity: the push across the heading, +x to the left of +y is -x
    ]
    np.testing.assert_allclose(sim.human_hsfm[0, 0].numpy(), expected, rtol=1e-12)


def spread_config(scene=ScenarioConfig(), **humans):
    """env=paper-like humans whose social force parameters differ per human."""
    g = TruncatedGaussian
    diversity = DiversityConfig(
        mode="gaussian",
        sfm=SfmSpread(g(0.5, 0.1, 0.3, 0.7), g(5.1, 1.0, 3.1, 7.1), g(10.0, 2.0, 6.0, 14.0)),
        hsfm=HsfmSpread(g(75.0, 15.0, 45.0, 105.0), g(0.5, 0.1, 0.3, 0.7), g(2000.0, 400.0, 1200.0, 2800.0),
                        g(0.08, 0.016, 0.048, 0.112)),
    )  # fmt: skip
    return CrowdNavConfig(scene=scene, diversity=diversity, humans=HumanModelConfig(**humans))


@pytest.mark.parametrize("backend", ["numba", "torch"])
def test_each_sfm_human_relaxes_towards_its_goal_with_its_own_relaxation_time(backend):
    # Two humans at rest, 40 m apart (their social force is exp(-40 / 0.35)), each heading 10 m up.
    sim = CrowdSim(1, 2, config=spread_config(model="sfm"), backend=backend)
    sim.reset_rows(torch.arange(1), np.arange(1000, 1001))
    relax = sim.human_sfm_params[0, :, RELAX].clone()
    assert float((relax[0] - relax[1]).abs()) > 1e-3
    sim.set_state(
        human_pos=torch.tensor([[[-20.0, 0.0], [20.0, 0.0]]], dtype=F64),
        human_goal=torch.tensor([[[-20.0, 10.0], [20.0, 10.0]]], dtype=F64),
        human_vel=torch.zeros(1, 2, 2, dtype=F64), robot_pos=torch.tensor([[0.0, 50.0]], dtype=F64),
    )  # fmt: skip
    sim.step(torch.zeros(1, 2, dtype=F64))
    v_pref = sim.human_v_pref[0]
    expected = torch.minimum(0.25 * v_pref / relax, v_pref)  # one Euler step of the desired force, capped
    torch.testing.assert_close(sim.human_vel[0, :, 1], expected, rtol=1e-12, atol=1e-12)
    torch.testing.assert_close(sim.human_vel[0, :, 0], torch.zeros(2, dtype=F64), rtol=0, atol=1e-12)


@pytest.mark.parametrize("backend", ["numba", "torch"])
def test_each_hsfm_human_accelerates_with_its_own_tau(backend):
    cfg = spread_config(model="hsfm")
    sim = CrowdSim(1, 2, config=cfg, backend=backend)
    sim.reset_rows(torch.arange(1), np.arange(1000, 1001))
    tau = sim.human_hsfm_params[0, :, 1].clone()
    assert float((tau[0] - tau[1]).abs()) > 1e-3
    state = torch.zeros(1, 2, 4, dtype=F64)
    state[0, :, 0] = math.pi / 2
    sim.set_state(
        human_pos=torch.tensor([[[-20.0, 0.0], [20.0, 0.0]]], dtype=F64),
        human_goal=torch.tensor([[[-20.0, 10.0], [20.0, 10.0]]], dtype=F64),
        human_vel=torch.zeros(1, 2, 2, dtype=F64), human_hsfm=state, robot_pos=torch.tensor([[0.0, 50.0]], dtype=F64),
    )  # fmt: skip
    sim.step(torch.zeros(1, 2, dtype=F64))
    n, h = 25, 0.25 / 25
    v_pref = sim.human_v_pref[0]
    # Facing its goal, the forward speed follows v_k = v_pref (1 - q^k), q = 1 - h / tau (its own tau; the
    # mass cancels), until the cap at v_pref; 40 m apart, the other's repulsion is exp(-40 / b) of a.
    q = 1 - h / tau
    forward = torch.minimum(v_pref * (1 - q**n), v_pref)
    torch.testing.assert_close(sim.human_hsfm[0, :, 2], forward, rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("backend", ["numba", "torch"])
def test_a_spread_of_zero_width_is_the_models_global_value(backend):
    g = TruncatedGaussian
    one = DiversityConfig(mode="gaussian", sfm=SfmSpread(relaxation_time=g(0.8, 0.0, 0.8, 0.8)),
                          hsfm=HsfmSpread(tau=g(0.7, 0.0, 0.7, 0.7)))  # fmt: skip
    mixture = {"model": "mixture", "mixture": (0.2, 0.4, 0.0, 0.0, 0.4)}
    spread = CrowdNavConfig(diversity=one, humans=HumanModelConfig(**mixture))
    whole = CrowdNavConfig(diversity=DiversityConfig(mode="gaussian"), humans=HumanModelConfig(
        **mixture, sfm=SfmConfig(relaxation_time=0.8), hsfm=HsfmConfig(tau=0.7)))  # fmt: skip
    sims = [CrowdSim(4, 6, config=c, robot_visible=True, backend=backend) for c in (spread, whole)]
    for sim in sims:
        sim.reset_rows(torch.arange(4), np.arange(1000, 1004))
        for _ in range(20):
            sim.step(torch.tensor([[0.0, 0.8]] * 4, dtype=F64))
    torch.testing.assert_close(sims[0].human_pos, sims[1].human_pos, rtol=0, atol=0)


def test_both_backends_agree_on_humans_with_their_own_parameters():
    pillar = ((-0.5, -0.5), (0.5, -0.5), (0.5, 0.5), (-0.5, 0.5))
    cfg = spread_config(ScenarioConfig(obstacles=(pillar,)), model="mixture", mixture=(0.2, 0.4, 0.0, 0.0, 0.4))
    sims = [CrowdSim(8, 6, robot_visible=True, config=cfg, backend=backend) for backend in ("numba", "torch")]
    for sim in sims:
        sim.reset_rows(torch.arange(8), np.arange(1000, 1008))
        for _ in range(60):
            sim.step(torch.tensor([[0.0, 0.8]] * 8, dtype=F64))
    torch.testing.assert_close(sims[0].human_pos, sims[1].human_pos, rtol=0, atol=1e-9)
    assert float(sims[0].human_sfm_params[..., RELAX].std()) > 0.05


def test_pysocialforce_reference_refuses_per_human_parameters():
    with pytest.raises(ValueError, match="one set of parameters for every human"):
        SceneReference("circle_crossing", 5, spread_config(model="sfm"))
