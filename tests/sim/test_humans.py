"""Diverse humans: deterministic per scenario seed, within their truncation, CrowdNav's uniform stream."""

from __future__ import annotations

import numpy as np
import pytest

from sgnav.sim.humans import ATTRIBUTES, SALT, DiversityConfig, TruncatedGaussian, truncated_gaussian
from sgnav.sim.scenarios import ScenarioConfig, generate_scenes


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
