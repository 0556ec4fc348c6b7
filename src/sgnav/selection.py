"""Which validated checkpoint a run keeps as best.pt: success first, then time to goal.

The rule, fixed before the runs it chose for (issue 29): among the validations whose success rate is
within ``margin`` of the best success rate so far, the one with the quickest mean time to goal (of exact
ties in time the more successful, then the latest). Success alone keeps safe, slow checkpoints (a run's
quicker late snapshots lose to an earlier one by a single episode of 1000); the margin (half a point by
default, 1.6 standard errors of a 99% rate on 1000 episodes) says how much safety a quicker checkpoint may
give up.

Since the best success rate only rises, a validation that falls out of the margin never comes back, and
one that another validation beats on both success and time can never be picked: training keeps the
checkpoints of :func:`candidates` only.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import NamedTuple


class Validation(NamedTuple):
    """One validation of a run: ``frames`` when it ran, ``success`` rate in [0, 1], mean ``time_to_goal``
    of the successful episodes in s (NaN when none succeeds)."""

    frames: int
    success: float
    time_to_goal: float


def _key(v: Validation, i: int) -> tuple[float, float, int]:
    """The rule's order among eligible validations: quickest, then most successful, then latest."""
    return (math.inf if math.isnan(v.time_to_goal) else v.time_to_goal, -v.success, -i)


def eligible(validations: Sequence[Validation], margin: float) -> list[int]:
    """Indices of the validations whose success is within ``margin`` of the best."""
    if margin < 0:
        raise ValueError(f"margin must be >= 0, got {margin}")
    if not validations:
        return []
    top = max(v.success for v in validations)
    return [i for i, v in enumerate(validations) if v.success >= top - margin]


def pick(validations: Sequence[Validation], margin: float) -> int:
    """Index of the validation the rule keeps: the quickest of :func:`eligible` (of equal times the more
    successful, then the latest)."""
    pool = eligible(validations, margin)
    if not pool:
        raise ValueError("no validations to choose from")
    return min(pool, key=lambda i: _key(validations[i], i))


def candidates(validations: Sequence[Validation], margin: float) -> list[int]:
    """Indices of the validations that :func:`pick` may return now or after any later validations: the
    eligible ones that no other one beats, that is, none at least as successful comes first in the rule's
    order (it stays eligible as long as they do, and is picked before them)."""
    pool = eligible(validations, margin)

    def beaten(i: int) -> bool:
        vi, ki = validations[i], _key(validations[i], i)
        return any(validations[j].success >= vi.success and _key(validations[j], j) < ki for j in pool if j != i)

    return [i for i in pool if not beaten(i)]
