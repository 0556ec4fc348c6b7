"""Safety functions driven by a fake clock."""

from __future__ import annotations

import math

import pytest

from sgnav.bridge.safety import CarSafety, EStop, SafetyConfig, clamp_speed, is_fresh, limit_accel

DT = 0.05  # output period of the tests (s)


def live(cfg: SafetyConfig | None = None, **kw) -> CarSafety:
    """A car with fresh state and heartbeat at t=0."""
    car = CarSafety(cfg or SafetyConfig(), **kw)
    car.on_own_state(0.0)
    car.on_heartbeat(0.0)
    return car


def run(car: CarSafety, t0: float, t1: float, feed=()) -> list[tuple[float, tuple[float, float]]]:
    """Outputs every DT from t0 to t1, refreshing the inputs named in ``feed`` each tick."""
    out = []
    for k in range(round((t1 - t0) / DT) + 1):
        t = t0 + k * DT
        if "state" in feed:
            car.on_own_state(t)
        if "heartbeat" in feed:
            car.on_heartbeat(t)
        if "command" in feed:
            car.on_command(1.0, 0.0, t)
        out.append((t, car.output(t)))
    return out


def test_clamp_keeps_direction_and_zeroes_non_finite():
    assert clamp_speed(3.0, 4.0, 1.5) == pytest.approx((0.9, 1.2))
    assert clamp_speed(0.3, -0.4, 1.5) == (0.3, -0.4)
    assert clamp_speed(math.nan, 0.0, 1.5) == (0.0, 0.0)
    assert clamp_speed(math.inf, 0.0, 1.5) == (0.0, 0.0)


def test_accel_limit_moves_at_most_max_accel_dt():
    assert limit_accel((0.0, 0.0), (1.0, 0.0), 4.0, 0.05) == pytest.approx((0.2, 0.0))
    assert limit_accel((0.0, 0.0), (0.1, 0.0), 4.0, 0.05) == (0.1, 0.0)
    assert is_fresh(1.0, 1.59, 0.6) and not is_fresh(1.0, 1.61, 0.6) and not is_fresh(None, 0.0, 1.0)


def test_command_watchdog_decelerates_to_zero_and_streams_zeros():
    car = live(SafetyConfig(cmd_timeout=0.625))  # no float ties with the 0.05 s ticks
    out = run(car, 0.0, 1.0, feed=("state", "heartbeat", "command"))
    assert out[-1][1] == pytest.approx((1.0, 0.0))  # reached after 1.0 / (4 m/s^2) = 0.25 s
    assert out[5][1][0] == pytest.approx(1.0)
    out = run(car, 1.0 + DT, 3.0, feed=("state", "heartbeat"))
    speeds = {round(t, 2): v[0] for t, v in out}
    # Last command at 1.0 s; braking from 1 m/s at 4 m/s^2 takes 0.25 s, so it starts once the
    # command is older than 0.625 - 0.25 s, and the car stands still before the command is 0.625 s old.
    assert speeds[1.35] == pytest.approx(1.0)
    assert [speeds[t] for t in (1.4, 1.45, 1.5, 1.55)] == pytest.approx([0.8, 0.6, 0.4, 0.2])
    assert speeds[1.6] == 0.0 and all(v == (0.0, 0.0) for t, v in out if t >= 1.6)
    assert car.stops == {"no_command": 1} and car.reason == "no_command"


def test_stale_states_heartbeat_and_estop_stop_at_once():
    car = live(needs_neighbours=True)
    car.on_neighbour_state("car_1", 0.0)
    car.on_command(1.0, 0.0, 0.0)
    run(car, 0.0, 0.2, feed=("heartbeat", "command"))
    assert car.output(0.29)[0] > 0  # own state 0.29 s old: still fresh
    assert car.output(0.35) == (0.0, 0.0) and car.reason == "own_state_stale"

    car = live(needs_neighbours=True)
    car.on_neighbour_state("car_1", 0.0)
    out = run(car, 0.0, 1.0, feed=("state", "heartbeat", "command"))
    speeds = {round(t, 2): v for t, v in out}
    assert speeds[0.7][0] > 0 and speeds[0.8] == (0.0, 0.0)
    assert car.reason == "neighbour_stale"

    car = live()
    run(car, 0.0, 0.4, feed=("state", "command"))
    assert car.output(0.55) == (0.0, 0.0) and car.reason == "heartbeat"


def test_estop_latches_and_release_needs_zero_command():
    car = live()
    run(car, 0.0, 0.5, feed=("state", "heartbeat", "command"))
    assert car.on_estop(fleet=True, value=True, now=0.5)
    assert car.output(0.55) == (0.0, 0.0) and car.reason == "estop"
    out = run(car, 0.55, 1.0, feed=("state", "heartbeat", "command"))
    assert all(v == (0.0, 0.0) for _, v in out)  # commands do not release it
    assert not car.on_estop(fleet=True, value=False, now=1.0)  # refused: a 1 m/s command is in force
    car.on_command(0.0, 0.0, 1.0)
    assert car.on_estop(fleet=True, value=False, now=1.0)
    assert car.output(1.05) == (0.0, 0.0)
    car.on_command(1.0, 0.0, 1.05)
    assert car.output(1.1)[0] == pytest.approx(0.2)  # resumes under the acceleration limit
    latch = EStop()
    latch.set(fleet=False, value=True, commanded_speed=0.0)
    latch.set(fleet=True, value=False, commanded_speed=0.0)
    assert latch.engaged  # releasing the fleet e-stop leaves the car's own latched


def test_a_node_commands_zero_for_the_hold_after_a_release():
    car = live(SafetyConfig(heartbeat_timeout=None, release_hold=0.25))
    run(car, 0.0, 0.5, feed=("state", "command"))
    car.on_estop(fleet=True, value=True, now=0.5)
    run(car, 0.55, 0.95, feed=("state",))
    car.on_command(0.0, 0.0, 1.0)  # what the car node does on a release: it starts from standstill
    assert car.on_estop(fleet=True, value=False, now=1.0)
    out = run(car, 1.0, 1.2, feed=("state", "command"))
    assert all(v == (0.0, 0.0) for _, v in out) and car.reason == "estop_release_hold"
    assert car.next_deadline(1.2) == 1.25  # before the own state's 1.5 s
    assert car.stop_reason(1.25) is None  # the hold is over at its end
    car.on_command(1.0, 0.0, 1.25)
    assert car.output(1.25)[0] == pytest.approx(0.2)  # resumes under the acceleration limit


def test_next_deadline_is_the_first_timeout_or_the_braking_start():
    car = live(needs_neighbours=True)  # own state and heartbeat at 0: stale after 0.3 and 0.5 s
    car.on_neighbour_state("car_1", 0.1)  # stale after 0.85 s
    assert car.next_deadline(0.0) == pytest.approx(0.3)
    car.on_own_state(0.25)
    assert car.next_deadline(0.25) == pytest.approx(0.5)
    assert car.next_deadline(0.6) == pytest.approx(0.85)  # the own state's and the heartbeat's have passed
    assert car.next_deadline(0.9) is None

    car = live(SafetyConfig(cmd_timeout=0.625, heartbeat_timeout=None))
    run(car, 0.0, 1.0, feed=("state", "command"))  # at 1 m/s, last command at 1.0 s
    run(car, 1.05, 1.35, feed=("state",))
    # Braking from 1 m/s at 4 m/s^2 must start at 1.625 - 0.25 s, before the own state's 1.65 s.
    assert car.next_deadline(1.35) == pytest.approx(1.375)
    assert car.output(1.375) == pytest.approx((0.9, 0.0))  # 25 ms of braking since the last output
    assert car.next_deadline(1.375) == pytest.approx(1.625)  # braking: next, standstill is due
    assert car.output(1.625) == (0.0, 0.0) and car.reason == "no_command"  # at the deadline, from 0.9 m/s


def test_braking_once_begun_goes_on_until_a_new_command():
    car = live(SafetyConfig(heartbeat_timeout=None))  # cmd_timeout 0.6, 4 m/s^2
    run(car, 0.0, 0.5, feed=("state", "command"))  # 1 m/s, last command at 0.5 s
    car.on_own_state(0.8)
    assert car.output(0.86) == pytest.approx((0.0, 0.0))  # braking must start at 0.85: 0.36 s since 0.5
    # At standstill braking "would start" only at 1.1 s; the old command must not drive the car again.
    assert car.output(0.9) == (0.0, 0.0) and car.reason == "no_command"
    car.on_command(1.0, 0.0, 0.95)
    assert car.output(1.0)[0] == pytest.approx(0.4)  # a new command drives it (0.1 s at 4 m/s^2)


def test_config_validation():
    with pytest.raises(ValueError, match="max_speed"):
        SafetyConfig(max_speed=0)
    with pytest.raises(ValueError, match="heartbeat_timeout"):
        SafetyConfig(heartbeat_timeout=-1)
    with pytest.raises(ValueError, match="release_hold"):
        SafetyConfig(release_hold=-0.1)
    assert SafetyConfig(heartbeat_timeout=None).heartbeat_timeout is None
