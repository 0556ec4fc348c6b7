"""Check order and the values of paper Eq. 8."""

from __future__ import annotations

import torch

from sgnav.sim.rewards import Outcome, RewardConfig, outcome_and_reward


def test_check_order_and_rewards():
    t, f = True, False
    timeout = torch.tensor([t, f, f, f, f, f])
    collision = torch.tensor([t, t, f, f, f, f])
    reached = torch.tensor([t, t, t, f, f, f])
    d_min = torch.tensor([-0.1, -0.1, 0.1, 0.1, 0.2, 0.5])
    outcome, reward = outcome_and_reward(timeout, collision, reached, d_min, 0.25, RewardConfig())
    assert outcome.tolist() == [Outcome.TIMEOUT, Outcome.COLLISION, Outcome.SUCCESS, 0, 0, 0]
    # (0.1 - 0.2) * 5 * 0.25 = -0.125; d_min = 0.2 is not discomfort (strict <).
    torch.testing.assert_close(reward, torch.tensor([0.0, -2.5, 10.0, -0.125, 0.0, 0.0]))


def test_crowdnav_scale_is_a_config_choice():
    crowdnav = RewardConfig(success_reward=1.0, collision_penalty=-0.25, discomfort_penalty_factor=0.5)
    f = torch.tensor([False])
    _, reward = outcome_and_reward(f, f, f, torch.tensor([0.1]), 0.25, crowdnav)
    torch.testing.assert_close(reward, torch.tensor([-0.0125]))
