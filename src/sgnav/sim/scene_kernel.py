"""CrowdNav's episode generators compiled with numba, one episode per seed, episodes in parallel.

CrowdSim re-seeds numpy's global Mersenne Twister with ``offset + case_index`` at every reset and
then rejection-samples the humans one after another. Here every episode runs that very loop on its
own MT19937 stream, seeded as ``numpy.random.RandomState(seed)`` seeds (``init_genrand``) and read as
its ``random_sample`` reads (53-bit doubles), so episode ``seed`` is the scene CrowdNav builds for that
seed, bit for bit, whatever the batch. ``sgnav.sim.scenarios.generate_scenes`` is the entry point.

The stream's functions, and the scenario modules' candidates that read it, are compiled without numba's
reference counting (``_nrt=False``: they allocate nothing): counting the state arrays in and out of every
call, once per 32-bit word, cost many times the generator's own work.
"""

from __future__ import annotations

import numba
import numpy as np

_N, _M = 624, 397
_MATRIX_A, _UPPER, _LOWER = np.uint32(0x9908B0DF), np.uint32(0x80000000), np.uint32(0x7FFFFFFF)

CIRCLE, SQUARE = 0, 1
"""Scenario codes of :func:`place_humans`."""


@numba.njit(cache=True, _nrt=False)
def _seed(mt: np.ndarray, seed: int) -> None:
    """MT19937's ``init_genrand``: what ``RandomState.seed(int)`` does; the next draw twists."""
    # The previous word stays in a register: reading it back from mt would wait on the store each time.
    prev = np.uint64(seed & 0xFFFFFFFF)
    mt[0] = np.uint32(prev)
    for i in range(1, _N):
        prev = (np.uint64(1812433253) * (prev ^ (prev >> np.uint64(30))) + np.uint64(i)) & np.uint64(0xFFFFFFFF)
        mt[i] = np.uint32(prev)


_BY_ARRAY_START = np.random.RandomState(19650218).get_state()[1].astype(np.uint32)
"""``init_by_array`` starts from ``init_genrand(19650218)`` whatever the key: numpy's state after
``RandomState(19650218)``, read once."""


@numba.njit(cache=True, _nrt=False)
def _seed_by_array(mt: np.ndarray, key: np.ndarray) -> None:
    """MT19937's ``init_by_array``: what ``RandomState.seed(array of uint32)`` does."""
    for i in range(_N):
        mt[i] = _BY_ARRAY_START[i]
    mask = np.uint64(0xFFFFFFFF)
    i, j = 1, 0
    prev = np.uint64(mt[0])
    for _ in range(max(_N, key.shape[0])):
        mixed = (np.uint64(mt[i]) ^ ((prev ^ (prev >> np.uint64(30))) * np.uint64(1664525))) & mask
        prev = (mixed + np.uint64(key[j]) + np.uint64(j)) & mask
        mt[i] = np.uint32(prev)
        i, j = i + 1, j + 1
        if i >= _N:
            mt[0] = mt[_N - 1]
            i = 1
        if j >= key.shape[0]:
            j = 0
    for _ in range(_N - 1):
        mixed = (np.uint64(mt[i]) ^ ((prev ^ (prev >> np.uint64(30))) * np.uint64(1566083941))) & mask
        prev = (mixed - np.uint64(i)) & mask
        mt[i] = np.uint32(prev)
        i += 1
        if i >= _N:
            mt[0] = mt[_N - 1]
            i = 1
    mt[0] = np.uint32(0x80000000)


@numba.njit(cache=True)
def salted_stream(seed, salt):
    """The MT19937 state of ``RandomState([seed, salt])`` and its read position, for :func:`uniform`."""
    mt = np.empty(_N, np.uint32)
    key = np.empty(2, np.uint32)
    key[0], key[1] = np.uint32(seed & 0xFFFFFFFF), np.uint32(salt & 0xFFFFFFFF)
    _seed_by_array(mt, key)
    return mt, np.full(1, _N, np.int64)


@numba.njit(cache=True, parallel=True)
def salted_uniforms(seeds, salt, out):
    """``out[e]`` = the first ``out.shape[1]`` draws of ``RandomState([seeds[e], salt]).random_sample()``."""
    for e in numba.prange(seeds.shape[0]):
        mt = np.empty(_N, np.uint32)
        at = np.full(1, _N, np.int64)
        key = np.empty(2, np.uint32)
        key[0], key[1] = np.uint32(seeds[e] & 0xFFFFFFFF), np.uint32(salt & 0xFFFFFFFF)
        _seed_by_array(mt, key)
        for c in range(out.shape[1]):
            out[e, c] = _uniform(mt, at)


@numba.njit(cache=True, _nrt=False, inline="always")
def _mix(upper, lower, far):
    y = (upper & _UPPER) | (lower & _LOWER)
    v = far ^ (y >> np.uint32(1))
    if y & np.uint32(1):
        v ^= _MATRIX_A
    return v


@numba.njit(cache=True, _nrt=False)
def _twist(mt: np.ndarray) -> None:
    # MT19937's three ranges (the reference's), without a modulo per word.
    for i in range(_N - _M):
        mt[i] = _mix(mt[i], mt[i + 1], mt[i + _M])
    for i in range(_N - _M, _N - 1):
        mt[i] = _mix(mt[i], mt[i + 1], mt[i + _M - _N])
    mt[_N - 1] = _mix(mt[_N - 1], mt[0], mt[_M - 1])


@numba.njit(cache=True, _nrt=False)
def _next32(mt: np.ndarray, pos: np.ndarray) -> np.uint32:
    if pos[0] >= _N:
        _twist(mt)
        pos[0] = 0
    y = mt[pos[0]]
    pos[0] += 1
    y ^= y >> np.uint32(11)
    y ^= (y << np.uint32(7)) & np.uint32(0x9D2C5680)
    y ^= (y << np.uint32(15)) & np.uint32(0xEFC60000)
    y ^= y >> np.uint32(18)
    return y


@numba.njit(cache=True, _nrt=False)
def _uniform(mt: np.ndarray, pos: np.ndarray) -> float:
    """``RandomState.random_sample()``: a 53-bit double in [0, 1)."""
    a = _next32(mt, pos) >> np.uint32(5)
    b = _next32(mt, pos) >> np.uint32(6)
    return (a * 67108864.0 + b) / 9007199254740992.0


uniform = _uniform
"""The next draw of a stream (``salted_stream``): a 53-bit double in [0, 1), as ``random_sample``."""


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
    for e in numba.prange(seeds.shape[0]):
        mt = np.empty(_N, np.uint32)
        at = np.full(1, _N, np.int64)
        _seed(mt, seeds[e])
        px_ = np.empty(num_humans + 1)
        py_ = np.empty(num_humans + 1)
        gx_ = np.empty(num_humans + 1)
        gy_ = np.empty(num_humans + 1)
        rad = np.empty(num_humans + 1)
        px_[0], py_[0], gx_[0], gy_[0], rad[0] = robot[0], robot[1], robot[2], robot[3], robot[4]
        failed[e] = 0
        for h in range(num_humans):
            k = h + 1
            if uniform:
                v_pref[e, h] = geometry[3] + (geometry[4] - geometry[3]) * _uniform(mt, at)
                radius[e, h] = geometry[5] + (geometry[6] - geometry[5]) * _uniform(mt, at)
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
