"""The report CLI end to end: demo on a few episodes, training curves and the test-set learning curve."""

from __future__ import annotations

import csv
import json
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from omegaconf import OmegaConf
from PIL import Image

from sgnav.checkpoint import load_checkpoint
from sgnav.eval.learning_curve import snapshot_paths
from sgnav.report import eval_config, main, parse_policy
from sgnav.runlog import read_rows

ROOT = Path(__file__).resolve().parents[1]
SG_HDRL = ROOT / "experiments" / "checkpoints" / "sg_hdrl_circle5.pt"
SG_HDRL_PAPER_HP = ROOT / "experiments" / "checkpoints" / "sg_hdrl_circle5_paperhp.pt"


def test_demo_cli_writes_table_figures_and_gif(tmp_path):
    out = tmp_path / "demo"
    proc = subprocess.run(
        [sys.executable, "-m", "sgnav.report", "demo", "--episodes", "3", "--out", str(out)],
        capture_output=True,
        text=True,
        timeout=300,
        cwd=ROOT,
    )
    assert proc.returncode == 0, proc.stderr[-3000:]
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["episodes"] == 3 and metrics["policy"] == "sg_hdrl"
    assert f"| success rate | {metrics['success_rate']:.3f} |" in (out / "metrics.md").read_text()
    for name in ("trajectories.png", "action_values.png", "episode.gif"):
        assert f"wrote {out / name}" in proc.stderr
        width, height = Image.open(out / name).size
        assert width >= 400 and height >= 400


def test_demo_names_a_missing_checkpoint(tmp_path):
    with pytest.raises(SystemExit, match="lm_sarl_circle5.pt"):
        main(["demo", "--checkpoints", str(tmp_path), "--out", str(tmp_path / "o")])


def test_learning_curve_evaluates_each_snapshot(tmp_path):
    snaps = tmp_path / "run" / "snapshots"
    snaps.mkdir(parents=True)
    shutil.copyfile(SG_HDRL, snaps / "frames_000000001.pt")
    main(["learning-curve", str(tmp_path / "run"), "--episodes", "4", "--out", str(tmp_path / "curve")])
    rows = list(csv.DictReader((tmp_path / "curve" / "learning_curve.csv").open()))
    counters = load_checkpoint(SG_HDRL).state["counters"]
    assert len(rows) == 1 and int(rows[0]["frames"]) == counters["frames"]
    assert float(rows[0]["wall_min"]) == pytest.approx(counters["wall_s"] / 60)
    # The shipped checkpoint's own result on test seeds 1000..1003 (experiments/results/table1/sg_hdrl_circle5).
    episodes = list(csv.DictReader((ROOT / "experiments/results/table1/sg_hdrl_circle5/episodes.csv").open()))[:4]
    assert float(rows[0]["success_rate"]) == sum(e["outcome"] == "success" for e in episodes) / 4
    with pytest.raises(FileNotFoundError, match="train.snapshots=true"):
        main(["learning-curve", str(tmp_path), "--out", str(tmp_path / "x")])


def test_learning_curve_takes_every_kth_snapshot_and_the_last(tmp_path):
    snaps = tmp_path / "snapshots"
    snaps.mkdir()
    for frames in range(1, 8):
        (snaps / f"frames_{frames:09d}.pt").touch()
    names = [p.name[7:-3] for p in snapshot_paths(tmp_path, every=3)]
    assert names == ["000000001", "000000004", "000000007"]
    assert [p.name[7:-3] for p in snapshot_paths(tmp_path, every=4)] == ["000000001", "000000005", "000000007"]
    assert len(snapshot_paths(tmp_path)) == 7


def test_select_best_validates_snapshots_on_val_seeds_and_copies_the_chosen_one(tmp_path):
    snaps = tmp_path / "run" / "snapshots"
    snaps.mkdir(parents=True)
    for frames in (1, 2):  # the same policy twice: a tie, so the later one is chosen
        shutil.copyfile(SG_HDRL, snaps / f"frames_{frames:09d}.pt")
    out = tmp_path / "sel"
    main(["select-best", str(tmp_path / "run"), "--episodes", "3", "--out", str(out)])
    selection = json.loads((out / "selection.json").read_text())
    assert selection["snapshot"] == "frames_000000002.pt" and selection["val_episodes"] == 3
    assert selection["select_margin"] == 0.005  # the run's own train.select_margin
    assert (out / "best.pt").read_bytes() == SG_HDRL.read_bytes()
    rows = list(csv.DictReader((out / "learning_curve.csv").open()))
    assert len(rows) == 2 and rows[0]["success_rate"] == rows[1]["success_rate"]
    assert float(rows[1]["success_rate"]) == selection["success_rate"]
    with pytest.raises(ValueError, match="test starts at 1000"):
        main(["select-best", str(tmp_path / "run"), "--episodes", "1001", "--out", str(out)])
    old = tmp_path / "old" / "snapshots"
    old.mkdir(parents=True)
    shutil.copyfile(SG_HDRL_PAPER_HP, old / "frames_000000001.pt")  # a run that predates train.select_margin
    old_sel = ["select-best", str(tmp_path / "old"), "--episodes", "3", "--out", str(tmp_path / "old_sel")]
    with pytest.raises(ValueError, match="give the margin"):
        main(old_sel)
    main([*old_sel, "--margin", "0.01"])
    assert json.loads((tmp_path / "old_sel" / "selection.json").read_text())["select_margin"] == 0.01


def _train_log(seed: int) -> Path:
    """A committed SG-HDRL training log (the 2.4M-frame schedule's runs)."""
    return ROOT / f"experiments/results/sg_hdrl_schedule/schedule_2.4M_seed{seed}/train_log.csv.gz"


def test_curves_and_argument_errors(tmp_path):
    main(["curves", str(_train_log(1)), "--out", str(tmp_path)])
    assert (tmp_path / "training_curves_frames.png").stat().st_size > 10_000
    assert (tmp_path / "training_curves_wall_min.png").is_file()
    rows = list(csv.DictReader((tmp_path / "validation.csv").open()))
    log = read_rows(_train_log(1))
    validated = [r for r in log if r["val_success"]]
    assert [int(r["frames"]) for r in rows] == [int(r["frames"]) for r in validated]
    assert float(rows[-1]["val_success"]) == pytest.approx(float(validated[-1]["val_success"]), abs=1e-4)
    assert {r["run"] for r in rows} == {"schedule_2.4M_seed1"}  # the run folder
    two = [str(_train_log(k)) for k in (1, 2)]
    main(["curves", *two, "--label", "one", "--label", "two", "--out", str(tmp_path / "two")])
    assert {r["run"] for r in csv.DictReader((tmp_path / "two" / "validation.csv").open())} == {"one", "two"}
    with pytest.raises(SystemExit, match="--label given 2 times for 1 logs"):
        main(["curves", "a.csv", "--label", "x", "--label", "y", "--out", str(tmp_path)])
    assert parse_policy("sg_hdrl=a.pt") == ("sg_hdrl", "a.pt") and parse_policy("orca") == ("orca", None)


def test_sensing_cli_writes_its_own_table(tmp_path):
    main(["sensing", "--policy", "orca", "--scene", "sensor_occlusion", "--episodes", "2", "--out", str(tmp_path)])
    md = (tmp_path / "sensing.md").read_text()
    assert md.startswith("# Limited and noisy sensing\n") and "`env=sensor_occlusion`" in md
    assert "None of the learned methods was trained with limited sensing" in md
    cfg = (tmp_path / "sensing" / "sensor_occlusion" / "orca" / "config.yaml").read_text()
    assert "occlusion: true" in cfg
    assert not (tmp_path / "scenarios.md").exists()


def test_only_evaluates_the_named_methods_and_reuses_the_others_stored_evaluations(tmp_path):
    sarl = "sarl=experiments/checkpoints/sarl_circle5.pt"
    base = ["sensing", "--policy", "orca", "--policy", sarl, "--scene", "sensor_range", "--out", str(tmp_path)]
    with pytest.raises(FileNotFoundError, match="holds no evaluation to reuse"):
        main([*base, "--episodes", "2", "--only", "sarl"])
    main([*base, "--episodes", "2"])
    orca = tmp_path / "sensing" / "sensor_range" / "orca" / "metrics.json"
    first = orca.read_text()
    orca.write_text(first.replace('"episodes": 2', '"episodes": 2, "marked": true'))  # was it read or rerun?
    main([*base, "--episodes", "2", "--only", "sarl"])
    assert '"marked": true' in orca.read_text()  # reused, not evaluated again
    rows = list(csv.DictReader((tmp_path / "sensing.csv").open()))
    assert [r["method"] for r in rows] == ["orca", "sarl"]
    # A stored config from before a key existed whose default is null is the same config.
    stored_cfg = orca.parent / "config.yaml"
    stored = OmegaConf.load(stored_cfg)
    del stored.env.diversity.sfm
    OmegaConf.save(stored, stored_cfg)
    main([*base, "--episodes", "2", "--only", "sarl"])
    assert '"marked": true' in orca.read_text()
    with pytest.raises(ValueError, match="evaluated with another config .*eval"):
        main([*base, "--episodes", "3", "--only", "sarl"])  # orca's stored cell ran 2 episodes
    del stored.env.humans.sfm  # a group with values set is not a key added since with a null default
    OmegaConf.save(stored, stored_cfg)
    with pytest.raises(ValueError, match="evaluated with another config .*env"):
        main([*base, "--episodes", "2", "--only", "sarl"])
    with pytest.raises(SystemExit, match="--only sg_hdrl: not a method of this table"):
        main([*base, "--only", "sg_hdrl"])


def test_kinematics_cli_runs_each_policy_where_it_can_drive(tmp_path):
    sarl, sg_hdrl = "sarl=experiments/checkpoints/sarl_circle5.pt", "sg_hdrl=experiments/checkpoints/sg_hdrl_circle5.pt"
    kinds = ["--kinematics", "holonomic", "--kinematics", "unicycle"]
    main(["kinematics", "--policy", "orca", "--policy", sarl, "--policy", sg_hdrl, *kinds, "--episodes", "2",
          "--out", str(tmp_path)])  # fmt: skip
    rows = list(csv.DictReader((tmp_path / "kinematics.csv").open()))
    assert [(r["kinematics"], r["method"], r["trained_on"]) for r in rows] == [
        ("holonomic", "orca", "-"), ("holonomic", "sarl", "holonomic"), ("holonomic", "sg_hdrl", "holonomic"),
        ("unicycle", "orca", "-"), ("unicycle", "sarl", "holonomic"),
    ]  # fmt: skip
    md = (tmp_path / "kinematics.md").read_text()
    assert "Not run here (trained for another robot): SG-HDRL (`experiments/checkpoints/sg_hdrl_circle5.pt`" in md
    cfg = (tmp_path / "kinematics" / "unicycle" / "sarl" / "config.yaml").read_text()
    assert "kinematics: unicycle" in cfg
    with pytest.raises(SystemExit, match="--kinematics 'tank'"):
        main(["kinematics", "--kinematics", "tank", "--out", str(tmp_path)])


@pytest.mark.parametrize(
    "args, expected",
    [
        (["env.time_step=-1"], "env.time_step = -1: must be > 0 (s)"),
        (["env.robot_vpref=1"], "env.robot_vpref: unknown key; did you mean 'env.robot_v_pref'?"),
        (["policy.safety_space=nan"], "policy.safety_space = nan: must be a finite number"),
    ],
)
def test_report_refuses_bad_overrides_and_writes_nothing(tmp_path, capsys, args, expected):
    with pytest.raises(SystemExit) as exit_:
        main(["trajectories", "--policy", "orca", "--out", str(tmp_path / "out"), *args])
    assert exit_.value.code == 2 and expected in capsys.readouterr().err
    assert not (tmp_path / "out").exists()


def test_a_figure_without_a_suffix_is_a_png_and_named_so(tmp_path, caplog):
    with caplog.at_level("INFO", logger="sgnav.report"):
        main(["trajectories", "--policy", "orca", "--seed", "1000", "--out", str(tmp_path / "traj")])
    assert (tmp_path / "traj.png").is_file() and not (tmp_path / "traj").exists()
    assert f"wrote {tmp_path / 'traj.png'}" in caplog.text


def test_table2_cli_evaluates_each_policy_on_each_column_under_the_given_env(tmp_path):
    main(
        [
            "table2",
            "--policy",
            "orca",
            "--policy",
            "linear",
            "--humans",
            "2",
            "--large",
            "6",
            "--large-radius",
            "4.5",
            "--square",
            "3",
            "--episodes",
            "2",
            "--out",
            str(tmp_path),
            "env=paper",
        ]
    )
    md = (tmp_path / "table2.md").read_text()
    assert (
        md.index("## ORCA") < md.index("## linear")
        and md.count("| metric | circle 2 | circle 6 (r 4.5 m) | square 3 |") == 2
    )
    for policy in ("orca", "linear"):
        for column, scenario, humans in (
            ("circle_2", "circle_crossing", 2),
            ("circle_6_r4.5m", "circle_crossing", 6),
            ("square_3", "square_crossing", 3),
        ):
            m = json.loads((tmp_path / "table2" / policy / column / "metrics.json").read_text())
            assert (m["policy"], m["scenario"], m["num_humans"], m["condition"]) == (policy, scenario, humans, "paper")
    large = (tmp_path / "table2" / "orca" / "circle_6_r4.5m" / "config.yaml").read_text()
    assert "circle_radius: 4.5" in large and "mode: gaussian" in large
    rows = list(csv.DictReader((tmp_path / "table2.csv").open()))
    assert [(r["method"], r["column"]) for r in rows][:3] == [
        ("orca", "circle 2"),
        ("orca", "circle 6 (r 4.5 m)"),
        ("orca", "square 3"),
    ]
    with pytest.raises(SystemExit, match="--policy orca given twice"):
        main(["table2", "--policy", "orca", "--policy", "orca", "--out", str(tmp_path)])


def test_scenarios_cli_evaluates_each_policy_on_each_scene(tmp_path):
    sg_hdrl = "sg_hdrl=experiments/checkpoints/sg_hdrl_circle5.pt"
    scenes = ["--scene", "doorway", "--scene", "circle_pillars"]
    main(["scenarios", "--policy", "orca", "--policy", sg_hdrl, *scenes, "--episodes", "3", "--out", str(tmp_path)])
    md = (tmp_path / "scenarios.md").read_text()
    assert md.index("## doorway (bottleneck) (`env=doorway`, 5 humans)") < md.index("## circle crossing with pillars")
    assert md.count("| ORCA | yes |") == 2 and md.count("| SG-HDRL | no |") == 2
    rows = list(csv.DictReader((tmp_path / "scenarios.csv").open()))
    assert [(r["scene"], r["method"]) for r in rows] == [
        ("doorway", "orca"), ("doorway", "sg_hdrl"), ("circle_pillars", "orca"), ("circle_pillars", "sg_hdrl")
    ]  # fmt: skip
    for r in rows:
        rates = ("success_rate", "collision_human_rate", "collision_obstacle_rate", "timeout_rate")
        assert sum(float(r[k]) for k in rates) == pytest.approx(1.0)
        m = json.loads((tmp_path / "scenarios" / r["scene"] / r["method"] / "metrics.json").read_text())
        assert m["episodes"] == 3 and m["condition"] == {"doorway": "doorway", "circle_pillars": "pillars"}[r["scene"]]
    walls = (tmp_path / "scenarios" / "doorway" / "orca" / "config.yaml").read_text()
    assert "scenario: doorway" in walls and "passage_width: 2.0" in walls
    with pytest.raises(SystemExit, match="--policy orca given twice"):
        main(["scenarios", "--policy", "orca", "--policy", "orca", "--out", str(tmp_path)])


def test_obstacles_cli_has_the_learned_policies_read_the_obstacle_points(tmp_path):
    main(["obstacles", "--scene", "corridor", "--episodes", "2", "--out", str(tmp_path)])
    md = (tmp_path / "obstacles.md").read_text()
    assert md.startswith("# Reading the obstacles\n") and "`env=corridor`" in md
    assert md.count("| yes |") == 6 and "| SG-HDRL, trained among the pillars | yes |" in md
    methods = ["orca", "lm_sarl", "sarl", "sg_hdrl_l", "sg_hdrl", "sg_hdrl_pillars"]
    assert [r["method"] for r in csv.DictReader((tmp_path / "obstacles.csv").open())] == methods
    for method in methods:
        cfg = (tmp_path / "obstacles" / "corridor" / method / "config.yaml").read_text()
        assert "obstacle_points: 4" in cfg and ("obstacle_nodes: true" in cfg) == (method != "orca")
        m = json.loads((tmp_path / "obstacles" / "corridor" / method / "metrics.json").read_text())
        assert m["sees_obstacles"] is True and m["method"] == method
    with pytest.raises(SystemExit, match="--only sarl_x: not a method of this table"):
        main(["obstacles", "--only", "sarl_x", "--out", str(tmp_path)])


@pytest.mark.parametrize(
    "args, expected",
    [
        (["table2", "--episodes", "0"], "argument --episodes: must be >= 1, got 0"),
        (["table2", "--humans", "5", "-3"], "argument --humans: must be >= 0, got -3"),
        (["table2", "--large", "10", "--large-radius", "0"], "argument --large-radius: must be > 0 m, got 0.0"),
        (["animate", "--policy", "orca", "--seed", "x", "--out", "o"], "argument --seed: expected an integer, got 'x'"),
    ],
)
def test_report_arguments_are_checked(capsys, args, expected):
    with pytest.raises(SystemExit) as exit_:
        main(args)
    assert exit_.value.code == 2 and expected in capsys.readouterr().err


def test_values_writes_the_q_values_of_the_step(tmp_path):
    from sgnav.envs.factory import make_env
    from sgnav.policies.sg_hdrl import build_modules, env_transforms

    shipped = ROOT / "experiments/checkpoints/sg_hdrl_l_circle5.pt"
    main(
        [
            "values",
            "--policy",
            f"sg_hdrl_l={shipped}",
            "--seed",
            "1000",
            "--step",
            "0",
            "--out",
            str(tmp_path / "q.png"),
        ]
    )
    rows = list(csv.DictReader((tmp_path / "q.csv").open()))
    ckpt = load_checkpoint(shipped)
    modules = build_modules(ckpt.config.policy)
    ckpt.load_nets(modules.nets())
    env = make_env(eval_config([]).env, 1, 1000, transforms=env_transforms(ckpt.config.policy))
    q = modules.low_value(env.reset())["action_value"][0]
    assert [int(r["action"]) for r in rows] == list(range(81))
    assert [float(r["value"]) for r in rows] == pytest.approx(q.tolist(), rel=1e-5, abs=1e-6)
    assert (float(rows[25]["vx"]), float(rows[25]["vy"])) == pytest.approx((0.0, 1.0), abs=1e-4)  # straight up, v_pref
