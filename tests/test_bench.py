"""The bench CLI prints well-formed JSON lines: simulator with reference and ratio, profile, policy, training."""

from __future__ import annotations

import json
import statistics
import subprocess
import sys

import pytest


def test_bench_prints_json_lines_with_reference_and_ratio():
    cmd = [
        sys.executable,
        "-m",
        "sgnav.bench",
        "bench.num_envs=[1,3]",
        "bench.torch_num_envs=[1]",
        "bench.crowds=[{num_humans:2,circle_radius:4.0}]",
        "bench.rvo2_scenes=3",
        "bench.overhead_envs=3",
        "bench.overhead_resets=1",
        "bench.min_seconds=0.05",
        "bench.reference_seconds=0.05",
        "bench.warmup_steps=1",
        "bench.profile_steps=2",
        "bench.policies=[sg_hdrl_l,sarl]",
        "bench.policy_batches=[2]",
        "bench.latency_repeats=5",
        "bench.update_repeats=2",
        "bench.train_minutes=0.02",
        "bench.bridge_messages=20",
        "bench.scenes=[doorway,sfm_humans,lidar]",
        "bench.scene_num_envs=[1,4]",
        "bench.scene_rounds=3",
        "bench.scene_round_seconds=0.05",
    ]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    records = [json.loads(line) for line in proc.stdout.splitlines()]
    ref = [r for r in records if r["name"] == "crowdnav_style_reference"]
    env = [r for r in records if r["name"] == "crowdnav_env"]
    prof = [r for r in records if r["name"] == "crowdnav_env_profile"]
    assert len(ref) == 1 and [(r["backend"], r["num_envs"]) for r in env] == [("numba", 1), ("numba", 3), ("torch", 1)]
    assert len(prof) == 1 and prof[0]["backend"] == "torch"
    floor = next(r for r in records if r["name"] == "torchrl_trivial_env")
    # Ratios are of the unrounded rates, printed to 0.01; the printed rates are rounded to 0.1 step/s, so
    # a ratio recomputed from them may round the other way (1.72 printed where they give 1.7149).
    assert [r["trivial_env_ratio"] for r in env if r["num_envs"] == 1] == [
        pytest.approx(r["value"] / floor["value"], abs=0.006) for r in env if r["num_envs"] == 1
    ]
    gym = next(r for r in records if r["name"] == "gym_env")
    assert gym["ratio"] == pytest.approx(gym["value"] / gym["reference"], abs=0.006)
    layers = next(r for r in records if r["name"] == "crowdnav_env_layers")
    assert layers["num_envs"] == 3 and layers["reset_rows"] == 1
    layer_names = ("sim_step", "env_step", "public_step", "torchrl_step", "env_reset", "torchrl_reset")
    assert all(layers[k] > 0 for k in layer_names)
    orca = next(r for r in records if r["name"] == "orca_per_scene")
    assert orca["scenes"] == 30 and orca["rvo2_do_step"] > 0 and orca["kernel"] > 0
    names = [r["name"] for r in records]
    for name in ("policy_decisions", "policy_latency_batch1", "train_async_speedup"):
        assert [r["policy"] for r in records if r["name"] == name] == ["sg_hdrl_l", "sarl"]
    update = [r for r in records if r["name"] == "dqn_update_ms"]
    assert [r["policy"] for r in update] == ["sg_hdrl_l"]  # sarl learns V(s), not a DQN
    assert update[0]["value"] > 0 and update[0]["ratio"] == pytest.approx(
        update[0]["torchrl"] / update[0]["value"], abs=0.01
    )
    for name in ("train_frames", "train_updates", "train_core_seconds"):
        got = [(r["policy"], r["collector"]) for r in records if r["name"] == name]
        assert got == [(p, c) for p in ("sg_hdrl_l", "sarl") for c in ("sync", "async")]
        # A 1-second run may end inside the warm-up frames, before any update.
        assert all(r["value"] >= 0 if name == "train_updates" else r["value"] > 0 for r in records if r["name"] == name)
    frames = {(r["policy"], r["collector"]): r["value"] for r in records if r["name"] == "train_frames"}
    for r in (r for r in records if r["name"] == "train_async_speedup"):
        # The ratio is of the unrounded rates, the printed rates are rounded to 0.1 frame/s: the two
        # agree to the ratio's last digit (a ratio of 1.485 printed as 1.49 beside 462.5 / 311.5 = 1.4848).
        assert r["value"] == pytest.approx(frames[r["policy"], "async"] / frames[r["policy"], "sync"], abs=0.01)
    for name in ("bridge_cmd_latency", "bridge_cmd_latency_tls"):  # plain TCP, mutual TLS
        assert names.count(name) == 1
        latency = next(r for r in records if r["name"] == name)
        assert latency["received"] == 1.0 and 0 < latency["value"] <= latency["p90"] <= latency["max"]
    for r in prof:
        phases = ("orca.neighbors", "orca.half_planes", "orca.linear_program2", "orca.linear_program3")
        assert sum(r[p] for p in phases) <= r["env.step_and_maybe_reset"]
    for r in env:
        assert r["unit"] == "env steps/s" and r["value"] > 0 and r["sim_step_us"] > 0
        assert r["ratio"] == pytest.approx(r["value"] / r["reference"], abs=0.006)
    scene_refs = {r["scene"]: r for r in records if r["name"] == "scene_reference"}
    assert {s: r["reference_kind"] for s, r in scene_refs.items()} == {
        "doorway": "pyrvo, one simulator per scene", "sfm_humans": "pysocialforce",
        "lidar": "pyrvo, one simulator per scene",
    }  # fmt: skip
    scenes = [r for r in records if r["name"] == "scene_env"]
    assert [(r["scene"], r["num_envs"]) for r in scenes] == [
        (s, n) for s in ("doorway", "sfm_humans", "lidar") for n in (1, 4)
    ]
    plain = {r["num_envs"]: r["value"] for r in scenes if r["scene"] == "doorway"}  # the first scene
    assert all(r["plain_scene"] == "doorway" for r in scenes)
    assert all(r["plain_ratio"] == pytest.approx(r["value"] / plain[r["num_envs"]], abs=0.01) for r in scenes)

    # Each workload of a batch was timed in each of the 3 interleaved rounds; a rate is the rounds' median, a
    # ratio the median of the rounds' ratios (the printed rounds are rounded to 0.1 step/s).
    def rounds(r: dict, name: str) -> list[float]:
        return r["rounds"] if name == "value" else r[f"{name}_rounds"]

    def median_ratio(r: dict, num: str, den: str) -> float:
        return statistics.median(a / b for a, b in zip(rounds(r, num), rounds(r, den), strict=True))

    for r in scenes:
        assert len(r["rounds"]) == 3 and r["value"] == pytest.approx(statistics.median(r["rounds"]), abs=0.051)
    # At one env, beside TorchRL's generic path of the same env (bench.TorchRLPath).
    assert [("lean_speedup" in r) for r in scenes] == [r["num_envs"] == 1 for r in scenes]
    for r in scenes[::2]:
        assert r["lean_speedup"] == pytest.approx(median_ratio(r, "value", "torchrl_path"), abs=0.01)
    # and beside TorchRL's floor for its keys, the most any env reaches there, against the scene's reference
    assert [("torchrl_floor" in r) for r in scenes] == [r["num_envs"] == 1 for r in scenes]
    for r in scenes[::2]:
        assert r["torchrl_floor"] > 0 and ("floor_ratio" in r) == (r["scene"] in scene_refs)
        if "floor_ratio" in r:
            assert r["floor_ratio"] == pytest.approx(median_ratio(r, "torchrl_floor", "reference"), abs=0.01)
    lidar = [r for r in records if r["name"] == "lidar_scan"]
    assert [(r["scene"], r["num_envs"], r["beams"]) for r in lidar] == [("lidar", 1, 360), ("lidar", 4, 360)]
    # the rates are printed rounded to 0.1 scans/s, the ratio is of the unrounded ones
    assert all(r["value"] > 0 and r["ratio"] == pytest.approx(r["value"] / r["reference"], rel=0.01) for r in lidar)
    for r in scenes:
        assert r["value"] > 0 and ("ratio" in r) == (r["scene"] in scene_refs)
        if "ratio" in r:
            assert r["ratio"] == pytest.approx(median_ratio(r, "value", "reference"), abs=0.01)
    # A reference's own rate is the median of its rounds at every batch of the scene.
    for scene, ref in scene_refs.items():
        every = [x for r in scenes if r["scene"] == scene for x in r["reference_rounds"]]
        assert ref["rounds"] == every and len(every) == 6
        assert ref["value"] == pytest.approx(statistics.median(every), abs=0.051)
    # ORCA scenes also beside CrowdNav's own loop (a pyrvo simulator per human, the obstacles in each)
    crowdnav = {r["scene"]: r for r in records if r["name"] == "scene_crowdnav_reference"}
    assert set(crowdnav) == {"doorway", "lidar"} and all(r["value"] > 0 for r in crowdnav.values())
    for r in scenes:
        assert ("crowdnav_ratio" in r) == (r["scene"] in crowdnav)
        assert ("floor_crowdnav_ratio" in r) == (r["scene"] in crowdnav and r["num_envs"] == 1)
        if "crowdnav_ratio" in r:
            assert r["crowdnav_ratio"] == pytest.approx(median_ratio(r, "value", "crowdnav_reference"), abs=0.01)
