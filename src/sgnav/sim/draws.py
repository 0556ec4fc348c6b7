"""Counter-based uniform draws: a pure function of (scenario seed, step, index, stream), so that what a
sensor reports of an episode is the same whatever the batch it runs in (SplitMix64's finaliser)."""

from __future__ import annotations

import torch
from torch import Tensor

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
    """Uniform draws in (0, 1) [B, count, streams], a pure function of (seed [B], step [B], index, stream)."""
    b = seed.shape[0]
    idx = torch.arange(count * streams, dtype=torch.int64, device=seed.device).reshape(1, count, streams)
    key = _splitmix(_splitmix(seed.to(torch.int64)) ^ step.to(torch.int64)).reshape(b, 1, 1)
    bits = _shift(_splitmix(key ^ _splitmix(idx)), 11)
    return (bits.double() + 0.5) * 2.0**-53
