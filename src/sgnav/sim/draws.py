"""Counter-based uniform draws: a pure function of (scenario seed, step, index, stream), so that what a
sensor reports of an episode is the same whatever the batch it runs in (SplitMix64's finaliser)."""

from __future__ import annotations

import math

import numba
import numpy as np
import torch
from torch import Tensor

from sgnav.sim.threads import on_threads, threads_for

# A launch over fewer episodes per thread costs more than it saves.
MIN_SCENES_PER_THREAD = 8
_MIX1 = 0xBF58476D1CE4E5B9 - (1 << 64)
_MIX2 = 0x94D049BB133111EB - (1 << 64)
_GOLDEN = 0x9E3779B97F4A7C15 - (1 << 64)


def _shift(x: Tensor, bits: int) -> Tensor:
    """Logical right shift of int64 bit patterns (torch shifts arithmetically)."""
    return (x >> bits) & ((1 << (64 - bits)) - 1)


def _splitmix(x: Tensor) -> Tensor:
    """SplitMix64's finaliser on int64 bit patterns (wrapping multiplication)."""
    x = x + _GOLDEN
    x = (x ^ _shift(x, 30)) * _MIX1
    x = (x ^ _shift(x, 27)) * _MIX2
    return x ^ _shift(x, 31)


def uniforms(seed: Tensor, step: Tensor, count: int, streams: int) -> Tensor:
    """Uniform draws in (0, 1) [B, count, streams], a pure function of (seed [B], step [B], index, stream);
    compiled on the CPU (:func:`_uniforms_kernel`, the same bits), tensor operations elsewhere."""
    b = seed.shape[0]
    if seed.device.type == "cpu":
        out = np.empty((b, count, streams))
        seeds, steps = (np.ascontiguousarray(t.to(torch.int64).numpy()) for t in (seed, step))
        on_threads(
            threads_for(b, MIN_SCENES_PER_THREAD), _uniforms_kernel, seeds.view(np.uint64), steps.view(np.uint64), out
        )
        return torch.from_numpy(out)
    return uniforms_tensor(seed, step, count, streams)


def normal_pair(u_radius: Tensor, u_angle: Tensor) -> tuple[Tensor, Tensor]:
    """Two independent standard normals from two uniforms in (0, 1) (Box-Muller), each of their shape."""
    r = torch.sqrt(-2 * torch.log(u_radius))
    return r * torch.cos(2 * math.pi * u_angle), r * torch.sin(2 * math.pi * u_angle)


def uniforms_tensor(seed: Tensor, step: Tensor, count: int, streams: int) -> Tensor:
    """:func:`uniforms` by tensor operations on any device (int64 bit patterns, wrapping)."""
    b = seed.shape[0]
    idx = torch.arange(count * streams, dtype=torch.int64, device=seed.device).reshape(1, count, streams)
    key = _splitmix(_splitmix(seed.to(torch.int64)) ^ step.to(torch.int64)).reshape(b, 1, 1)
    bits = _shift(_splitmix(key ^ _splitmix(idx)), 11)
    return (bits.double() + 0.5) * 2.0**-53


_U_GOLDEN, _U_MIX1, _U_MIX2 = (np.uint64(c & (2**64 - 1)) for c in (_GOLDEN, _MIX1, _MIX2))


@numba.njit(cache=True, _nrt=False, inline="always")
def _mix(x):
    # SplitMix64's finaliser on uint64 (numba wraps the multiplication as the tensor path does).
    x = x + _U_GOLDEN
    x = (x ^ (x >> np.uint64(30))) * _U_MIX1
    x = (x ^ (x >> np.uint64(27))) * _U_MIX2
    return x ^ (x >> np.uint64(31))


@numba.njit(cache=True, _nrt=False, inline="always")
def draw_key(seed, step):
    """The key of one (scenario seed, step) pair's draws, uint64 ``seed`` and ``step``."""
    return _mix(_mix(seed) ^ step)


@numba.njit(cache=True, _nrt=False, inline="always")
def draw(key, index):
    """Uniform draw ``index`` (uint64: item * streams + stream) in (0, 1) of a :func:`draw_key`."""
    bits = _mix(key ^ _mix(index)) >> np.uint64(11)
    return (np.float64(bits) + 0.5) * 2.0**-53


@numba.njit(cache=True, _nrt=False, parallel=True)
def _uniforms_kernel(seed, step, out):
    """``uniforms`` into ``out`` [B, count, streams] for uint64 ``seed``, ``step`` [B]."""
    count, streams = out.shape[1], out.shape[2]
    for b in numba.prange(out.shape[0]):
        key = draw_key(seed[b], step[b])
        for c in range(count):
            for s in range(streams):
                out[b, c, s] = draw(key, np.uint64(c * streams + s))
