"""sgnav.policies.attention: the robot's attention over the humans, where the policy has some."""

from __future__ import annotations

from pathlib import Path

import torch
from hydra import compose, initialize_config_dir

from sgnav._conf import CONF_DIR
from sgnav.envs.factory import make_env
from sgnav.policies import get_policy
from sgnav.policies.attention import attention_reader

SG_HDRL = Path(__file__).resolve().parents[2] / "experiments" / "checkpoints" / "sg_hdrl_circle5.pt"


def config(*overrides):
    with initialize_config_dir(config_dir=CONF_DIR, version_base="1.3"):
        return compose(config_name="eval", overrides=list(overrides))


def test_orca_has_no_attention():
    cfg = config("policy=orca")
    entry = get_policy("orca")
    env = make_env(cfg.env, 1, 0, action_type=entry.action_type)
    assert attention_reader(entry.build(cfg.policy, env.cfg, None)) is None


def test_the_shipped_sg_hdrl_attends_to_every_human_with_the_robot_taking_the_rest():
    torch.manual_seed(0)
    cfg = config("policy=sg_hdrl")
    entry = get_policy("sg_hdrl")
    env = make_env(cfg.env, 3, 1000, transforms=entry.transforms(cfg.policy))
    read = attention_reader(entry.build(cfg.policy, env.base_env.cfg, str(SG_HDRL)))
    w = read(env.reset())
    assert w.shape == (3, cfg.env.num_humans)
    assert (w > 0).all() and (w.sum(-1) < 1).all()
