"""sgnav's DQN loss gives torchrl's DQNLoss value and gradients, for both levels and both targets, and takes
the state a checkpoint of torchrl's loss holds (sgnav.train.dqn)."""

from __future__ import annotations

import copy

import pytest
import torch
from torchrl.objectives import DQNLoss as TorchRLDQNLoss

from sgnav.policies.sg_hdrl import build_modules, env_transforms
from sgnav.sim.kinematics import subgoal_offsets
from sgnav.train.collectors import make_collector
from sgnav.train.demonstrator import margin_loss
from sgnav.train.dqn import DQNLoss, PolyakUpdate, from_torchrl_state
from sgnav.train.loop import demo_margin_term, low_level_batch

from .agents import config

HIGH_KEYS = {"action": "subgoal", "action_value": "subgoal_value"}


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
    data["demo"] = (torch.arange(data.numel()).reshape(data.shape) % 3 == 0).unsqueeze(-1)
    return modules, low_level_batch(data, policy == "sg_hdrl", 0.1, 0.0, 0.9)


def _losses(value_net, double_dqn: bool, **keys):
    """torchrl's loss and ours on one network, with the same target weights, apart from the online ones."""
    theirs = TorchRLDQNLoss(value_net, loss_function="l2", delay_value=True, double_dqn=double_dqn,
                            action_space="categorical")  # fmt: skip
    value = {"value": "chosen_subgoal_value"} if keys.get("action") == "subgoal" else {}
    theirs.set_keys(**keys, **value)
    theirs.make_value_estimator(gamma=0.9)
    with torch.no_grad():
        for p in theirs.target_value_network_params.values(True, True):
            p.mul_(0.5)
    ours = DQNLoss(value_net, 0.9, double_dqn, **keys)
    ours.load_state_dict(from_torchrl_state(theirs.state_dict()))
    return theirs, ours


def _assert_same(theirs, ours, batch):
    lt, lo = theirs(batch.clone())["loss"], ours(batch.clone())["loss"]
    assert lo.item() == pytest.approx(lt.item(), rel=1e-5)
    gt = torch.autograd.grad(lt, list(theirs.value_network_params.values(True, True)))
    go = torch.autograd.grad(lo, list(ours.value_network.parameters()))
    assert len(gt) == len(go)
    for a, b in zip(gt, go, strict=True):
        assert a.shape == b.shape
        torch.testing.assert_close(a, b, atol=1e-6, rtol=1e-4)


@pytest.mark.parametrize("double_dqn", [True, False])
@pytest.mark.parametrize("policy", ["sg_hdrl_l", "sg_hdrl"])
def test_the_loss_matches_torchrls_low_level(policy, double_dqn):
    modules, batch = _batch(policy)
    _assert_same(*_losses(modules.low_value, double_dqn, reward="low_reward"), batch)


def test_the_loss_matches_torchrls_high_level():
    modules, batch = _batch("sg_hdrl")
    torch.manual_seed(1)
    batch["subgoal"] = torch.randint(0, subgoal_offsets().shape[0], batch.shape)
    _assert_same(*_losses(modules.high_value, True, **HIGH_KEYS), batch)


def test_the_soft_update_matches_torchrls_and_moves_the_target_network_alone():
    from torchrl.objectives import SoftUpdate

    modules, _ = _batch("sg_hdrl_l")
    theirs, ours = _losses(modules.low_value, True, reward="low_reward")
    ours.value_network = copy.deepcopy(modules.low_value)  # two online networks, moved alike
    ours_update, theirs_update = PolyakUpdate(ours, 0.05), SoftUpdate(theirs, tau=0.05)
    assert not any(p.requires_grad for p in ours.target_network.parameters())
    for _ in range(3):  # move the online weights, then update the targets
        with torch.no_grad():
            for net in (ours.value_network, modules.low_value):
                for p in net.parameters():
                    p.add_(torch.linspace(-1, 1, p.numel()).reshape(p.shape))
        online = [p.detach().clone() for p in ours.value_network.parameters()]
        ours_update.step()
        theirs_update.step()
        assert all(torch.equal(p, o) for p, o in zip(ours.value_network.parameters(), online, strict=True))
    ours_t = list(ours.target_network.parameters())
    theirs_t = list(theirs.target_value_network_params.values(True, True))
    assert len(ours_t) == len(theirs_t)
    for a, b in zip(ours_t, theirs_t, strict=True):
        torch.testing.assert_close(a, b, atol=1e-6, rtol=1e-5)
    # A resumed run loads the loss's state in place: the update's lists still move the loss's own target.
    ours.load_state_dict(from_torchrl_state(theirs.state_dict()))
    before = [p.detach().clone() for p in ours.target_network.parameters()]
    ours_update.step()
    assert any(not torch.equal(b, p) for b, p in zip(before, ours.target_network.parameters(), strict=True))


def test_the_margin_term_reads_the_losss_online_values_of_the_demonstrations():
    modules, batch = _batch("sg_hdrl_l")
    _, ours = _losses(modules.low_value, True, reward="low_reward")
    q = ours(batch.clone())["action_value"]
    demo = batch["demo"].reshape(-1)
    alone = modules.low_value(batch[demo].select(*modules.low_value.in_keys).clone())["action_value"]
    expected = 2.0 * margin_loss(alone, batch["action"][demo], 0.8)
    assert demo_margin_term(2.0, 0.8)(batch, q).item() == pytest.approx(expected.item(), rel=1e-5)
    none = batch.clone()
    none["demo"].zero_()
    assert demo_margin_term(2.0, 0.8)(none, q).item() == 0.0


def test_an_optimiser_state_of_torchrls_loss_fits_the_online_network():
    """Checkpoints before this loss hold Adam's state over torchrl's loss.parameters(): the online
    network's parameters in the same order, which a resumed run's optimiser takes."""
    modules, _ = _batch("sg_hdrl")
    for net in (modules.low_value, modules.high_value):
        theirs = TorchRLDQNLoss(net, loss_function="l2", delay_value=True, action_space="categorical")
        assert [p.shape for p in theirs.parameters()] == [p.shape for p in net.parameters()]
        assert all(a is b for a, b in zip(theirs.parameters(), net.parameters(), strict=True))


def test_a_run_resumes_from_a_checkpoint_whose_losses_are_torchrls_as_from_its_own(tmp_path):
    """last.pt as sgnav wrote it before this loss (both levels' states torchrl DQNLoss state dicts, its Adam
    states over that loss's parameters) resumes into the very run the same checkpoint in today's layout
    gives (a sync run is reproducible)."""
    from sgnav.checkpoint import load_checkpoint, save_checkpoint

    from .test_loop import TINY, run

    out = tmp_path / "run"
    tiny = [*TINY[:-2], "train.threads=1"]
    run("sgnav.train", "policy=sg_hdrl", f"train.out={out}", "train.total_frames=64", *tiny)
    ckpt = load_checkpoint(out / "last.pt", expected_policy="sg_hdrl")
    modules = build_modules(ckpt.config.policy)
    ckpt.load_nets(modules.nets())
    for level, net in (("low", modules.low_value), ("high", modules.high_value)):
        theirs = TorchRLDQNLoss(net, loss_function="l2", delay_value=True, action_space="categorical")
        saved = ckpt.state[f"{level}_loss"]
        with torch.no_grad():  # the saved targets, in torchrl's layout
            for key, p in theirs.target_value_network_params.flatten_keys(".").items():
                p.copy_(saved["target_network." + key])
        ckpt.state[f"{level}_loss"] = theirs.state_dict()
    old = tmp_path / "old.pt"
    save_checkpoint(old, "sg_hdrl", ckpt.config, ckpt.state)
    ends = []
    for name, start in (("from_own", out / "last.pt"), ("from_torchrl", old)):
        args = [f"train.out={tmp_path / name}", f"train.resume={start}", "train.total_frames=128"]
        run("sgnav.train", "policy=sg_hdrl", *args, *tiny)
        ends.append(load_checkpoint(tmp_path / name / "last.pt").state)
    assert ends[0]["counters"]["frames"] == ends[1]["counters"]["frames"] == 128
    nets = [{f"{n}.{k}": v for n, sd in end["nets"].items() for k, v in sd.items()} for end in ends]
    for part, (a, b) in [("nets", nets), *((p, (ends[0][p], ends[1][p])) for p in ("low_loss", "high_loss"))]:
        assert a.keys() == b.keys()
        assert all(torch.equal(a[k], b[k]) for k in a), part
