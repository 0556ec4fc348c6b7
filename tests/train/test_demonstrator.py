"""The ORCA demonstrator drives only while active, snapped to the discrete actions; DQfD's margin loss."""

from __future__ import annotations

import pytest
import torch
from tensordict.nn import TensorDictSequential

from sgnav.policies.sg_hdrl import build_modules, env_transforms
from sgnav.train.collectors import make_collector
from sgnav.train.demonstrator import OrcaDemonstrator, margin_loss

from .agents import config, force_action


def test_the_demonstrator_drives_only_while_active():
    cfg = config("env.num_humans=0")
    modules = build_modules(cfg.policy)
    force_action(modules, 5)
    modules.low_greedy.eps.fill_(0.0)
    collector, env = make_collector("sync", cfg, env_transforms, 2000, modules.policy(explore=True), worker_seed=0)
    demo = OrcaDemonstrator(env.base_env.cfg, 0.15, env.base_env.actions)
    policy = TensorDictSequential(modules.policy(explore=True), demo)
    td = env.reset()
    assert policy(td.clone())["action"].unique().tolist() == [5]
    demo.active.fill_(True)
    driven = policy(td.clone())["action"]
    # With nobody about, ORCA keeps its preferred velocity: straight up (+y) to the goal at v_pref,
    # the nearest of the 81 actions is the fastest one at heading pi/2 (rotation 4 of 16, speed 5 of 5).
    assert driven.tolist() == [1 + 4 * 5 + 4] * 4
    assert torch.allclose(
        env.base_env.actions[driven], torch.tensor([0.0, 1.0], dtype=env.base_env.actions.dtype), atol=1e-6
    )


def test_margin_loss_by_hand():
    q = torch.tensor([[1.0, 2.0, 0.5], [3.0, 2.0, 0.5]])
    # Row 1: max(1, 2 + 0.8, 0.5 + 0.8) - 1 = 1.8; row 2: the demonstrated action leads by more than 0.8: 0.
    assert margin_loss(q, torch.tensor([0, 0]), 0.8).item() == pytest.approx((1.8 + 0.0) / 2)
    assert margin_loss(q, torch.tensor([1, 1]), 0.8).item() == pytest.approx((0.0 + 1.8) / 2)
