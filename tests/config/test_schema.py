"""The schemas against the shipped configs: every option validates, and the bad inputs users hit
(negative speeds, NaN radii, negative or zero times, crowds that do not fit, typos) are refused with
the key, the value and what is allowed. A hypothesis test over random overrides: either that clear
error, or an evaluation whose metrics are valid."""

from __future__ import annotations

import math
from pathlib import Path

import pytest
from hydra import compose, initialize_config_dir
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

from sgnav._conf import CONF_DIR
from sgnav.config import ConfigError, validate_as
from sgnav.config.schema import SCHEMAS

from .cases import REPORTED

ROOT = Path(__file__).resolve().parents[2]
SG_HDRL = ROOT / "experiments" / "checkpoints" / "sg_hdrl_circle5.pt"
SWEEPS = ROOT / "experiments" / "sweeps"


def composed(name: str, *overrides: str, config_dir: str = CONF_DIR):
    with initialize_config_dir(config_dir, version_base="1.3"):
        return compose(name, list(overrides))


def problems(schema: str, name: str, *overrides: str) -> list[str]:
    with pytest.raises(ConfigError) as err:
        validate_as(composed(name, *overrides), schema)
    return err.value.problems


@pytest.mark.parametrize("env", ["circle_crossing", "square_crossing", "paper"])
@pytest.mark.parametrize("policy", ["sg_hdrl", "sg_hdrl_l", "lm_sarl", "sarl"])
def test_every_training_option_validates(env, policy):
    typed = validate_as(composed("config", f"env={env}", f"policy={policy}"), "train")
    assert typed.policy.name == policy and typed.env.time_limit == 25.0


@pytest.mark.parametrize("extra", [[], ["experiment=paper"], ["logger=wandb"], ["logger=none"]])
def test_experiment_and_logger_options_validate(extra):
    validate_as(composed("config", *extra), "train")


def test_the_paper_experiment_overrides_the_train_defaults():
    cfg = composed("config", "experiment=paper")
    assert (cfg.train.lr, cfg.train.lr_end, cfg.train.eps_fraction, cfg.train.total_frames) == (
        1e-5,
        None,
        0.2,
        4_000_000,
    )
    assert composed("config", "experiment=paper", "train.lr=3e-5").train.lr == 3e-5


def test_a_policy_that_names_a_schedule_sets_it_and_overrides_still_win():
    def schedule(*overrides: str) -> tuple[int, float]:
        train = validate_as(composed("config", *overrides), "train").train
        return train.total_frames, train.eps_fraction

    assert schedule("policy=sg_hdrl") == schedule("policy=sarl") == (4_800_000, 0.0625)
    assert schedule("policy=sg_hdrl_l") == (6_000_000, 0.05)
    assert schedule("policy=sg_hdrl_l", "train.total_frames=1000000") == (1_000_000, 0.05)
    assert schedule("policy=sg_hdrl_l", "experiment=paper") == (4_000_000, 0.2)


@pytest.mark.parametrize("policy", ["orca", "linear", "sg_hdrl"])
def test_eval_bench_bridge_validate(policy):
    checkpoint = [f"checkpoint={SG_HDRL}"] if policy == "sg_hdrl" else []
    validate_as(composed("eval", f"policy={policy}", *checkpoint), "eval")
    validate_as(composed("bench"), "bench")
    validate_as(composed("bridge", f"policy={policy}", *checkpoint), "bridge")


@pytest.mark.parametrize("name", ["table1", "table1_paper"])
def test_the_table1_sweep_configs_validate(name):
    for policy in ("orca", "sg_hdrl", "lm_sarl"):
        cfg = composed(name, f"policy={policy}", f"hydra.searchpath=[file://{CONF_DIR}]", config_dir=str(SWEEPS))
        assert validate_as(cfg, "eval").table1.seed == 0


@pytest.mark.parametrize(
    "override, expected",
    [
        *REPORTED,
        ("env.time_limit=0.2", "env.time_limit = 0.2: must be > env.time_step (0.25 s)"),
        ("env.num_humans=-2", "env.num_humans = -2: must be >= 0 and <= 1000"),
        ("env.num_humans=2.5", "env.num_humans = 2.5: must be an integer"),
        (
            "env.scenario=circle",
            "env.scenario = 'circle': must be one of circle_crossing, square_crossing, parallel_traffic, "
            "perpendicular_traffic, corridor, doorway",
        ),
        ("env.reward.collision=2.5", "env.reward.collision = 2.5: must be <= 0"),
        ("env.orca.max_neighbors=0", "env.orca.max_neighbors = 0: must be >= 1"),
        (
            "env.diversity.radius.low=0",
            "env.diversity.radius.low = 0.0: must be > 0 (every drawn value must stay positive)",
        ),
        ("env.diversity.v_pref.mean=2", "env.diversity.v_pref.mean = 2.0: must lie in [low, high] = [1, 1]"),
        (
            "env.diversity.sfm.relaxation_time={mean: 0.5, std: 0.1, low: 0.3, high: 0.7}",
            "env.diversity.sfm.relaxation_time = {'mean': 0.5, 'std': 0.1, 'low': 0.3, 'high': 0.7}: is drawn in "
            "gaussian mode only: null, or mode gaussian",
        ),
        ("eval.episodes=0", "eval.episodes = 0: must be >= 1"),
        ("eval.seed=-1", "eval.seed = -1: must be >= 0 and <= 4294967295"),
        ("eval.gamma=1.5", "eval.gamma = 1.5: must be > 0 and <= 1"),
        ("device=tpu", "device = 'tpu': must be a torch device such as cpu, cuda or cuda:1"),
        ("policy.safety_space=-0.1", "policy.safety_space = -0.1: must be >= 0 (m)"),
        ("policy.name=nope", "policy.name = 'nope': must be one of linear, lm_sarl, orca, sarl, sg_hdrl, sg_hdrl_l"),
        ("+env.robot_vpref=1", "env.robot_vpref: unknown key; did you mean 'env.robot_v_pref'?"),
        ("+eval.episode=3", "eval.episode: unknown key; did you mean 'eval.episodes'?"),
        ("env.num_humans_min=6", "env.num_humans_min = 6: must be <= env.num_humans (5)"),
        ("env.sensor.lidar.beams=-1", "env.sensor.lidar.beams = -1: must be >= 0"),
        ("env.sensor.lidar.dropout=1", "env.sensor.lidar.dropout = 1: must be >= 0 and < 1"),
    ],
)
def test_bad_eval_inputs_are_refused_by_name(override, expected):
    assert problems("eval", "eval", "policy=orca", override) == [expected]


@pytest.mark.parametrize(
    "override, expected",
    [
        (
            "env.diversity.hsfm.b.low=0",
            "env.diversity.hsfm.b.low = 0.0: must be > 0 (every drawn value must stay positive)",
        ),
        (
            "env.diversity.sfm.social_factor.low=-1",
            "env.diversity.sfm.social_factor.low = -1.0: must be >= 0 (every drawn value must stay non-negative)",
        ),
    ],
)
def test_bad_social_force_spreads_are_refused_by_name(override, expected):
    assert problems("eval", "eval", "policy=orca", "env=paper", override) == [expected]


def test_a_crowd_that_does_not_fit_is_refused_before_any_work():
    (found,) = problems("eval", "eval", "policy=orca", "env.num_humans=40")
    assert found.startswith("env.num_humans = 40: does not fit the circle_crossing scene (circle_radius 4 m;")
    (found,) = problems("eval", "eval", "policy=orca", "env=square_crossing", "env.square_width=1.0")
    assert found.startswith("env.num_humans = 5: does not fit the square_crossing scene (square_width 1 m;")
    (found,) = problems("bench", "bench", "bench.crowds=[{num_humans: 30, circle_radius: 4.0}]")
    assert found.startswith("bench.crowds[0].num_humans = 30: does not fit the circle_crossing scene")


def test_bad_obstacle_geometry_and_blocked_spawns_are_refused():
    clockwise = "env.obstacles=[[[0.5,-0.5],[-0.5,-0.5],[-0.5,0.5]],[[1,1]]]"
    assert problems("eval", "eval", "policy=orca", clockwise) == [
        "env.obstacles.0 = [[0.5, -0.5], [-0.5, -0.5], [-0.5, 0.5]]: vertices must be counter-clockwise "
        "(signed area -0.5 m^2); reverse their order",
        "env.obstacles.1 = [[1.0, 1.0]]: needs at least 2 vertices (a segment), got 1",
    ]
    on_the_start = "env.obstacles=[[[-0.5,-4.5],[0.5,-4.5],[0.5,-3.5],[-0.5,-3.5]]]"
    found = problems("eval", "eval", "policy=orca", on_the_start)
    assert [p.split(": ", 1)[1] for p in found] == [
        "the robot's start or goal is within robot_radius of an obstacle (the scenario's walls included)",
        "a human of the first 16 scenarios starts or ends in an obstacle",
    ]
    pillar = "env.obstacles=[[[-0.5,-0.5],[0.5,-0.5],[0.5,0.5],[-0.5,0.5]],[[2,2],[2,3]]]"
    typed = validate_as(composed("eval", "policy=orca", pillar, "env.obstacle_points=4"), "eval")
    assert len(typed.env.obstacles) == 2 and typed.env.obstacle_points == 4
    (found,) = problems("eval", "eval", "policy=orca", "env.obstacle_points=-1")
    assert found.startswith("env.obstacle_points = -1: must be >= 0")
    assert validate_as(composed("bridge", "policy=orca", pillar), "bridge").env.obstacles
    assert validate_as(composed("bridge", "policy=orca", "env=corridor"), "bridge").env.scenario == "corridor"
    (found,) = problems("bridge", "bridge", "policy=orca", pillar, "env.obstacle_points=4")
    assert found.endswith(
        "the bridge's robot observes the cars only (the fleet publishes car states, no obstacle points): 0"
    )


def test_policy_keys_checkpoints_and_training_rules():
    assert problems("eval", "eval", "policy=sg_hdrl") == [
        "checkpoint = null: must be set: policy sg_hdrl needs checkpoint=PATH"
    ]
    assert problems("eval", "eval", "policy=sg_hdrl", "checkpoint=/nonexistent.pt") == [
        "checkpoint = '/nonexistent.pt': must be an existing checkpoint file"
    ]
    assert problems("train", "config", "policy=sg_hdrl", "policy.history=null") == [
        "policy.history = null: must be set for policy sg_hdrl"
    ]
    assert problems("train", "config", "policy=orca") == [
        "policy.name = 'orca': must be a learned policy (one that runs from a checkpoint)"
    ]
    assert problems("train", "config", "train.batch_size=300000") == [
        "train.batch_size = 300000: must be <= train.buffer_size (200000)"
    ]
    assert problems("train", "config", "train.resume=/nonexistent.pt", "train.out=/tmp") == [
        "train.resume = '/nonexistent.pt': must be an existing checkpoint file"
    ]
    assert problems("train", "config", "train.total_frames=1000") == [
        "train.warmup_frames = 2000: must be < train.total_frames (1000), or nothing learns"
    ]
    assert problems("bridge", "bridge", "role=world", "safety.cmd_timeout=0.2", "clock.state_hz=2") == [
        "safety.cmd_timeout = 0.2: must be > env.time_step (0.25 s), the robot's command period, or cars never move",
        "safety.state_timeout = 0.3: must be > 1 / clock.state_hz (0.5 s), the state period",
    ]
    assert problems("bridge", "bridge", "role=world", "car_id=Car-1") == ["car_id = 'Car-1': must match [a-z0-9_]+"]
    assert problems("bridge", "bridge", "role=world", "world.freeze_car=car_0") == [
        "world.freeze_at = null: must be set together with world.freeze_car (both or neither)"
    ]


def test_obstacle_nodes_need_obstacle_points_and_a_learned_network():
    assert problems("train", "config", "env=corridor", "policy.obstacle_nodes=true") == [
        "policy.obstacle_nodes = true: reads env.obstacle_points: set env.obstacle_points > 0 (e.g. 4)"
    ]
    assert problems("eval", "eval", "policy=orca", "env.obstacle_points=4", "policy.obstacle_nodes=true") == [
        "policy.obstacle_nodes = true: is for the learned networks (lm_sarl, sarl, sg_hdrl, sg_hdrl_l): null"
    ]
    ok = ("env=corridor", "env.obstacle_points=4", "policy.obstacle_nodes=true")
    for policy in ("sg_hdrl", "sg_hdrl_l", "lm_sarl", "sarl"):
        validate_as(composed("config", *ok, f"policy={policy}"), "train")
    validate_as(composed("eval", *ok, "policy=sg_hdrl", f"checkpoint={SG_HDRL}"), "eval")


def test_an_output_folder_that_cannot_be_written_is_refused(tmp_path):
    blocker = tmp_path / "a_file"
    blocker.write_text("")
    assert problems("eval", "eval", "policy=orca", f"eval.out={blocker}/out") == [
        f"eval.out = '{blocker}/out': cannot be created: '{blocker}' is a file"
    ]
    assert problems("eval", "eval", "policy=orca", f"eval.out={blocker}") == [
        f"eval.out = '{blocker}': must be a folder, not a file"
    ]
    assert problems("train", "config", f"train.out={blocker}/run") == [
        f"train.out = '{blocker}/run': cannot be created: '{blocker}' is a file"
    ]


def test_every_cli_has_a_schema():
    assert set(SCHEMAS) == {"train", "eval", "bench", "bridge"}


BAD = [-1.0, 0.0, math.nan, math.inf, "x", True, None]


def values(*valid):
    """Half valid values of a key, half values that must be refused."""
    return st.one_of(st.sampled_from(valid), st.sampled_from(BAD))


OVERRIDE_KEYS = {
    "env.num_humans": values(0, 1, 3, 5, 8) | st.just(2.5),
    "env.time_step": values(0.1, 0.25, 0.5),
    "env.time_limit": values(5.0, 25.0),
    "env.robot_radius": values(0.1, 0.3, 0.5),
    "env.robot_v_pref": values(0.5, 1.0, 2.0),
    "env.human_radius": values(0.1, 0.3, 0.45),
    "env.human_v_pref": values(0.5, 1.0, 1.5),
    "env.circle_radius": values(0.5, 4.0, 6.0),
    "env.discomfort_dist": values(0.0, 0.2, 0.5),
    "env.reward.success": values(1.0, 10.0),
    "env.reward.collision": values(-2.5, 0.0),
    "env.orca.time_horizon": values(1.0, 5.0),
    "env.orca.max_neighbors": values(1, 10),
    "eval.episodes": values(1, 2, 3),
    "eval.num_envs": values(1, 2, 500),
    "eval.gamma": values(0.5, 0.9, 1.0),
    "policy.safety_space": values(0.0, 0.15),
    "env.scenario": values("circle_crossing", "square_crossing") | st.just("square"),
}


def hydra_value(v) -> str:
    if v is None:
        return "null"
    if isinstance(v, bool):
        return str(v).lower()
    return str(v)


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(st.lists(st.sampled_from(sorted(OVERRIDE_KEYS)), min_size=1, max_size=4, unique=True).flatmap(
    lambda keys: st.fixed_dictionaries({k: OVERRIDE_KEYS[k] for k in keys})
))  # fmt: skip
def test_random_overrides_give_a_clear_error_or_valid_metrics(tmp_path, overrides):
    from sgnav.eval.evaluate import evaluate

    args = [f"{k}={hydra_value(v)}" for k, v in overrides.items()]
    cfg = composed("eval", "policy=orca", "eval.episodes=2", "eval.progress=false", f"eval.out={tmp_path}", *args)
    try:
        metrics = evaluate(cfg)
    except ConfigError as err:
        event("refused")
        assert err.problems
        for line in err.problems:  # each names a key that was overridden (or the rule's own key)
            key = line.split(" ")[0].rstrip(":")
            assert key in overrides or key.startswith(("env.", "eval.")), line
            assert " = " in line or "unknown key" in line, line
        return
    event("evaluated")
    episodes = metrics["episodes"]
    assert episodes == cfg.eval.episodes
    rates = [metrics["success_rate"], metrics["collision_rate"], metrics["timeout_rate"]]
    assert all(0 <= r <= 1 for r in rates) and sum(rates) == pytest.approx(1)
    assert 0 <= metrics["danger_frequency"] <= 1 and math.isfinite(metrics["path_length_mean"])
    assert (tmp_path / "metrics.json").is_file()


def test_robot_kinematics_are_checked_and_the_bridge_keeps_a_holonomic_robot():
    (found,) = problems("eval", "eval", "policy=orca", "env.robot.kinematics=tank")
    assert found.startswith("env.robot.kinematics = 'tank'")
    (found,) = problems("eval", "eval", "policy=orca", "env.robot.rotation_limit=0")
    assert found.startswith("env.robot.rotation_limit = 0")
    typed = validate_as(composed("eval", "policy=orca", "env.robot.kinematics=diff_drive"), "eval")
    assert typed.env.robot.kinematics == "diff_drive" and typed.env.robot.wheel_base == 0.7
    (found,) = problems("bridge", "bridge", "policy=orca", "env.robot.kinematics=unicycle")
    assert found.endswith("whose cmd_vel is a holonomic velocity: holonomic")


def test_the_bridge_refuses_what_its_fleet_cannot_be():
    (found,) = problems("bridge", "bridge", "policy=orca", "env.num_humans_min=2")
    assert found.endswith("one car per human, the same every episode: leave it null")
    (found,) = problems("bridge", "bridge", "policy=orca", "env.sensor.range=4")
    assert found.startswith("env.sensor = ") and found.endswith("by motion capture: leave the defaults")
    (found,) = problems("bridge", "bridge", "policy=orca", "env.sensor.lidar.beams=36")
    assert found.endswith("the bridge has no LiDAR: leave it 0")
    validate_as(composed("bridge", "policy=orca"), "bridge")  # the defaults pass
