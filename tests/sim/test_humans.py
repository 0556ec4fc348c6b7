"""Diverse humans: deterministic per scenario seed, within their truncation, CrowdNav's uniform stream, and
the social force models' per-human parameters drawn from a stream of their own."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from sgnav.sim.hsfm_kernel import MASS, TAU
from sgnav.sim.human_models import HsfmConfig, HumanModelConfig, SfmConfig
from sgnav.sim.humans import (
    ATTRIBUTES,
    SALT,
    SPREAD_SALT,
    DiversityConfig,
    HsfmSpread,
    SfmSpread,
    TruncatedGaussian,
    truncated_gaussian,
)
from sgnav.sim.scenarios import ScenarioConfig, generate_scenes
from sgnav.sim.sfm_kernel import OBST, RELAX, SOCIAL


@pytest.mark.parametrize("scenario", ["circle_crossing", "square_crossing"])
@pytest.mark.parametrize("diversity", ["paper", "uniform"], indirect=True)
def test_scenario_k_is_the_same_whatever_the_batch(scenario, diversity):
    alone = generate_scenes(scenario, [1007], 5, diversity=diversity)
    batch = generate_scenes(scenario, range(1000, 1020), 5, diversity=diversity)
    np.testing.assert_array_equal(alone.human_pos[0], batch.human_pos[7])
    for name in ATTRIBUTES:
        np.testing.assert_array_equal(getattr(alone.attributes, name)[0], getattr(batch.attributes, name)[7])


def test_gaussian_draws_stay_in_their_truncation_and_follow_the_gaussian(paper_diversity):
    assert paper_diversity.mode == "gaussian"
    sc = generate_scenes("circle_crossing", range(3000), 5, diversity=paper_diversity)
    for name in ATTRIBUTES:
        dist, x = getattr(paper_diversity, name), getattr(sc.attributes, name)
        assert x.min() >= dist.low and x.max() <= dist.high
        # Truncation at ~2 std keeps the mean (symmetric bounds; 4 standard errors) and shrinks the std by ~12%.
        assert abs(x.mean() - dist.mean) < 4 * dist.std / np.sqrt(x.size), name
        assert 0.8 * dist.std < x.std() < dist.std, name


def test_gaussian_draws_come_from_the_salted_numpy_stream(paper_diversity):
    sc = generate_scenes("circle_crossing", [1000, 77], 5, diversity=paper_diversity)
    for row, seed in enumerate((1000, 77)):
        u = np.random.RandomState([seed, SALT]).random_sample(4 * 5).reshape(4, 5)
        for a, name in enumerate(ATTRIBUTES):
            expected = truncated_gaussian(u[a], getattr(paper_diversity, name))
            np.testing.assert_array_equal(getattr(sc.attributes, name)[row], expected)


def test_inverse_cdf_is_monotone_and_hits_the_bounds():
    dist = TruncatedGaussian(0.0, 1.0, -1.0, 2.0)
    u = np.linspace(0.0, 1.0, 101)
    x = truncated_gaussian(u, dist)
    assert np.all(np.diff(x) > 0)
    assert x[0] == pytest.approx(-1.0) and x[-1] == pytest.approx(2.0)
    assert truncated_gaussian(np.array([0.5]), TruncatedGaussian(0.0, 1.0, -3.0, 3.0))[0] == pytest.approx(0.0)


def test_uniform_mode_draws_crowdnavs_attributes_from_the_episode_stream():
    # CrowdNav: np.random.seed(seed), then human 1's sample_random_attributes comes first.
    sc = generate_scenes("circle_crossing", [1000], 5, diversity=DiversityConfig(mode="uniform"))
    rng = np.random.RandomState(1000)
    assert sc.attributes.v_pref[0, 0] == rng.uniform(0.5, 1.5)
    assert sc.attributes.radius[0, 0] == rng.uniform(0.3, 0.5)
    assert sc.attributes.v_pref.min() >= 0.5 and sc.attributes.v_pref.max() < 1.5
    assert sc.attributes.radius.min() >= 0.3 and sc.attributes.radius.max() < 0.5


@pytest.mark.parametrize("diversity", ["paper", "uniform"], indirect=True)
def test_placement_keeps_each_humans_own_radius_apart(diversity):
    cfg = ScenarioConfig()
    sc = generate_scenes("circle_crossing", range(200), 5, cfg, diversity)
    r = sc.attributes.radius
    for pts in (sc.human_pos, sc.human_goal):
        gap = np.linalg.norm(pts[:, :, None] - pts[:, None], axis=-1)
        need = r[:, :, None] + r[:, None] + cfg.discomfort_dist
        off_diagonal = ~np.eye(5, dtype=bool)
        assert (gap[:, off_diagonal] >= need[:, off_diagonal]).all()


def test_gaussian_draws_leave_crowdnavs_placement_stream_alone(paper_diversity):
    sc = generate_scenes("circle_crossing", [1000], 5, diversity=paper_diversity)
    rng = np.random.RandomState(1000)
    angle, noise_x, noise_y = rng.random_sample(3)
    v_pref = sc.attributes.v_pref[0, 0]
    # Human 1 is CrowdNav's first candidate (nothing to collide with but the robot), noise scaled by its v_pref.
    expected = (
        4 * np.array([np.cos(angle * 2 * np.pi), np.sin(angle * 2 * np.pi)])
        + (np.array([noise_x, noise_y]) - 0.5) * v_pref
    )
    np.testing.assert_allclose(sc.human_pos[0, 0], expected, rtol=0, atol=1e-12)


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"mode": "lognormal"}, "unknown diversity mode 'lognormal'"),
        ({"radius": TruncatedGaussian(0.3, 0.1, 0.0, 0.5)}, "radius must stay > 0"),
    ],
)
def test_bad_diversity_is_named(kwargs, message):
    with pytest.raises(ValueError, match=message):
        DiversityConfig(**kwargs)


def test_bad_gaussian_is_named():
    with pytest.raises(ValueError, match="low <= mean <= high"):
        TruncatedGaussian(1.0, 0.1, 1.5, 2.0)


MIXED = HumanModelConfig(model="mixture", mixture=(0.2, 0.4, 0.0, 0.0, 0.4))


@pytest.mark.parametrize("diversity", ["paper"], indirect=True)
def test_social_force_parameters_are_drawn_per_human_from_their_own_stream(diversity):
    seeds = range(1000, 1200)
    spread = generate_scenes("circle_crossing", seeds, 5, diversity=diversity, humans=MIXED)
    plain = generate_scenes("circle_crossing", seeds, 5, diversity=dataclasses.replace(
        diversity, sfm=SfmSpread(), hsfm=HsfmSpread()), humans=MIXED)  # fmt: skip
    # The spreads move no other draw: the paper's scenes stay as they were.
    np.testing.assert_array_equal(spread.human_pos, plain.human_pos)
    np.testing.assert_array_equal(spread.model, plain.model)
    for name in ATTRIBUTES:
        np.testing.assert_array_equal(getattr(spread.attributes, name), getattr(plain.attributes, name))
    # The first uniforms of RandomState([seed, SPREAD_SALT]) are relaxation_time's, one per human.
    u = np.random.RandomState([1003, SPREAD_SALT]).random_sample(5)
    np.testing.assert_allclose(spread.sfm_params[3, :, RELAX], truncated_gaussian(u, diversity.sfm.relaxation_time))
    for params, index, dist in (
        (spread.sfm_params, RELAX, diversity.sfm.relaxation_time),
        (spread.sfm_params, SOCIAL, diversity.sfm.social_factor),
        (spread.sfm_params, OBST, diversity.sfm.obstacle_factor),
        (spread.hsfm_params, MASS, diversity.hsfm.mass),
        (spread.hsfm_params, TAU, diversity.hsfm.tau),
    ):
        drawn = params[..., index]
        assert drawn.min() >= dist.low and drawn.max() <= dist.high and drawn.std() > dist.std / 2
    # Parameters nobody spreads are the model's for every human; scenario k is the same in any batch.
    np.testing.assert_array_equal(plain.sfm_params, np.broadcast_to(SfmConfig().params(), plain.sfm_params.shape))
    np.testing.assert_array_equal(plain.hsfm_params, np.broadcast_to(HsfmConfig().params(), plain.hsfm_params.shape))
    alone = generate_scenes("circle_crossing", [1007], 5, diversity=diversity, humans=MIXED)
    np.testing.assert_array_equal(alone.sfm_params[0], spread.sfm_params[7])
    np.testing.assert_array_equal(alone.hsfm_params[0], spread.hsfm_params[7])
    # ORCA humans carry no social force parameters at all.
    assert generate_scenes("circle_crossing", seeds, 5, diversity=diversity).sfm_params is None


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"mode": "none", "sfm": SfmSpread(relaxation_time=TruncatedGaussian(0.5, 0.1, 0.3, 0.7))},
         "sfm.relaxation_time is drawn in gaussian mode only"),
        ({"mode": "gaussian", "hsfm": HsfmSpread(tau=TruncatedGaussian(0.5, 0.3, 0.0, 1.0))},
         "hsfm.tau must stay > 0"),
        ({"mode": "gaussian", "sfm": SfmSpread(social_factor=TruncatedGaussian(0.0, 1.0, -1.0, 2.0))},
         "sfm.social_factor must stay >= 0"),
    ],
)  # fmt: skip
def test_bad_social_force_spreads_are_named(kwargs, message):
    with pytest.raises(ValueError, match=message):
        DiversityConfig(**kwargs)
