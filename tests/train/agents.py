"""Shared by the collector and demonstrator tests: a small SG-HDRL-L training config, and a Q-head that
prefers one action whatever it sees."""

from __future__ import annotations

import torch
from hydra import compose, initialize_config_dir

from sgnav._conf import CONF_DIR


def config(*overrides: str):
    with initialize_config_dir(CONF_DIR, version_base="1.3"):
        return compose(
            "config", overrides=["policy=sg_hdrl_l", "train.num_envs=4", "train.steps_per_batch=2", *overrides]
        )


def force_action(modules, action: int) -> None:
    """Make every Q-value but ``action``'s equal, whatever the input (the head's last layer)."""
    last = modules.low_value[0].module.head[-1]
    with torch.no_grad():
        last.weight.zero_()
        last.bias.zero_()
        last.bias[action] = 1.0
