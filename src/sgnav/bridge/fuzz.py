"""Fuzzing the bridge's decoders (the seven message types and the rmw_zenoh attachment): valid payloads
with 1-4 octets changed, cut short or with octets appended, and random buffers. Every decoder must return
a valid message or raise :class:`Rejected` with one of :data:`~sgnav.bridge.messages.REASONS`; anything
else (another exception, or a message with a non-finite number, a yaw outside [-pi, pi], a negative stamp,
an attachment out of its ranges, a status of another node or level, attention weights that are not a
distribution's share) is an escape.

    python -m sgnav.bridge.fuzz --inputs 1000000 --out experiments/results/fuzz     (make fuzz)
"""

from __future__ import annotations

import argparse
import json
import logging
import math
import random
import time
from collections import Counter
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

from sgnav.bridge.messages import (
    REASONS,
    STATUS_LEVELS,
    CarState,
    NodeStatus,
    Pose2D,
    Rejected,
    VelocityCommand,
    decode_attention,
    decode_bool,
    decode_command,
    decode_pose,
    decode_state,
    decode_status,
    decode_twist,
    encode_attention,
    encode_bool,
    encode_command,
    encode_pose,
    encode_state,
    encode_status,
    encode_twist,
)
from sgnav.bridge.rmw_zenoh import GID_SIZE, Attachment, decode_attachment

log = logging.getLogger("sgnav.bridge")

CAR = "robot"
HUMANS = 5
MUTATIONS = ("octets", "truncate", "append", "random")
DECODERS: dict[str, Callable[[bytes], object]] = {
    "state": lambda p: decode_state(p, None, CAR),
    "command": lambda p: decode_command(p, None, CAR),
    "twist": lambda p: decode_twist(p, None),
    "pose": lambda p: decode_pose(p, None, "map"),
    "bool": lambda p: decode_bool(p, None),
    "status": lambda p: decode_status(p, None, CAR),
    "attention": lambda p: decode_attention(p, None, HUMANS),
    "attachment": decode_attachment,
}
"""Each decoder as a subscriber calls it (the encoding unchecked, so that only the bytes are under test)."""


def _number(rng: random.Random) -> float:
    """Ordinary values mostly, and the extremes a sender's bug produces."""
    return rng.choice((rng.uniform(-10.0, 10.0), rng.uniform(-1e6, 1e6), 0.0, rng.choice((1e300, -1e300, 5e-324))))


def valid_payload(kind: str, rng: random.Random) -> bytes:
    """A payload ``DECODERS[kind]`` accepts, in either byte order."""
    little, stamp, yaw = rng.random() < 0.5, rng.uniform(0.0, 2e9), rng.uniform(-math.pi, math.pi)
    if kind == "state":
        state = CarState(CAR, stamp, _number(rng), _number(rng), rng.uniform(-2, 2), rng.uniform(-2, 2), yaw)
        return encode_state(state, little_endian=little)
    if kind == "command":
        return encode_command(VelocityCommand(CAR, stamp, _number(rng), _number(rng)), little_endian=little)
    if kind == "twist":
        return encode_twist(_number(rng), _number(rng), little_endian=little)
    if kind == "pose":
        return encode_pose(Pose2D(stamp, _number(rng), _number(rng), yaw), little_endian=little)
    if kind == "bool":
        return encode_bool(rng.random() < 0.5, little_endian=little)
    if kind == "status":
        values = {f"counters.rejected_{r}": str(rng.randint(0, 10**6)) for r in rng.sample(REASONS, rng.randint(0, 4))}
        status = NodeStatus(CAR, rng.choice(STATUS_LEVELS), rng.choice(("", "no_command", "estop")), values)
        return encode_status(status, little_endian=little)
    if kind == "attention":
        w = [rng.random() for _ in range(HUMANS + 1)]
        return encode_attention([x / sum(w) for x in w[1:]], little_endian=little)
    if kind == "attachment":
        return Attachment(rng.randint(1, 2**63 - 1), rng.randint(0, 2**63 - 1), rng.randbytes(GID_SIZE)).encode()
    raise ValueError(f"unknown decoder {kind!r}; expected one of {', '.join(DECODERS)}")


def mutate(payload: bytes, mutation: str, rng: random.Random) -> bytes:
    """``payload`` with 1-4 octets set at random (``octets``), cut to a random shorter length
    (``truncate``), with 1-16 random octets appended (``append``), or a random buffer of up to twice its
    length (``random``)."""
    if mutation == "octets":
        out = bytearray(payload)
        for _ in range(rng.randint(1, 4)):
            out[rng.randrange(len(out))] = rng.randrange(256)
        return bytes(out)
    if mutation == "truncate":
        return payload[: rng.randrange(len(payload))]
    if mutation == "append":
        return payload + rng.randbytes(rng.randint(1, 16))
    if mutation == "random":
        return rng.randbytes(rng.randint(0, 2 * len(payload)))
    raise ValueError(f"unknown mutation {mutation!r}; expected one of {', '.join(MUTATIONS)}")


def invalid(kind: str, msg: object) -> str | None:
    """Why a decoded ``msg`` is not a valid message of ``kind``, or None when it is one."""
    if kind == "bool":
        return None if isinstance(msg, bool) else f"{type(msg).__name__}, not bool"
    if kind == "attachment":
        ok = isinstance(msg, Attachment) and msg.sequence >= 1 and msg.timestamp >= 0 and len(msg.gid) == GID_SIZE
        return None if ok else f"not a valid attachment: {msg!r}"
    if kind == "status":
        ok = isinstance(msg, NodeStatus) and msg.node == CAR and msg.level in STATUS_LEVELS
        ok = ok and isinstance(msg.message, str) and all(isinstance(v, str) for v in msg.values.values())
        return None if ok else f"not a valid status: {msg!r}"
    if kind == "attention":
        ok = len(msg) == HUMANS and all(isinstance(w, float) and 0 <= w <= 1 for w in msg) and sum(msg) <= 1 + 1e-4
        return None if ok else f"not attention weights: {msg!r}"
    if kind == "twist":
        numbers = {"vx": msg[0], "vy": msg[1]}
    else:
        numbers = {k: getattr(msg, k) for k in ("stamp", "x", "y", "vx", "vy", "yaw") if hasattr(msg, k)}
    bad = [k for k, v in numbers.items() if not (isinstance(v, float) and math.isfinite(v))]
    if bad:
        return f"not finite floats: {', '.join(bad)}"
    if "yaw" in numbers and abs(numbers["yaw"]) > math.pi:
        return f"yaw {numbers['yaw']} outside [-pi, pi]"
    if numbers.get("stamp", 0.0) < 0:
        return f"negative stamp {numbers['stamp']}"
    return None


def check(kind: str, payload: bytes) -> str:
    """``accepted``, ``rejected:<reason>`` or ``escaped:<what>`` for one payload."""
    try:
        msg = DECODERS[kind](payload)
    except Rejected as e:
        return f"rejected:{e.reason}" if e.reason in REASONS else f"escaped:reason {e.reason!r}"
    except Exception as e:  # noqa: BLE001 - what the fuzzer is for: any other exception is an escape
        return f"escaped:{type(e).__name__}"
    why = invalid(kind, msg)
    return "accepted" if why is None else f"escaped:invalid message ({why})"


def fuzz(kind: str, inputs: int, seed: int = 0) -> dict:
    """Run ``inputs`` payloads (the mutations in turn) through ``DECODERS[kind]``; counts per outcome and
    mutation, the first escaping payloads in hex, and the time per input (us)."""
    if inputs < 1:
        raise ValueError(f"inputs must be >= 1, got {inputs}")
    rng = random.Random(f"{seed}:{kind}")
    outcomes: Counter[str] = Counter()
    per_mutation: dict[str, Counter[str]] = {m: Counter() for m in MUTATIONS}
    escapes: list[dict] = []
    start = time.perf_counter()
    for i in range(inputs):
        mutation = MUTATIONS[i % len(MUTATIONS)]
        payload = mutate(valid_payload(kind, rng), mutation, rng)
        outcome = check(kind, payload)
        outcomes[outcome] += 1
        per_mutation[mutation][outcome.partition(":")[0]] += 1
        if outcome.startswith("escaped") and len(escapes) < 10:
            escapes.append({"outcome": outcome, "mutation": mutation, "payload": payload.hex()})
    seconds = time.perf_counter() - start
    escaped = sum(n for o, n in outcomes.items() if o.startswith("escaped"))
    return {
        "decoder": kind,
        "inputs": inputs,
        "seed": seed,
        "accepted": outcomes["accepted"],
        "rejected": {o.partition(":")[2]: n for o, n in sorted(outcomes.items()) if o.startswith("rejected")},
        "escaped": escaped,
        "by_mutation": {m: dict(c) for m, c in per_mutation.items()},
        "escapes": escapes,
        "us_per_input": 1e6 * seconds / inputs,
    }


def markdown(results: Sequence[dict]) -> str:
    """The fuzz table of the docs: one row per decoder."""
    lines = [
        "| decoder | inputs | accepted | rejected | escaped | rejections by reason | us / input |",
        "|---|---|---|---|---|---|---|",
    ]
    for r in results:
        reasons = ", ".join(f"{k} {n}" for k, n in sorted(r["rejected"].items(), key=lambda kv: -kv[1]))
        rejected = sum(r["rejected"].values())
        lines.append(
            f"| {r['decoder']} | {r['inputs']:,} | {r['accepted']:,} | {rejected:,} | {r['escaped']} "
            f"| {reasons} | {r['us_per_input']:.0f} |"
        )
    return "\n".join(lines) + "\n"


def main(argv: Sequence[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m sgnav.bridge.fuzz", description=__doc__.split("\n\n")[0])
    p.add_argument("--inputs", type=int, default=1_000_000, help="payloads per decoder")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--decoder", action="append", choices=tuple(DECODERS), help="default: all")
    p.add_argument("--jobs", type=int, default=2, help="decoders fuzzed at once (processes)")
    p.add_argument("--out", type=Path, required=True, help="writes fuzz.json and fuzz.md here")
    args = p.parse_args(argv)
    if args.inputs < 1 or args.jobs < 1:
        p.error("--inputs and --jobs must be >= 1")
    logging.basicConfig(level=logging.INFO, format="%(message)s")
    kinds = args.decoder or list(DECODERS)
    with ProcessPoolExecutor(max_workers=args.jobs) as pool:
        results = list(pool.map(fuzz, kinds, [args.inputs] * len(kinds), [args.seed] * len(kinds)))
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "fuzz.json").write_text(json.dumps(results, indent=2) + "\n")
    (args.out / "fuzz.md").write_text(markdown(results))
    for r in results:
        log.info("%s: %d inputs, %d escaped", r["decoder"], r["inputs"], r["escaped"])
    return 1 if any(r["escaped"] for r in results) else 0


if __name__ == "__main__":
    raise SystemExit(main())
