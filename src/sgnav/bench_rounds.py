"""Workloads timed in interleaved rounds, so that a ratio of two rates is measured under one machine speed.

A shared 2-core machine changes speed by tens of percent within minutes. Timed one after the other, a
workload and its reference can fall in different phases, and their ratio then measures the machine. Here
every workload is timed once per round, the workloads taking turns (in reverse order every other round,
so that a steady drift weighs on each alike), and a ratio is the median over the rounds of the ratio
within each round.
"""

from __future__ import annotations

import statistics
import time
from collections.abc import Callable, Mapping

Stepper = Callable[[], int]
"""One unit of a workload: runs it (an env step of the whole batch, a reference's scene step) and returns
how many of the counted things it did (env steps summed over the batch, scene steps)."""


def rate(step: Stepper, seconds: float, clock: Callable[[], float] = time.perf_counter) -> float:
    """Things done per second (of ``clock``) by calling ``step`` until ``seconds`` have passed."""
    done, start = 0, clock()
    while True:
        done += step()
        elapsed = clock() - start
        if elapsed >= seconds:
            return done / elapsed


def interleaved_rates(
    workloads: Mapping[str, tuple[Stepper, float]], rounds: int, clock: Callable[[], float] = time.perf_counter
) -> dict[str, list[float]]:
    """Each workload's rate (``rate``) in each of ``rounds`` rounds; ``workloads`` maps a name to its stepper
    and its seconds per round. Round r times them in the mapping's order for even r, reversed for odd r."""
    if rounds < 1:
        raise ValueError(f"rounds must be >= 1, got {rounds}")
    names = list(workloads)
    rates: dict[str, list[float]] = {name: [] for name in names}
    for r in range(rounds):
        for name in names if r % 2 == 0 else names[::-1]:
            step, seconds = workloads[name]
            rates[name].append(rate(step, seconds, clock))
    return rates


def median_ratio(numerator: list[float], denominator: list[float]) -> float:
    """The median over rounds of ``numerator[r] / denominator[r]`` (two workloads' rates of the same rounds)."""
    if len(numerator) != len(denominator) or not numerator:
        raise ValueError(f"need the same non-zero number of rounds, got {len(numerator)} and {len(denominator)}")
    return statistics.median(a / b for a, b in zip(numerator, denominator, strict=True))
