"""CrowdNav's episode generators compiled with numba, one episode per seed, episodes in parallel.

CrowdSim re-seeds numpy's global Mersenne Twister with ``offset + case_index`` at every reset and
then rejection-samples the humans one after another. Here every episode runs that very loop on its
own MT19937 stream, seeded as ``numpy.random.RandomState(seed)`` seeds (``init_genrand``) and read as
its ``random_sample`` reads (53-bit doubles), so episode ``seed`` is the scene CrowdNav builds for that
seed, bit for bit, whatever the batch. ``sgnav.sim.scenarios.generate_scenes`` is the entry point.

The streams of up to ``LANES`` episodes are seeded and first twisted together, word by lane, as SIMD
vectors (:func:`streams`); a later generation is twisted a word at a time as it is read. The stream's
readers, and the scenario modules' candidates that call them, are compiled without numba's reference
counting (``_nrt=False``: they allocate nothing), which counted the state arrays in and out of every
call, once per 32-bit word, at many times the generator's own cost.
"""

from __future__ import annotations

import numba
import numpy as np

_N, _M = 624, 397
_MATRIX_A, _UPPER, _LOWER = np.uint32(0x9908B0DF), np.uint32(0x80000000), np.uint32(0x7FFFFFFF)

CIRCLE, SQUARE = 0, 1
"""Scenario codes of :func:`place_humans`."""


LANES = 128
"""Streams seeded side by side in a block. Seeding one stream is a serial chain of 624 (``init_genrand``)
or 1247 (``init_by_array``) dependent multiplications; laid out word by lane, [624, LANES], the block's
streams take each step of their chains together as SIMD vectors."""


@numba.njit(cache=True, _nrt=False)
def _seed_lanes(mt: np.ndarray, key: np.ndarray) -> None:
    """MT19937's ``init_genrand`` (what ``RandomState.seed(int)`` does) of seed ``key[l]`` in every lane l
    of mt [N, L]."""
    for lane in range(mt.shape[1]):
        mt[0, lane] = key[lane]
    for i in range(1, _N):
        step = np.uint32(i)
        for lane in range(mt.shape[1]):
            prev = mt[i - 1, lane]
            mt[i, lane] = np.uint32(1812433253) * (prev ^ (prev >> np.uint32(30))) + step


_BY_ARRAY_START = np.random.RandomState(19650218).get_state()[1].astype(np.uint32)
"""``init_by_array`` starts from ``init_genrand(19650218)`` whatever the key: numpy's state after
``RandomState(19650218)``, read once."""


@numba.njit(cache=True, _nrt=False)
def _seed_by_array_lanes(mt: np.ndarray, key: np.ndarray, salt: int) -> None:
    """MT19937's ``init_by_array`` of the key [``key[l]``, ``salt``] (what ``RandomState([seed, salt])``
    does) in every lane l of mt [N, L]."""
    width = mt.shape[1]
    for i in range(_N):
        start = _BY_ARRAY_START[i]
        for lane in range(width):
            mt[i, lane] = start
    second = np.uint32((salt + 1) & 0xFFFFFFFF)  # init_by_array adds the key's word j and j
    # The chain's word i always follows word i - 1 (word 0 is a copy of word N - 1 after each wrap).
    i, j = 1, 0
    for _ in range(_N):
        for lane in range(width):
            prev = mt[i - 1, lane]
            mixed = mt[i, lane] ^ ((prev ^ (prev >> np.uint32(30))) * np.uint32(1664525))
            mt[i, lane] = mixed + (key[lane] if j == 0 else second)
        i, j = i + 1, 1 - j
        if i >= _N:
            for lane in range(width):
                mt[0, lane] = mt[_N - 1, lane]
            i = 1
    for _ in range(_N - 1):
        step = np.uint32(i)
        for lane in range(width):
            prev = mt[i - 1, lane]
            mt[i, lane] = (mt[i, lane] ^ ((prev ^ (prev >> np.uint32(30))) * np.uint32(1566083941))) - step
        i += 1
        if i >= _N:
            for lane in range(width):
                mt[0, lane] = mt[_N - 1, lane]
            i = 1
    for lane in range(width):
        mt[0, lane] = np.uint32(0x80000000)


UNSALTED = -1
"""The ``salt`` of :func:`streams` for CrowdNav's own ``RandomState(seed)``."""


@numba.njit(cache=True)
def streams(seeds, lo, salt):
    """The MT19937 streams of episodes ``seeds[lo : lo + L]`` (L = at most ``LANES``) and their read
    positions: (mt [N, L], at [L]); lane l reads with ``uniform(mt[:, l], at[l : l + 1])``. ``salt``
    ``UNSALTED``: ``RandomState(seed)``, CrowdNav's; else ``RandomState([seed, salt])``."""
    width = min(LANES, seeds.shape[0] - lo)
    key = np.empty(width, np.uint32)
    for lane in range(width):
        key[lane] = np.uint32(seeds[lo + lane] & 0xFFFFFFFF)
    seeded, mt = np.empty((_N, width), np.uint32), np.empty((_N, width), np.uint32)
    if salt == UNSALTED:
        _seed_lanes(seeded, key)
    else:
        _seed_by_array_lanes(seeded, key, salt)
    # The first draw would twist every lane: twist them together (the same words), as vectors.
    _twist_lanes(seeded, mt)
    return mt, np.zeros(mt.shape[1], np.int64)


@numba.njit(cache=True, parallel=True)
def salted_uniforms(seeds, salt, out):
    """``out[e]`` = the first ``out.shape[1]`` draws of ``RandomState([seeds[e], salt]).random_sample()``."""
    for block in numba.prange((seeds.shape[0] + LANES - 1) // LANES):
        lo = block * LANES
        mt, at = streams(seeds, lo, salt)
        for lane in range(mt.shape[1]):
            words, pos = mt[:, lane], at[lane : lane + 1]
            for c in range(out.shape[1]):
                out[lo + lane, c] = _uniform(words, pos)


@numba.njit(cache=True, _nrt=False, inline="always")
def _mix(upper, lower, far):
    y = (upper & _UPPER) | (lower & _LOWER)
    # MATRIX_A where y is odd, without a branch (so that the lanes' twist runs as vectors).
    return np.uint32(far ^ (y >> np.uint32(1)) ^ ((np.uint32(0) - (y & np.uint32(1))) & _MATRIX_A))


@numba.njit(cache=True, _nrt=False)
def _twist_lanes(old: np.ndarray, mt: np.ndarray) -> None:
    """MT19937's twist of every lane of ``old`` [N, L] into ``mt``, in its three ranges (the
    reference's, which twists in place: a word reads the words before it in their new state)."""
    # Each loop writes rows that no row it reads overlaps, over the whole loop: LLVM checks that before it
    # runs a loop's lanes as vectors (twisted in place, or the second range in one loop, they ran scalar).
    width = mt.shape[1]
    for i in range(_N - _M):
        for lane in range(width):
            mt[i, lane] = _mix(old[i, lane], old[i + 1, lane], old[i + _M, lane])
    for start, stop in ((_N - _M, 2 * (_N - _M)), (2 * (_N - _M), _N - 1)):
        for i in range(start, stop):
            for lane in range(width):
                mt[i, lane] = _mix(old[i, lane], old[i + 1, lane], mt[i + _M - _N, lane])
    for lane in range(width):
        mt[_N - 1, lane] = _mix(old[_N - 1, lane], mt[0, lane], mt[_M - 1, lane])


@numba.njit(cache=True, _nrt=False, inline="always")
def _next32(mt: np.ndarray, pos: np.ndarray) -> np.uint32:
    # pos < N: word pos of the twisted state (streams twists the first generation). Later generations are
    # twisted a word at a time, just before it is read (pos - N): words before it are then the new
    # generation's and the others the old one's, as in the reference's whole twist, so the words are
    # the same, and a scene that reads a few words of a generation does not twist all 624.
    p = pos[0]
    if p < _N:
        y = mt[p]
        pos[0] = p + 1
    else:
        i = p - _N if p < 2 * _N else 0
        if i < _N - _M:
            mt[i] = _mix(mt[i], mt[i + 1], mt[i + _M])
        elif i < _N - 1:
            mt[i] = _mix(mt[i], mt[i + 1], mt[i + _M - _N])
        else:
            mt[i] = _mix(mt[i], mt[0], mt[_M - 1])
        y = mt[i]
        pos[0] = _N + i + 1
    y ^= y >> np.uint32(11)
    y ^= (y << np.uint32(7)) & np.uint32(0x9D2C5680)
    y ^= (y << np.uint32(15)) & np.uint32(0xEFC60000)
    y ^= y >> np.uint32(18)
    return y


@numba.njit(cache=True, _nrt=False, inline="always")
def _uniform(mt: np.ndarray, pos: np.ndarray) -> float:
    """``RandomState.random_sample()``: a 53-bit double in [0, 1)."""
    a = _next32(mt, pos) >> np.uint32(5)
    b = _next32(mt, pos) >> np.uint32(6)
    return (a * 67108864.0 + b) / 9007199254740992.0


uniform = _uniform
"""The next draw of a stream (a lane of ``streams``): a 53-bit double in [0, 1), as ``random_sample``."""


@numba.njit(cache=True, _nrt=False, inline="always")
def draw_attributes(mt, at, ranges, v_pref, radius, e, h):
    """CrowdNav's ``randomize_attributes`` for human h of episode e, before it is placed: v_pref, then
    radius, uniform in (``ranges[0]``, ``ranges[1]``) and (``ranges[2]``, ``ranges[3]``) (m/s, m)."""
    v_pref[e, h] = ranges[0] + (ranges[1] - ranges[0]) * _uniform(mt, at)
    radius[e, h] = ranges[2] + (ranges[3] - ranges[2]) * _uniform(mt, at)


@numba.njit(cache=True, _nrt=False)
def clear_of(px, py, ax, ay, radius, k, r, discomfort) -> bool:
    """Whether (px, py) keeps CrowdNav's distance from the points a[0..k) of radii ``radius``."""
    for j in range(k):
        dx, dy = px - ax[j], py - ay[j]
        if np.sqrt(dx * dx + dy * dy) < r + radius[j] + discomfort:
            return False
    return True


@numba.njit(cache=True, parallel=True)
def place_humans(
    seeds, num_humans, scenario, uniform, v_pref, radius, robot, geometry, max_tries, pos, goal, failed
):  # fmt: skip
    """Place the humans of every episode; writes pos, goal [E, N, 2] and, in ``uniform`` mode, v_pref and
    radius [E, N] (else reads them). ``failed[e]`` = 1 + the human that could not be placed, or 0.

    robot: (start x, start y, goal x, goal y, radius); geometry: (circle_radius, square_width, discomfort,
    uniform v_pref low, high, uniform radius low, high).
    """
    circle_radius, width, discomfort = geometry[0], geometry[1], geometry[2]
    for block in numba.prange((seeds.shape[0] + LANES - 1) // LANES):
        lo = block * LANES
        streams_, ats = streams(seeds, lo, UNSALTED)
        px_ = np.empty(num_humans + 1)
        py_ = np.empty(num_humans + 1)
        gx_ = np.empty(num_humans + 1)
        gy_ = np.empty(num_humans + 1)
        rad = np.empty(num_humans + 1)
        for lane in range(streams_.shape[1]):
            e, mt, at = lo + lane, streams_[:, lane], ats[lane : lane + 1]
            px_[0], py_[0], gx_[0], gy_[0], rad[0] = robot[0], robot[1], robot[2], robot[3], robot[4]
            failed[e] = 0
            for h in range(num_humans):
                k = h + 1
                if uniform:
                    draw_attributes(mt, at, geometry[3:], v_pref, radius, e, h)
                r, v = radius[e, h], v_pref[e, h]
                placed = False
                if scenario == CIRCLE:
                    for _ in range(max_tries):
                        angle = _uniform(mt, at) * np.pi * 2
                        px = circle_radius * np.cos(angle) + (_uniform(mt, at) - 0.5) * v
                        py = circle_radius * np.sin(angle) + (_uniform(mt, at) - 0.5) * v
                        if clear_of(px, py, px_, py_, rad, k, r, discomfort) and clear_of(
                            px, py, gx_, gy_, rad, k, r, discomfort
                        ):
                            px_[k], py_[k], gx_[k], gy_[k] = px, py, -px, -py
                            placed = True
                            break
                else:
                    side = -1.0 if _uniform(mt, at) > 0.5 else 1.0
                    for _ in range(max_tries):
                        px = _uniform(mt, at) * width * 0.5 * side
                        py = (_uniform(mt, at) - 0.5) * width
                        if clear_of(px, py, px_, py_, rad, k, r, discomfort):
                            px_[k], py_[k] = px, py
                            placed = True
                            break
                    if placed:
                        placed = False
                        for _ in range(max_tries):
                            gx = _uniform(mt, at) * width * 0.5 * -side
                            gy = (_uniform(mt, at) - 0.5) * width
                            if clear_of(gx, gy, gx_, gy_, rad, k, r, discomfort):
                                gx_[k], gy_[k] = gx, gy
                                placed = True
                                break
                if not placed:
                    failed[e] = k
                    break
                rad[k] = r
                pos[e, h, 0], pos[e, h, 1], goal[e, h, 0], goal[e, h, 1] = px_[k], py_[k], gx_[k], gy_[k]
