"""Decoders that cannot be surprised: every decoder returns a valid message or raises Rejected with one
of REASONS, for mutated valid payloads and random buffers (hypothesis), and sgnav.bridge.fuzz counts so."""

from __future__ import annotations

import json
import random
import struct

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from sgnav.bridge.fuzz import DECODERS, MUTATIONS, check, fuzz, invalid, main, mutate, valid_payload
from sgnav.bridge.messages import (
    REASONS,
    CarState,
    Pose2D,
    Rejected,
    decode_pose,
    decode_state,
    encode_pose,
    encode_state,
)

SETTINGS = settings(max_examples=400, deadline=None, suppress_health_check=[HealthCheck.too_slow])


def outcome(kind: str, payload: bytes) -> None:
    """The property: a valid message, or Rejected with a known reason."""
    try:
        msg = DECODERS[kind](payload)
    except Rejected as e:
        assert e.reason in REASONS
        return
    assert invalid(kind, msg) is None, (kind, payload.hex(), msg)


@SETTINGS
@given(
    kind=st.sampled_from(sorted(DECODERS)),
    seed=st.integers(0, 2**32 - 1),
    edits=st.lists(st.tuples(st.integers(0, 10_000), st.integers(0, 255)), min_size=1, max_size=4),
    cut=st.integers(0, 10_000),
    tail=st.binary(max_size=16),
)
def test_mutated_valid_payloads_decode_or_are_rejected(kind, seed, edits, cut, tail):
    payload = bytearray(valid_payload(kind, random.Random(seed)))
    for at, octet in edits:
        payload[at % len(payload)] = octet
    outcome(kind, bytes(payload))
    outcome(kind, bytes(payload[: cut % len(payload)]))
    outcome(kind, bytes(payload) + tail)


@SETTINGS
@given(kind=st.sampled_from(sorted(DECODERS)), payload=st.binary(max_size=400))
def test_random_buffers_decode_or_are_rejected(kind, payload):
    outcome(kind, payload)


@SETTINGS
@given(
    kind=st.sampled_from(sorted(DECODERS)),
    little=st.sampled_from([b"\x00\x00", b"\x00\x01"]),
    body=st.binary(min_size=1, max_size=400),
)
def test_random_bodies_behind_a_valid_header_decode_or_are_rejected(kind, little, body):
    outcome(kind, little + b"\x00\x00" + body)


def test_the_overflows_found_by_mutation_are_rejected():
    # A quaternion component near 1e300 overflowed the norm's squares (OverflowError, not Rejected).
    pose = bytearray(encode_pose(Pose2D(1.0, 0.5, 0.5, 0.3)))
    qx = len(pose) - 32  # orientation x, y, z, w are the last 32 octets
    pose[qx : qx + 8] = struct.pack("<d", 1e300)
    with pytest.raises(Rejected, match="unit quaternion") as e:
        decode_pose(bytes(pose), None, "map")
    assert e.value.reason == "non_finite"
    # Finite body velocities near the float limit sum past it when rotated into the world frame.
    state = bytearray(encode_state(CarState("robot", 1.0, 0.0, 0.0, 0.0, 0.0, 0.5)))
    linear = len(state) - 288 - 48  # twist.linear, twist.angular, then the 36 covariance doubles
    state[linear : linear + 16] = struct.pack("<dd", 1.7e308, 1.7e308)
    with pytest.raises(Rejected, match="world_vy") as e:
        decode_state(bytes(state), None, "robot")
    assert e.value.reason == "non_finite"


def test_fuzz_counts_every_input_and_nothing_escapes():
    r = fuzz("pose", 400, seed=1)
    assert r["escaped"] == 0 and not r["escapes"]
    assert r["accepted"] + sum(r["rejected"].values()) == 400
    assert set(r["rejected"]) <= set(REASONS)
    assert {m: sum(c.values()) for m, c in r["by_mutation"].items()} == dict.fromkeys(MUTATIONS, 100)


def test_check_calls_an_unknown_exception_an_escape(monkeypatch):
    def broken(payload: bytes) -> object:
        raise OverflowError("boom")

    monkeypatch.setitem(DECODERS, "bool", broken)
    assert check("bool", b"") == "escaped:OverflowError"
    monkeypatch.setitem(DECODERS, "bool", lambda p: 1)
    assert check("bool", b"").startswith("escaped:invalid message")


def test_mutations_do_what_they_say():
    rng = random.Random(0)
    payload = bytes(range(40))
    assert len(mutate(payload, "truncate", rng)) < 40
    assert mutate(payload, "append", rng)[:40] == payload
    changed = mutate(payload, "octets", rng)
    assert len(changed) == 40 and sum(a != b for a, b in zip(changed, payload, strict=True)) <= 4
    with pytest.raises(ValueError, match="unknown mutation"):
        mutate(payload, "flip", rng)


def test_the_cli_writes_the_table_and_fails_on_an_escape(tmp_path):
    assert main(["--inputs", "40", "--jobs", "1", "--decoder", "bool", "--out", str(tmp_path)]) == 0
    results = json.loads((tmp_path / "fuzz.json").read_text())
    assert [r["decoder"] for r in results] == ["bool"] and results[0]["inputs"] == 40
    assert (tmp_path / "fuzz.md").read_text().splitlines()[2].startswith("| bool | 40 |")
