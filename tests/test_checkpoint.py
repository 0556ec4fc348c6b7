"""Checkpoints: round trip, one clear message for each way loading can go wrong, and the shipped
checkpoints as a compatibility contract of the format."""

from __future__ import annotations

import re
from pathlib import Path

import pytest
import torch
from hydra import compose, initialize_config_dir
from omegaconf import OmegaConf
from torch import nn

from sgnav._conf import CONF_DIR, run_name
from sgnav.checkpoint import FORMAT, FORMAT_VERSION, format_version, load_checkpoint, save_checkpoint

SHIPPED = Path(__file__).resolve().parents[1] / "experiments" / "checkpoints"
# Table 1's grid under both training conditions (three seeds of each learned method), plus SG-HDRL trained
# with experiment=paper.
SHIPPED_NAMES = {
    run_name(policy, condition, 5, seed)
    for policy in ("lm_sarl", "sarl", "sg_hdrl", "sg_hdrl_l")
    for condition in ("circle", "paper")
    for seed in (0, 1, 2)
} | {"sg_hdrl_circle5_paperhp", "sg_hdrl_pillars5_obstacles"}
ENVS = {"circle": "circle_crossing", "paper": "paper", "pillars": "circle_pillars"}
"""The condition a shipped checkpoint's name gives (``<policy>_<condition>5...``) -> its env preset."""


def test_round_trip_and_atomic_write(tmp_path):
    net = nn.Linear(3, 2)
    path = save_checkpoint(
        tmp_path / "a.pt",
        "sg_hdrl",
        OmegaConf.create({"x": 1}),
        {"nets": {"low": net.state_dict()}, "counters": {"frames": 7}},
    )
    assert not (tmp_path / "a.pt.tmp").exists()
    ckpt = load_checkpoint(path, expected_policy="sg_hdrl")
    assert ckpt.policy == "sg_hdrl" and ckpt.config.x == 1 and ckpt.state["counters"]["frames"] == 7
    other = nn.Linear(3, 2)
    ckpt.load_nets({"low": other})
    torch.testing.assert_close(other.weight, net.weight)


def test_other_policy_is_named(tmp_path):
    save_checkpoint(tmp_path / "a.pt", "sg_hdrl", OmegaConf.create({}), {"nets": {}})
    with pytest.raises(ValueError, match="checkpoint is for policy 'sg_hdrl', but policy 'sg_hdrl_l' was requested"):
        load_checkpoint(tmp_path / "a.pt", expected_policy="sg_hdrl_l")


def test_shape_mismatch_names_both_shapes(tmp_path):
    save_checkpoint(tmp_path / "a.pt", "sg_hdrl", OmegaConf.create({}), {"nets": {"low": nn.Linear(3, 2).state_dict()}})
    with pytest.raises(ValueError, match=r"'weight' expected shape \(4, 3\), found \(2, 3\)"):
        load_checkpoint(tmp_path / "a.pt").load_nets({"low": nn.Linear(3, 4)})


def test_missing_corrupt_and_foreign_files(tmp_path):
    with pytest.raises(ValueError, match="does not exist"):
        load_checkpoint(tmp_path / "nope.pt")
    (tmp_path / "bad.pt").write_bytes(b"not a checkpoint")
    with pytest.raises(ValueError, match="is not a readable torch file"):
        load_checkpoint(tmp_path / "bad.pt")
    torch.save({"weights": 1}, tmp_path / "foreign.pt")
    with pytest.raises(ValueError, match="expected an sgnav checkpoint"):
        load_checkpoint(tmp_path / "foreign.pt")


def test_every_checkpoint_carries_its_format_version(tmp_path):
    save_checkpoint(tmp_path / "a.pt", "sg_hdrl", OmegaConf.create({}), {"nets": {}})
    payload = torch.load(tmp_path / "a.pt", weights_only=False)
    assert payload["format"] == FORMAT and format_version(payload["format"]) == FORMAT_VERSION == 1
    assert format_version("sgnav-checkpoint-12") == 12
    assert format_version("sgnav-checkpoint-x") is None and format_version("other-checkpoint-1") is None


@pytest.mark.parametrize("version, hint", [(2, "upgrade sgnav to read it"), (0, "re-train")])
def test_unknown_format_version_is_named(tmp_path, version, hint):
    save_checkpoint(tmp_path / "a.pt", "sg_hdrl", OmegaConf.create({}), {"nets": {}})
    payload = torch.load(tmp_path / "a.pt", weights_only=False)
    payload.update(format=f"sgnav-checkpoint-{version}", sgnav_version="9.9.9")
    torch.save(payload, tmp_path / "b.pt")
    with pytest.raises(
        ValueError, match=rf"format version {version} \(written by sgnav 9.9.9\).*reads format version 1; {hint}"
    ):
        load_checkpoint(tmp_path / "b.pt")


def test_missing_field_is_named(tmp_path):
    torch.save({"format": FORMAT, "policy": "sg_hdrl", "config": {}}, tmp_path / "a.pt")
    with pytest.raises(ValueError, match="format version 1 lacks sgnav_version, state"):
        load_checkpoint(tmp_path / "a.pt")


def test_the_shipped_checkpoints_are_all_there():
    assert SHIPPED_NAMES <= {p.stem for p in SHIPPED.glob("*.pt")}


@pytest.mark.parametrize("path", sorted(SHIPPED.glob("*.pt")), ids=lambda p: p.stem)
def test_shipped_checkpoint_loads_and_drives(path, tmp_path):
    """The contract of the format: every shipped checkpoint reads, builds its policy and reaches goals."""
    from sgnav.eval.evaluate import evaluate

    ckpt = load_checkpoint(path)
    named = re.fullmatch(rf"{ckpt.policy}_(circle|paper|pillars)5(_seed\d+|_paperhp|_unicycle|_obstacles)?", path.stem)
    assert ckpt.format_version == FORMAT_VERSION and named, f"{path.stem} is not a run name of {ckpt.policy}"
    env = ENVS[named.group(1)]
    assert (ckpt.config.env.diversity.mode if "diversity" in ckpt.config.env else "none") == (
        "gaussian" if env == "paper" else "none"
    ), "the name's condition is the one it was trained in"
    with initialize_config_dir(CONF_DIR, version_base="1.3"):
        overrides = [f"env={env}", f"policy={ckpt.policy}", f"checkpoint={path}", "eval.episodes=8"]
        # a variant for another robot is named for it and driven on it
        overrides += ["env.robot.kinematics=unicycle"] if named.group(2) == "_unicycle" else []
        # a variant reading the obstacle points is named for it and reads them
        overrides += ["env.obstacle_points=4", "policy.obstacle_nodes=true"] if named.group(2) == "_obstacles" else []
        cfg = compose("eval", [*overrides, f"eval.out={tmp_path}"])
    metrics = evaluate(cfg)
    assert metrics["episodes"] == 8 and metrics["success_rate"] >= 0.5
