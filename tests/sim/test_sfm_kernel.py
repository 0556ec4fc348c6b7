"""The compiled social force's memo: the forces of a pair share their transcendental calls, bit for bit."""

from __future__ import annotations

import numpy as np

from sgnav.sim.human_models import SfmConfig
from sgnav.sim.sfm_kernel import ATAN, ATAN_X, ATAN_Y, EXP_A, EXP_V, LAMBDA, MEMO, sfm_velocity

DT = 0.25


def velocities(pos, vel, goal, params, robot, memo=None, humans=None):
    """The new velocities [H, 2] of ``humans`` (default: all, in index order, as the step computes them),
    through one memo (``memo`` None: a fresh, empty memo for each human, so that nothing is read from it)."""
    n = pos.shape[0]
    radius, top = np.full((1, n), 0.3), np.full((1, n), 1.2)
    humans = range(n) if humans is None else humans
    out = np.empty((len(humans), 2))
    for row, i in enumerate(humans):
        m = np.full((n, n, MEMO), np.nan) if memo is None else memo
        out[row] = sfm_velocity(
            pos[None], vel[None], goal[None], radius, top, 0, i, np.ones(n, np.bool_), *robot, np.zeros((0, 2)),
            params[i], DT, m,
        )  # fmt: skip
    return out


def scene(rng, n):
    """Humans on a coarse lattice with velocities from a few values, zeros of both signs among them: pairs
    on one row or column, at rest, moving together or head on, where atan2's arguments are signed zeros."""
    pos = rng.integers(-3, 4, (n, 2)) * 0.5
    pos[: n // 2, 1] = 0.0  # half of them on one row
    vel = rng.choice([-0.5, -0.0, 0.0, 0.5, 1.0], (n, 2))
    goal = rng.uniform(-5, 5, (n, 2))
    return pos + rng.normal(0, 0.2, (n, 2)) * (rng.random((n, 1)) < 0.5), vel, goal


def test_the_memo_changes_no_force_by_a_bit():
    rng = np.random.default_rng(0)
    base = SfmConfig().params()
    for trial in range(300):
        n = int(rng.integers(2, 8))
        pos, vel, goal = scene(rng, n)
        params = np.tile(base, (n, 1))
        if trial % 3 == 0:  # some humans with their own lambda: their pairs' calls differ
            params[rng.random(n) < 0.5, LAMBDA] *= 1.5
        robot = (float(rng.uniform(-2, 2)), 0.0, -0.5, 0.0, bool(trial % 2))
        memo = np.full((n, n, MEMO), np.nan)
        with_memo = velocities(pos, vel, goal, params, robot, memo)
        without = velocities(pos, vel, goal, params, robot)
        # Bit for bit, the signs of zeros included.
        np.testing.assert_array_equal(with_memo.view(np.int64), without.view(np.int64))


def test_a_memo_value_is_read_only_beside_its_own_arguments():
    rng = np.random.default_rng(1)
    n = 5
    pos, vel, goal = scene(rng, n)
    params = np.tile(SfmConfig().params(), (n, 1))
    robot = (1.0, 0.0, -0.5, 0.0, True)
    last = [n - 1]  # the last human only reads: its forces from every earlier one

    def last_velocity(memo):
        return velocities(pos, vel, goal, params, robot, memo, last).view(np.int64)

    expected = velocities(pos, vel, goal, params, robot, humans=last).view(np.int64)
    memo = np.full((n, n, MEMO), np.nan)
    velocities(*scene(rng, n), params, robot, memo)  # another scene's calls
    np.testing.assert_array_equal(last_velocity(memo), expected)
    velocities(pos, vel, goal, params, robot, memo)  # now this scene's
    np.testing.assert_array_equal(last_velocity(memo), expected)
    # Beside one changed argument (atan2's y or x, either exponential's) a changed value is not read;
    # beside its own arguments it is.
    for argument, value in ((ATAN_Y, ATAN), (ATAN_X, ATAN), (EXP_V, EXP_V + 1), (EXP_A, EXP_A + 1)):
        changed = memo.copy()
        changed[..., [argument, value]] += 0.5
        np.testing.assert_array_equal(last_velocity(changed), expected)
    memo[..., [ATAN, EXP_V + 1, EXP_A + 1]] += 0.5
    assert not np.array_equal(last_velocity(memo), expected)
