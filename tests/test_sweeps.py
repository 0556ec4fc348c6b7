"""The Table 1 sweeps compose for every policy, the launcher configs compose, config groups are uniform."""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml
from hydra import compose, initialize_config_dir

from sgnav._conf import CONF_DIR, checkpoint_for, run_name
from sgnav.policies import available_policies, get_policy

SWEEPS = Path(__file__).resolve().parents[1] / "experiments" / "sweeps"
TABLE1 = ("orca", "lm_sarl", "sarl", "sg_hdrl_l", "sg_hdrl")


def sweep_cfg(name, *overrides):
    with initialize_config_dir(str(SWEEPS), version_base="1.3"):
        return compose(name, [f"hydra.searchpath=[file://{CONF_DIR}]", *overrides], return_hydra_config=True)


def test_paper_sweep_tests_the_shipped_checkpoints_under_diverse_humans():
    cfg = sweep_cfg("table1_paper", "policy=sg_hdrl", "table1.seed=1")
    assert cfg.env.diversity.mode == "gaussian" and cfg.env.scenario == "circle_crossing"
    assert cfg.checkpoint == "experiments/checkpoints/sg_hdrl_circle5_seed1.pt"
    assert cfg.eval.out == "experiments/results/paper/sg_hdrl_circle5_seed1"


def test_paper5_sweeps_test_the_checkpoints_trained_under_the_paper_conditions():
    cfg = sweep_cfg("table1_paper5", "policy=lm_sarl", "table1.seed=2")
    assert cfg.env.condition == "paper" and cfg.env.diversity.mode == "gaussian"
    assert cfg.checkpoint == "experiments/checkpoints/lm_sarl_paper5_seed2.pt"
    assert cfg.eval.out == "experiments/results/paper_trained/paper/lm_sarl_paper5_seed2"
    assert sweep_cfg("table1_paper5", "policy=orca").checkpoint is None
    assert cfg.hydra.sweeper.params.policy.split(",") == list(TABLE1)
    across = sweep_cfg("table1_paper5_circle", "policy=sg_hdrl")
    assert across.env.condition == "circle" and across.env.diversity.mode == "none"
    assert across.checkpoint == "experiments/checkpoints/sg_hdrl_paper5.pt"
    assert across.eval.out == "experiments/results/paper_trained/circle/sg_hdrl_paper5"
    assert across.hydra.sweeper.params.policy.split(",") == list(TABLE1[1:])


def test_table1_sweep_lists_every_method():
    cfg = sweep_cfg("table1")
    assert cfg.hydra.sweeper.params.policy.split(",") == list(TABLE1)


@pytest.mark.parametrize("policy", TABLE1)
def test_table1_sweep_composes_for_every_policy(policy):
    cfg = sweep_cfg("table1", f"policy={policy}")
    assert cfg.policy.name == policy and cfg.eval.episodes == 500 and cfg.eval.seed == 1000
    assert cfg.env.scenario == "circle_crossing" and cfg.env.num_humans == 5
    assert cfg.eval.out == f"experiments/results/table1/{policy}_circle5"
    assert cfg.checkpoint == (None if policy == "orca" else f"experiments/checkpoints/{policy}_circle5.pt")
    if policy != "orca":
        assert Path(SWEEPS.parents[1] / cfg.checkpoint).is_file(), "every learned method has a shipped checkpoint"
    seeded = sweep_cfg("table1", f"policy={policy}", "table1.seed=2", "hydra/launcher=local")
    assert seeded.eval.out.endswith(f"{policy}_circle5_seed2") and seeded.hydra.launcher.n_jobs == 2


@pytest.mark.parametrize("policy", TABLE1[1:])
def test_training_sweep_composes_for_every_learned_policy(policy):
    cfg = sweep_cfg("table1_train", f"policy={policy}", "seed=1", "hydra/launcher=slurm")
    assert cfg.policy.name == policy and cfg.seed == 1 and cfg.train.progress is False
    assert cfg.hydra.sweep.subdir == f"{policy}_circle5_seed1"
    assert cfg.hydra.launcher._target_.endswith("SlurmLauncher") and cfg.hydra.launcher.gpus_per_node == 0
    assert set(cfg.hydra.sweeper.params.policy.split(",")) == set(TABLE1[1:])
    paper = sweep_cfg("table1_train", f"policy={policy}", "env=paper", "seed=2")
    assert paper.hydra.sweep.subdir == f"{policy}_paper5_seed2" and paper.env.diversity.mode == "gaussian"


def test_resolvers():
    assert run_name("sg_hdrl", "circle", 5) == "sg_hdrl_circle5"
    assert run_name("sarl", "paper", 8, 1) == "sarl_paper8_seed1"
    assert checkpoint_for("orca", "x.pt") is None and checkpoint_for("lm_sarl", "x.pt") == "x.pt"
    with pytest.raises(ValueError, match="unknown policy"):
        checkpoint_for("nope", "x.pt")


@pytest.mark.parametrize("group", ["env", "policy", "logger"])  # launchers follow their plugins' schemas
def test_every_option_of_a_group_has_the_same_keys(group):
    options = {p.stem: yaml.safe_load(p.read_text()) or {} for p in sorted((Path(CONF_DIR) / group).glob("*.yaml"))}
    # Composed, so an option that inherits another (env/paper from env/circle_crossing) is compared whole.
    with initialize_config_dir(CONF_DIR, version_base="1.3"):
        keys = {name: set(compose("config", [f"{group}={name}"])[group]) for name in options}
    first = next(iter(keys.values()))
    assert all(k == first for k in keys.values()), keys
    if group == "policy":
        assert set(options) == set(available_policies())
        assert all(get_policy(name).name == name for name in options)
