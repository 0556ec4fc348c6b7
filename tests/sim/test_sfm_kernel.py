"""The compiled social force's memo: the forces of a pair share their transcendental calls, bit for bit."""

from __future__ import annotations

import numpy as np

from sgnav.sim.human_models import SfmConfig
from sgnav.sim.sfm_kernel import LAMBDA, MEMO, sfm_velocity

DT = 0.25


def velocities(pos, vel, goal, params, robot, memo=None):
    """Every human's new velocity [N, 2], in index order as the step computes them, through one memo
    (``memo`` None: a fresh, empty memo for each human, so that nothing is read from it)."""
    n = pos.shape[0]
    shared = memo is not None
    radius, top = np.full((1, n), 0.3), np.full((1, n), 1.2)
    out = np.empty((n, 2))
    for i in range(n):
        m = memo if shared else np.full((n + 1, n + 1, MEMO), np.nan)
        out[i] = sfm_velocity(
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
    shared_keys = 0
    for trial in range(300):
        n = int(rng.integers(2, 8))
        pos, vel, goal = scene(rng, n)
        params = np.tile(base, (n, 1))
        if trial % 3 == 0:  # some humans with their own lambda: their pairs' calls differ
            params[rng.random(n) < 0.5, LAMBDA] *= 1.5
        robot = (float(rng.uniform(-2, 2)), 0.0, -0.5, 0.0, bool(trial % 2))
        memo = np.full((n + 1, n + 1, MEMO), np.nan)
        with_memo = velocities(pos, vel, goal, params, robot, memo)
        without = velocities(pos, vel, goal, params, robot)
        # Bit for bit, the signs of zeros included.
        np.testing.assert_array_equal(with_memo.view(np.int64), without.view(np.int64))
        i, j = np.triu_indices(n, 1)
        shared_keys += int(np.sum(np.all(memo[i, j, :2] == memo[j, i, :2], axis=-1) & (memo[i, j, 0] != 0)))
    # The premise of the memo: most pairs' two forces take atan2 of the same arguments.
    assert shared_keys > 1000


def test_a_memo_value_is_read_only_beside_its_own_arguments():
    rng = np.random.default_rng(1)
    n = 5
    pos, vel, goal = scene(rng, n)
    params = np.tile(SfmConfig().params(), (n, 1))
    robot = (1.0, 0.0, -0.5, 0.0, True)
    expected = velocities(pos, vel, goal, params, robot).view(np.int64)
    memo = np.full((n + 1, n + 1, MEMO), np.nan)
    velocities(*scene(rng, n), params, robot, memo)  # another scene's calls left in it
    np.testing.assert_array_equal(velocities(pos, vel, goal, params, robot, memo).view(np.int64), expected)
    # Now it holds this scene's calls. Beside one changed argument (atan2's y or x, either exponential's
    # argument) a changed value is not read; beside its own arguments it is.
    for argument, value in ((0, 2), (1, 2), (3, 4), (5, 6)):
        changed = memo.copy()
        changed[..., [argument, value]] += 0.5
        np.testing.assert_array_equal(velocities(pos, vel, goal, params, robot, changed).view(np.int64), expected)
    memo[..., [2, 4, 6]] += 0.5
    assert not np.array_equal(velocities(pos, vel, goal, params, robot, memo).view(np.int64), expected)
