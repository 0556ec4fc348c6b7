"""The benchmark tables: rendered from make bench's JSON lines, hand-checked cells, and the committed
bench.md being exactly what the committed JSON lines give."""

from __future__ import annotations

from pathlib import Path

import pytest

from sgnav.bench_tables import bench_markdown, read_jsonl, write_bench_tables

BENCH = Path(__file__).resolve().parents[1] / "experiments/results/bench"

ROWS = [
    {"name": "crowdnav_style_reference", "num_humans": 5, "circle_radius": 4.0, "value": 1000.0},
    {"name": "gym_env", "num_humans": 5, "circle_radius": 4.0, "value": 2000.0},
    {"name": "crowdnav_env", "backend": "numba", "num_envs": 1, "num_humans": 5, "circle_radius": 4.0,
     "value": 500.0, "ratio": 0.5},
    {"name": "crowdnav_env", "backend": "numba", "num_envs": 64, "num_humans": 5, "circle_radius": 4.0,
     "value": 64_000.0, "ratio": 64.0},
    {"name": "policy_decisions", "policy": "sg_hdrl", "batch": 64, "value": 1234.4},
    {"name": "policy_latency_batch1", "policy": "sg_hdrl", "value": 1.5},
]  # fmt: skip


def test_cells_by_hand():
    md = bench_markdown(ROWS)
    assert "| 5 | 1,000 | 2,000 |  | 500 | 64,000 | **64x** |" in md  # no TorchRL floor row: empty cell
    assert "| humans | reference | gym env | TorchRL floor | 1 env | 64 envs | best / reference |" in md
    assert "| `sg_hdrl` | 1,234 | 1.50 ms |  |  |" in md
    assert "backend=torch" not in md  # no tensor-step rows, no table


def test_committed_tables_are_what_the_committed_runs_give(tmp_path):
    for name in ("bench.jsonl", "train.jsonl", "bridge.jsonl", "scenes.jsonl"):
        (tmp_path / name).write_text((BENCH / name).read_text())
    assert write_bench_tables(tmp_path).read_text() == (BENCH / "bench.md").read_text()


def test_the_training_table_sets_every_loop_against_the_serial_sync_one():
    def rows(policy, collector, parallel, frames):
        where = {"policy": policy, "collector": collector} | ({} if parallel is None else {"parallel_levels": parallel})
        return [
            {"name": "train_frames", **where, "value": frames},
            {"name": "train_updates", **where, "value": frames / 50},
            {"name": "train_core_seconds", **where, "value": 800.0},
        ]

    train = [
        *rows("sg_hdrl", "sync", False, 1000.0),
        *rows("sg_hdrl", "async", False, 1300.0),
        *rows("sg_hdrl", "sync", True, 1200.0),
        *rows("sg_hdrl", "async", True, 1600.0),
        *rows("sg_hdrl_l", "sync", None, 2000.0),  # an older run: no parallel_levels field, serial
        *rows("sg_hdrl_l", "async", None, 2500.0),
        {"name": "dqn_update_ms", "policy": "sg_hdrl", "value": 20.0, "torchrl": 30.0, "ratio": 1.5},
    ]
    md = bench_markdown(ROWS, train)
    assert "torchrl's DQNLoss in the same run): `sg_hdrl` 20.0 ms against 30.0 (1.50x)." in md
    assert "| `sg_hdrl` | in turn | 1,000 | 1,300 | 1.00x / 1.30x | 20.0 / 26.0 | 800 / 800 |" in md
    assert "| `sg_hdrl` | at once | 1,200 | 1,600 | 1.20x / 1.60x | 24.0 / 32.0 | 800 / 800 |" in md
    assert "| `sg_hdrl_l` |  | 2,000 | 2,500 | 1.00x / 1.25x | 40.0 / 50.0 | 800 / 800 |" in md


def test_the_bridge_line_takes_make_bench_bridge_where_it_ran():
    tcp = {"name": "bridge_cmd_latency", "value": 0.5, "p90": 0.6, "p99": 0.7, "max": 2.0, "messages": 500}
    tls = {"name": "bridge_cmd_latency_tls", "value": 0.6, "p90": 0.7, "p99": 0.8, "max": 3.0, "messages": 500}
    old = {"name": "bridge_cmd_latency", "value": 0.25, "p90": 0.3, "p99": 0.4, "max": 1.0, "messages": 500}
    assert "takes 0.250 ms one way" in bench_markdown([*ROWS, old])
    md = bench_markdown([*ROWS, old], bridge=[tcp, tls])
    assert "Bridge (`make bench-bridge`, TCP and TLS in one run): a `cmd_vel`" in md and "takes 0.500 ms" in md
    assert "Over mutual TLS with the fleet's access-control list: 0.600 ms" in md and "+0.100 ms at the median" in md


def test_refuses_other_files(tmp_path):
    (tmp_path / "x.jsonl").write_text('{"name": "train_frames", "value": 1}\n')
    with pytest.raises(ValueError, match="not the output of python -m sgnav.bench"):
        bench_markdown(read_jsonl(tmp_path / "x.jsonl"))
    (tmp_path / "y.jsonl").write_text("not json\n")
    with pytest.raises(ValueError, match="not JSON lines"):
        read_jsonl(tmp_path / "y.jsonl")


def test_scene_rows_carry_their_reference_and_the_plain_step_and_the_lidar_its_own_table():
    where = {"name": "scene_env", "humans": "orca", "num_humans": 5, "plain_scene": "circle_crossing"}
    scenes = [
        {**where, "scene": "circle_crossing", "num_envs": 1, "value": 1000.0, "plain_ratio": 1.0},
        {**where, "scene": "lidar", "num_envs": 1, "value": 400.0, "plain_ratio": 0.4, "ratio": 0.02,
         "lean_speedup": 1.25, "floor_ratio": 0.45},
        {"name": "scene_reference", "scene": "lidar", "value": 20000.0, "reference_kind": "pyrvo"},
        {"name": "lidar_scan", "scene": "lidar", "beams": 360, "num_envs": 1, "value": 5000.0, "reference": 50.0,
         "ratio": 100.0},
    ]  # fmt: skip
    md = bench_markdown(ROWS, scenes=scenes)
    assert "| circle_crossing | orca | 5 | none | 1,000 |" in md
    notes = "0.02x ref, 0.40x plain, 1.25x TorchRL's generic path, TorchRL's floor 0.45x ref"
    assert f"| lidar | orca | 5 | 20,000 (pyrvo) | 400 ({notes}) |" in md
    assert "| lidar | 360 | 1 | 5,000 | 50 | 100.0x |" in md
    assert "interleaved rounds" not in md  # rows timed one after the other say nothing of rounds


def test_scene_rows_set_orca_scenes_beside_crowdnavs_own_loop_and_others_say_none():
    where = {"name": "scene_env", "num_humans": 5, "plain_scene": "circle_crossing"}
    scenes = [
        {**where, "scene": "circle_crossing", "humans": "orca", "num_envs": 1, "value": 9000.0, "plain_ratio": 1.0,
         "ratio": 0.3, "crowdnav_ratio": 0.6, "floor_ratio": 0.5, "floor_crowdnav_ratio": 1.2},
        {**where, "scene": "circle_crossing", "humans": "orca", "num_envs": 4096, "value": 3e6, "plain_ratio": 1.0,
         "ratio": 100.0, "crowdnav_ratio": 200.0, "rounds": [2e6, 3e6, 4e6]},
        {**where, "scene": "sfm_humans", "humans": "sfm", "num_envs": 1, "value": 5000.0, "plain_ratio": 0.56,
         "ratio": 1.0},
        {**where, "scene": "sfm_humans", "humans": "sfm", "num_envs": 4096, "value": 5e5, "plain_ratio": 0.17,
         "ratio": 100.0},
        {"name": "scene_reference", "scene": "circle_crossing", "value": 30000.0, "reference_kind": "pyrvo"},
        {"name": "scene_crowdnav_reference", "scene": "circle_crossing", "value": 15000.0},
        {"name": "scene_reference", "scene": "sfm_humans", "value": 5000.0, "reference_kind": "pysocialforce"},
    ]  # fmt: skip
    md = bench_markdown(ROWS, scenes=scenes)
    assert "| scene | humans | N | reference, scene steps/s | CrowdNav-style, env steps/s | 1 envs | 4096 envs |" in md
    one = "9,000 (0.30x ref, 0.60x CrowdNav-style, TorchRL's floor 0.50x ref and 1.20x CrowdNav-style)"
    big = "3,000,000 (100.00x ref, 200.00x CrowdNav-style)"
    assert f"| circle_crossing | orca | 5 | 30,000 (pyrvo) | 15,000 | {one} | {big} |" in md
    assert "| sfm_humans | sfm | 5 | 5,000 (pysocialforce) | none | 5,000 (1.00x ref, 0.56x plain) |" in md
    assert "to CrowdNav's own loop where the humans are ORCA" in md
    assert "took turns over 3 interleaved rounds, a rate is the median of its rounds" in md
