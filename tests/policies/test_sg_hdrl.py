"""SG-HDRL modules: options hold the subgoal, and both DQN targets follow the hand-computed formula."""

from __future__ import annotations

import pytest
import torch
from hydra import compose, initialize_config_dir
from omegaconf import OmegaConf

from sgnav._conf import CONF_DIR
from sgnav.envs.factory import make_env
from sgnav.policies import get_policy
from sgnav.policies.sg_hdrl import build_modules, env_transforms
from sgnav.train.loop import _make_loss
from sgnav.train.option_buffer import OptionTransitions


def config(*overrides):
    with initialize_config_dir(config_dir=CONF_DIR, version_base="1.3"):
        return compose(config_name="config", overrides=list(overrides))


def rollout(policy_name="sg_hdrl", steps=8, num_envs=4):
    cfg = config(f"policy={policy_name}")
    torch.manual_seed(0)
    modules = build_modules(cfg.policy)
    env = make_env(cfg.env, num_envs, 1000, transforms=env_transforms(cfg.policy))
    modules.low_greedy.eps.fill_(0.5)
    if modules.high_greedy is not None:
        modules.high_greedy.eps.fill_(1.0)  # random subgoals on every call: holding must still win
    with torch.no_grad():
        return cfg, modules, env.rollout(steps, modules.policy(explore=True), break_when_any_done=False)


def test_subgoal_is_held_for_the_option_and_fixed_in_the_world():
    _, _, td = rollout()
    step = td["option_step"].squeeze(-1)
    assert step[0].tolist() == [0, 1, 0, 1, 0, 1, 0, 1]
    ongoing = ~td["next", "done"].squeeze(-1)[:, 0::2]  # options not cut by an episode end
    same = td["subgoal"][:, 0::2] == td["subgoal"][:, 1::2]
    assert same[ongoing].all()
    held = (td["subgoal_pos"][:, 0::2] == td["subgoal_pos"][:, 1::2]).all(-1)
    assert held[ongoing].all()
    offset = td["subgoal_pos"] - td["robot_state"][..., 3:5]
    torch.testing.assert_close(td["subgoal_offset"], offset)


def test_ablation_has_no_high_level():
    _, modules, td = rollout("sg_hdrl_l")
    assert modules.high_value is None and "subgoal" not in td.keys()
    assert td["action"].shape == (4, 8)


def test_low_and_high_dqn_targets_are_the_hand_computed_ones():
    cfg, modules, td = rollout(steps=6)
    low_loss, _ = _make_loss(modules.low_value, 0.9, 0.005, False, reward="low_reward")
    low = td.reshape(-1).clone()
    low.set(("next", "subgoal_offset"), low["subgoal_pos"] - low["next", "robot_state"][..., 3:5])
    low.set(("next", "low_reward"), low["next", "reward"] + 0.1 * low["next", "intrinsic_reward"])
    with torch.no_grad():
        q = modules.low_value(low.clone())["action_value"].gather(-1, low["action"].unsqueeze(-1)).squeeze(-1)
        nxt = low["next"].clone()
        q_next = modules.low_value(nxt)["action_value"].max(-1).values
        not_term = (~low["next", "terminated"].squeeze(-1)).float()
        target = low["next", "low_reward"].squeeze(-1) + 0.9 * q_next * not_term
        expected = ((q - target) ** 2).mean()
        torch.testing.assert_close(low_loss(low)["loss"], expected, rtol=1e-5, atol=1e-6)

    high_loss, _ = _make_loss(
        modules.high_value,
        0.98,
        0.005,
        False,
        action="subgoal",
        action_value="subgoal_value",
    )
    high = OptionTransitions(2, ["robot_state", "human_history"])(td)
    with torch.no_grad():
        q = modules.high_value(high.clone())["subgoal_value"].gather(-1, high["subgoal"].unsqueeze(-1)).squeeze(-1)
        q_next = modules.high_value(high["next"].clone())["subgoal_value"].max(-1).values
        not_term = (~high["next", "terminated"].squeeze(-1)).float()
        target = high["next", "reward"].squeeze(-1) + 0.98 * q_next * not_term  # one discount per decision
        torch.testing.assert_close(high_loss(high)["loss"], ((q - target) ** 2).mean(), rtol=1e-5, atol=1e-6)


def test_learned_policies_need_a_checkpoint():
    cfg = config("policy=sg_hdrl")
    with pytest.raises(ValueError, match="policy 'sg_hdrl' is learned: pass checkpoint=PATH"):
        get_policy("sg_hdrl").build(cfg.policy, None, None)


@pytest.mark.parametrize("policy", ["orca", "linear", "sg_hdrl", "sg_hdrl_l"])
def test_every_policy_option_has_the_same_keys(policy):
    keys = set(OmegaConf.to_container(config(f"policy={policy}").policy))
    assert keys == set(OmegaConf.to_container(config("policy=sg_hdrl").policy))
