"""The fused DQN loss gives torchrl's DQNLoss value and gradients, for both levels and both targets."""

from __future__ import annotations

import pytest
import torch
from torchrl.objectives import DQNLoss

from sgnav.policies.sg_hdrl import build_modules, env_transforms
from sgnav.sim.kinematics import subgoal_offsets
from sgnav.train.collectors import make_collector
from sgnav.train.demonstrator import margin_loss
from sgnav.train.dqn_loss import FusedDQNLoss
from sgnav.train.loop import demo_margin_term, low_level_batch

from .agents import config

HIGH_KEYS = {"action": "subgoal", "action_value": "subgoal_value", "value": "chosen_subgoal_value"}


def _batch(policy: str):
    """Modules and one batch of low-level transitions [8] collected with random actions (5 humans)."""
    cfg = config(f"policy={policy}", "env.num_humans=5")
    torch.manual_seed(0)
    modules = build_modules(cfg.policy)
    modules.low_greedy.eps.fill_(1.0)
    if modules.high_greedy is not None:
        modules.high_greedy.eps.fill_(1.0)
    collector, _ = make_collector("sync", cfg, env_transforms, 2000, modules.policy(explore=True), worker_seed=0)
    data = next(iter(collector))
    collector.shutdown()
    data["demo"] = torch.arange(data.numel()).reshape(data.shape) % 3 == 0
    return modules, low_level_batch(data, policy == "sg_hdrl", 0.1, 0.0, 0.9)


def _losses(value_net, double_dqn: bool, **keys):
    out = []
    for cls in (DQNLoss, FusedDQNLoss):
        loss = cls(value_net, loss_function="l2", delay_value=True, double_dqn=double_dqn, action_space="categorical")
        loss.set_keys(**keys)
        loss.make_value_estimator(gamma=0.9)
        with torch.no_grad():  # targets apart from the online weights, so s' is scored by both networks
            for p in loss.target_value_network_params.values(True, True):
                p.mul_(0.5)
        out.append(loss)
    return out


def _assert_same(theirs, ours, batch):
    lt, lo = theirs(batch.clone())["loss"], ours(batch.clone())["loss"]
    assert lo.item() == pytest.approx(lt.item(), rel=1e-5)
    gt = torch.autograd.grad(lt, list(theirs.value_network_params.values(True, True)))
    go = torch.autograd.grad(lo, list(ours.value_network_params.values(True, True)))
    assert len(gt) == len(go)
    for a, b in zip(gt, go, strict=True):
        assert torch.allclose(a, b, atol=1e-6, rtol=1e-4)


@pytest.mark.parametrize("double_dqn", [True, False])
@pytest.mark.parametrize("policy", ["sg_hdrl_l", "sg_hdrl"])
def test_the_fused_loss_matches_torchrls_low_level(policy, double_dqn):
    modules, batch = _batch(policy)
    _assert_same(*_losses(modules.low_value, double_dqn, reward="low_reward"), batch)


def test_the_fused_loss_matches_torchrls_high_level():
    modules, batch = _batch("sg_hdrl")
    torch.manual_seed(1)
    batch["subgoal"] = torch.randint(0, subgoal_offsets().shape[0], batch.shape)
    _assert_same(*_losses(modules.high_value, True, **HIGH_KEYS), batch)


def test_the_margin_term_reuses_the_online_values_of_the_demonstrations():
    modules, batch = _batch("sg_hdrl_l")
    _, ours = _losses(modules.low_value, True, reward="low_reward")
    q = ours(batch.clone())["action_value"]
    demos = batch[batch["demo"]]
    alone = modules.low_value(demos.select(*modules.low_value.in_keys).clone())["action_value"]
    expected = 2.0 * margin_loss(alone, demos["action"], 0.8)
    assert demo_margin_term(2.0, 0.8)(batch, q).item() == pytest.approx(expected.item(), rel=1e-5)
    none = batch.clone()
    none["demo"].zero_()
    assert demo_margin_term(2.0, 0.8)(none, q).item() == 0.0
