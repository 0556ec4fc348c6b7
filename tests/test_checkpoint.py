"""Checkpoints: round trip, and one clear message for each way loading can go wrong."""

from __future__ import annotations

import pytest
import torch
from omegaconf import OmegaConf
from torch import nn

from sgnav.checkpoint import load_checkpoint, save_checkpoint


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
