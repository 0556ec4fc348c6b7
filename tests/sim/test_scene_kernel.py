"""The compiled MT19937 streams against numpy's: seeded in blocks of lanes, read across generations."""

import numba
import numpy as np
import pytest

from sgnav.sim.scene_kernel import LANES, salted_uniforms, streams, uniform


@numba.njit
def _draws(seeds, salt, count):
    out = np.empty((seeds.shape[0], count))
    for lo in range(0, seeds.shape[0], LANES):
        mt, at = streams(seeds, lo, salt)
        for lane in range(mt.shape[1]):
            for c in range(count):
                out[lo + lane, c] = uniform(mt[:, lane], at[lane : lane + 1])
    return out


# 1500 draws are 3000 words: the first generation twisted with the block's, four more a word at a time.
SEEDS = np.array([0, 1, 7, 2000, 123_456, 2**31, 2**32 - 1] * 40, dtype=np.int64)  # 280: two blocks and a part


@pytest.mark.parametrize("salt", [0x5CE7E, 0])
def test_salted_streams_are_numpys_across_blocks_and_generations(salt):
    out = np.empty((SEEDS.size, 1500))
    salted_uniforms(SEEDS, salt, out)
    for e in (0, 6, LANES, SEEDS.size - 1):  # first and last lanes of the blocks
        np.testing.assert_array_equal(out[e], np.random.RandomState([SEEDS[e], salt]).random_sample(1500))


def test_crowdnav_streams_are_randomstate_of_the_seed():
    out = _draws(SEEDS, -1, 1500)
    for e in (0, 5, LANES + 1, SEEDS.size - 1):
        np.testing.assert_array_equal(out[e], np.random.RandomState(SEEDS[e]).random_sample(1500))


def test_a_lane_reads_the_same_whatever_its_block():
    alone = _draws(SEEDS[3:4], 0x5CE7E, 50)
    np.testing.assert_array_equal(_draws(SEEDS, 0x5CE7E, 50)[3], alone[0])
