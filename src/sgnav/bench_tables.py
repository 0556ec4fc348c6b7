"""Markdown tables of ``python -m sgnav.bench``'s JSON lines: the simulator's steps/s against the reference
measured in the same run, the policies' throughput and the training loops, so the documentation includes
the figures of the last run instead of a copy.

    python -m sgnav.report bench [--results experiments/results/bench]   (make bench writes bench.md)
"""

from __future__ import annotations

import json
from collections.abc import Iterable
from pathlib import Path

Row = dict


def read_jsonl(path: str | Path) -> list[Row]:
    """The JSON object of each non-empty line of ``path``."""
    lines = Path(path).read_text().splitlines()
    try:
        return [json.loads(line) for line in lines if line.strip()]
    except json.JSONDecodeError as err:
        raise ValueError(f"{path}: not JSON lines ({err})") from err


def _pick(rows: Iterable[Row], name: str, **match: object) -> list[Row]:
    return [r for r in rows if r.get("name") == name and all(r.get(k) == v for k, v in match.items())]


def _one(rows: list[Row], name: str, **match: object) -> Row | None:
    found = _pick(rows, name, **match)
    return found[0] if found else None


def _num(value: float | None, digits: int = 0) -> str:
    return "" if value is None else f"{value:,.{digits}f}"


def _table(header: list[str], body: list[list[str]]) -> list[str]:
    return ["| " + " | ".join(header) + " |", "|---" * len(header) + "|", *("| " + " | ".join(r) + " |" for r in body)]


def simulator_table(rows: list[Row], backend: str = "numba") -> list[str]:
    """Env steps/s (summed over the batch) per crowd size and batch, beside the reference, the gymnasium
    env and TorchRL's floor, for one simulator ``backend``."""
    env_rows = _pick(rows, "crowdnav_env", backend=backend)
    batches = sorted({r["num_envs"] for r in env_rows})
    body = []
    for humans in sorted({r["num_humans"] for r in env_rows}):
        ref, gym, floor = (
            _one(rows, n, num_humans=humans) for n in ("crowdnav_style_reference", "gym_env", "torchrl_trivial_env")
        )
        cells = {r["num_envs"]: r for r in env_rows if r["num_humans"] == humans}
        best = max(cells.values(), key=lambda r: r["value"])
        radius = best.get("circle_radius", 4.0)
        label = f"{humans}" + ("" if radius == 4.0 else f" ({radius:g} m circle)")
        body.append(
            [label, _num(ref and ref["value"]), _num(gym and gym["value"]), _num(floor and floor["value"])]
            + [_num(cells[b]["value"]) if b in cells else "" for b in batches]
            + [f"**{best['ratio']:.0f}x**" if "ratio" in best else ""]
        )
    header = ["humans", "reference", "gym env", "TorchRL floor", *(f"{b} env" + "s" * (b > 1) for b in batches)]
    return _table([*header, "best / reference"], body)


def policy_table(rows: list[Row]) -> list[str]:
    """Decisions/s at each batch, the batch-1 latency and the training loop's frames/s and updates/s."""
    decisions = _pick(rows, "policy_decisions")
    policies = list(dict.fromkeys(r["policy"] for r in decisions))
    batches = sorted({r["batch"] for r in decisions})
    body = []
    for p in policies:
        latency, frames, updates = (
            _one(rows, n, policy=p) for n in ("policy_latency_batch1", "train_frames", "train_updates")
        )
        body.append(
            [f"`{p}`"]
            + [_num((_one(decisions, "policy_decisions", policy=p, batch=b) or {}).get("value")) for b in batches]
            + [
                f"{latency['value']:.2f} ms" if latency else "",
                _num(frames and frames["value"]),
                _num(updates and updates["value"], 1),
            ]
        )
    header = ["policy", *(f"decisions/s, batch {b}" for b in batches)]
    return _table([*header, "batch-1 latency, 1 thread", "training frames/s", "updates/s (per level)"], body)


def collectors_table(rows: list[Row]) -> list[str]:
    """The training loops with the sync and async collectors, the two levels' updates one after the other
    or at once (``train.parallel_levels``): frames/s, each against the serial sync loop, updates/s and CPU
    cost. Rows without ``parallel_levels`` (older runs) are serial."""
    frames = _pick(rows, "train_frames")
    variants = list(dict.fromkeys((r["policy"], bool(r.get("parallel_levels"))) for r in frames if "collector" in r))

    def value(name: str, policy: str, collector: str, parallel: bool) -> float | None:
        found = [
            r
            for r in _pick(rows, name, policy=policy, collector=collector)
            if bool(r.get("parallel_levels")) == parallel
        ]
        return found[0]["value"] if found else None

    body = []
    for p, parallel in variants:
        got = {
            (n, c): value(n, p, c, parallel)
            for n in ("train_frames", "train_updates", "train_core_seconds")
            for c in ("sync", "async")
        }
        base = value("train_frames", p, "sync", False)
        ratios = [
            f"{got['train_frames', c] / base:.2f}x" if base and got["train_frames", c] else ""
            for c in ("sync", "async")
        ]
        body.append(
            [
                f"`{p}`",
                "at once" if parallel else "in turn" if (p, True) in variants else "",
                _num(got["train_frames", "sync"]),
                _num(got["train_frames", "async"]),
                " / ".join(ratios),
                f"{_num(got['train_updates', 'sync'], 1)} / {_num(got['train_updates', 'async'], 1)}",
                f"{_num(got['train_core_seconds', 'sync'])} / {_num(got['train_core_seconds', 'async'])}",
            ]
        )
    header = ["policy", "levels' updates", "sync frames/s", "async frames/s", "sync / async over serial sync"]
    return _table([*header, "updates/s sync / async", "CPU core-s per 1M frames sync / async"], body)


def scenes_table(rows: list[Row]) -> list[str]:
    """Each scene's compiled step at each batch beside its per-scene reference, CrowdNav's own loop (where
    the run timed it) and the plain step."""
    body = []
    any_crowdnav = bool(_pick(rows, "scene_crowdnav_reference"))
    for ref_row in _pick(rows, "scene_env"):
        scene = ref_row["scene"]
        if any(b[0] == scene for b in body):
            continue
        ref = _one(rows, "scene_reference", scene=scene)
        crowdnav = _one(rows, "scene_crowdnav_reference", scene=scene)
        cells = []
        for r in _pick(rows, "scene_env", scene=scene):
            notes = [f"{r['ratio']:.2f}x ref"] if ref else []
            if "crowdnav_ratio" in r:
                notes.append(f"{r['crowdnav_ratio']:.2f}x CrowdNav-style")
            if "plain_ratio" in r and r["scene"] != r["plain_scene"]:
                notes.append(f"{r['plain_ratio']:.2f}x plain")
            if "lean_speedup" in r:
                notes.append(f"{r['lean_speedup']:.2f}x TorchRL's generic path")
            floor = [f"{r[k]:.2f}x {what}" for k, what in (("floor_ratio", "ref"), ("floor_crowdnav_ratio",
                     "CrowdNav-style")) if k in r]  # fmt: skip
            if floor:
                notes.append(f"TorchRL's floor {' and '.join(floor)}")
            cells.append(f"{_num(r['value'])} ({', '.join(notes)})" if notes else _num(r["value"]))
        reference = f"{_num(ref['value'])} ({ref['reference_kind']})" if ref else "none"
        style = [_num(crowdnav["value"]) if crowdnav else "none"] if any_crowdnav else []
        body.append([scene, ref_row["humans"], str(ref_row["num_humans"]), reference, *style, *cells])
    batches = [f"{r['num_envs']} envs" for r in _pick(rows, "scene_env", scene=body[0][0])] if body else []
    style = ["CrowdNav-style, env steps/s"] if any_crowdnav else []
    return _table(["scene", "humans", "N", "reference, scene steps/s", *style, *batches], body)


def lidar_table(rows: list[Row]) -> list[str]:
    """The LiDAR's scan alone at each batch beside the per-scene numpy ray-caster."""
    body = [
        [r["scene"], str(r["beams"]), str(r["num_envs"]), _num(r["value"]), _num(r["reference"]), f"{r['ratio']:.1f}x"]
        for r in _pick(rows, "lidar_scan")
    ]
    return _table(["scene", "beams", "envs", "batched scans/s", "numpy scans/s", "ratio"], body)


def _rounds_note(rows: list[Row]) -> str:
    """How the scene rows were timed, where they say (``sgnav.bench_rounds``)."""
    counts = sorted({len(r["rounds"]) for r in _pick(rows, "scene_env") if "rounds" in r})
    if not counts:
        return ""
    rounds = " or ".join(str(c) for c in counts)
    return (
        f"; at each batch the env and its references took turns over {rounds} interleaved rounds, a rate is the "
        "median of its rounds and a ratio the median of the rounds' ratios (so a cell's ratio is of its batch's "
        "rounds, and the reference columns give the median of all the scene's rounds)"
    )


def bench_markdown(
    bench: list[Row], train: list[Row] | None = None, bridge: list[Row] | None = None, scenes: list[Row] | None = None
) -> str:
    """The benchmark page's tables from ``bench.jsonl`` (and ``train.jsonl`` of ``make bench-train``; the
    bridge's latencies from ``bridge.jsonl`` of ``make bench-bridge`` when given, else from ``bench.jsonl``;
    the scenes from ``scenes.jsonl`` of ``make bench-scenes`` when given, else from ``bench.jsonl``)."""
    if not _pick(bench, "crowdnav_env"):
        raise ValueError("no crowdnav_env rows: not the output of python -m sgnav.bench")
    parts = [
        "Simulator, compiled CPU step (`backend=numba`), fixed action 0, automatic partial resets, env steps/s "
        "summed over the batch; the reference is measured in the same run:",
        "",
        *simulator_table(bench, "numba"),
    ]
    if _pick(bench, "crowdnav_env", backend="torch"):
        parts += ["", "The tensor step (`backend=torch`, what runs on CUDA), on the same CPU:", ""]
        parts += simulator_table(bench, "torch")
    if _pick(bench, "policy_decisions"):
        parts += ["", "Policies (fresh weights; the cost does not depend on them):", "", *policy_table(bench)]
    latencies = bridge if bridge and _one(bridge, "bridge_cmd_latency") else bench
    latency = _one(latencies, "bridge_cmd_latency")
    if latency:
        source = " (`make bench-bridge`, TCP and TLS in one run)" if latencies is bridge else ""
        parts += [
            "",
            f"Bridge{source}: a `cmd_vel` from one node to another through the router on 127.0.0.1 takes "
            f"{latency['value']:.3f} ms one way (p90 {latency['p90']:.3f}, p99 {latency['p99']:.3f}, max "
            f"{latency['max']:.2f} ms; {latency['messages']} messages).",
        ]
    tls = _one(latencies, "bridge_cmd_latency_tls")
    if latency and tls:
        parts[-1] += (
            f" Over mutual TLS with the fleet's access-control list: {tls['value']:.3f} ms (p90 {tls['p90']:.3f},"
            f" p99 {tls['p99']:.3f}, max {tls['max']:.2f} ms), {tls['value'] - latency['value']:+.3f} ms at the median."
        )
    scene_rows = scenes if scenes and _pick(scenes, "scene_env") else bench
    if _pick(scene_rows, "scene_env"):
        source = " (`make bench-scenes`)" if scene_rows is scenes else ""
        parts += [
            "",
            f"New scenes, human models, kinematics and sensors{source}, compiled step, env steps/s summed over the "
            "batch, with the ratio to a per-scene reference of the same scene measured in the same run (only its "
            "humans: no robot, no reward)"
            + (
                ", to CrowdNav's own loop where the humans are ORCA (CrowdNav-style: one pyrvo simulator per human, "
                "with the scene's obstacles, the robot and its reward)"
                if _pick(scene_rows, "scene_crowdnav_reference")
                else ""
            )
            + " and to the plain step (the first row) at the same batch"
            + _rounds_note(scene_rows)
            + ":",
            "",
            *scenes_table(scene_rows),
        ]
        if _pick(scene_rows, "lidar_scan"):
            parts += ["", "The LiDAR's scan alone, on the same states, beside a per-scene numpy ray-caster:", ""]
            parts += lidar_table(scene_rows)
    if train and _pick(train, "train_frames"):
        parts += ["", "Training on both cores (`make bench-train`: short runs of the default loops):", ""]
        parts += collectors_table(train)
        updates = _pick(train, "dqn_update_ms")
        if updates:
            each = "; ".join(
                f"`{r['policy']}` {r['value']:.1f} ms against {r['torchrl']:.1f} ({r['ratio']:.2f}x)" for r in updates
            )
            parts += [
                "",
                "One low-level gradient update on one thread (CPU ms; the loop's loss against torchrl's DQNLoss in "
                f"the same run): {each}.",
            ]
    return "\n".join(parts) + "\n"


def write_bench_tables(results: str | Path) -> Path:
    """Write ``results/bench.md`` from ``results/bench.jsonl`` (and ``train.jsonl``, ``bridge.jsonl`` and
    ``scenes.jsonl`` when present)."""
    results = Path(results)
    train, bridge, scenes = results / "train.jsonl", results / "bridge.jsonl", results / "scenes.jsonl"
    md = bench_markdown(
        read_jsonl(results / "bench.jsonl"),
        read_jsonl(train) if train.is_file() else None,
        read_jsonl(bridge) if bridge.is_file() else None,
        read_jsonl(scenes) if scenes.is_file() else None,
    )
    out = results / "bench.md"
    out.write_text(md)
    return out
