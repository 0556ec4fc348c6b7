"""Interleaved rounds: a ratio of two workloads' rates does not see a change of machine speed between rounds."""

from __future__ import annotations

import pytest

from sgnav.bench_rounds import interleaved_rates, median_ratio, rate


class Machine:
    """A clock whose work costs ``slowdown(t)`` times more in some phases (s)."""

    def __init__(self, slowdown) -> None:
        self.t, self.slowdown, self.calls = 0.0, slowdown, []

    def clock(self) -> float:
        return self.t

    def workload(self, name: str, cost: float, things: int):
        def step() -> int:
            self.calls.append(name)
            self.t += cost * self.slowdown(self.t)
            return things

        return step


def test_rate_counts_things_per_second_of_the_clock():
    m = Machine(lambda t: 1.0)
    assert rate(m.workload("a", 1 / 8, 4), 1.0, m.clock) == 32.0  # 8 steps of 4 things in 1 s
    assert m.calls == ["a"] * 8


def test_a_phase_of_the_machine_moves_both_rates_of_a_round_and_not_their_ratio():
    # Costs of 1/128 s keep the clock exact. Each round takes 2 s of clock (1 s per workload, whatever the
    # speed), so a phase twice as slow from 2 s to 4 s is the second round.
    m = Machine(lambda t: 2.0 if 2.0 <= t < 4.0 else 1.0)
    work = {"env": (m.workload("env", 1 / 128, 100), 1.0), "ref": (m.workload("ref", 1 / 128, 1), 1.0)}
    got = interleaved_rates(work, 4, m.clock)
    assert got == {"env": [12800.0, 6400.0, 12800.0, 12800.0], "ref": [128.0, 64.0, 128.0, 128.0]}
    # Timed one after the other across the phase's edge, the two would read 6400 against 128 (50x); each
    # round's ratio, and so their median, is 100.
    assert median_ratio(got["env"], got["ref"]) == 100.0


def test_rounds_take_turns_in_reverse_order_every_other_round():
    m = Machine(lambda t: 1.0)
    work = {n: (m.workload(n, 1.0, 1), 0.5) for n in ("a", "b", "c")}
    interleaved_rates(work, 3, m.clock)
    assert m.calls == ["a", "b", "c", "c", "b", "a", "a", "b", "c"]


def test_bad_rounds_are_refused():
    with pytest.raises(ValueError, match="rounds must be >= 1"):
        interleaved_rates({}, 0)
    with pytest.raises(ValueError, match="same non-zero number of rounds"):
        median_ratio([1.0, 2.0], [1.0])
