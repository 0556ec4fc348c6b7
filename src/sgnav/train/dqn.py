"""The DQN loss of one level and its soft target update: torchrl's :class:`~torchrl.objectives.DQNLoss`
(squared TD(0) error, categorical actions, a delayed target network, double DQN when asked), with the
target network as a module of its own.

torchrl's loss keeps the online and target parameters as TensorDicts and swaps them into the one
network at each of its three passes (online on s, online on s' for the argmax, target on s'). At
SG-HDRL's sizes (batch 100, layers of at most 150 units) the swaps cost a tenth (SG-HDRL-L) to a fifth
(SG-HDRL) of an update (``make bench``'s ``dqn_update_ms``). Here each network is called as it is: the
same passes, values and gradients (``tests/train/test_dqn.py``). The loss also returns the online
Q-values of s, so a term added to it (the demonstrations' margin) needs no fourth pass.
"""

from __future__ import annotations

import copy
from collections.abc import Mapping

import torch
from tensordict import TensorDict, TensorDictBase
from tensordict.nn import TensorDictModuleBase
from torch import nn


class DQNLoss(nn.Module):
    """The DQN loss of ``value_network``, a module that writes ``action_value`` [B, A] and its greedy
    ``action`` [B] from its ``in_keys``; the target network starts as a copy of it.

    ``forward(batch)`` takes transitions [B] with ``action``, ``("next", reward)`` [B, 1] and
    ``("next", "terminated")`` [B, 1] beside the observations of s and s'; it returns ``loss`` (the mean
    squared TD(0) error, target ``r + gamma * (1 - terminated) * Q'(s', a')``) and ``action_value``, the
    online Q-values of s (with gradients). ``a'``: the online network's greedy action with
    ``double_dqn``, else the target's.
    """

    def __init__(
        self,
        value_network: TensorDictModuleBase,
        gamma: float,
        double_dqn: bool,
        *,
        action: str = "action",
        action_value: str = "action_value",
        reward: str = "reward",
    ) -> None:
        super().__init__()
        self.value_network = value_network
        self.target_network = copy.deepcopy(value_network).requires_grad_(False)
        self.gamma, self.double_dqn = float(gamma), bool(double_dqn)
        self.action_key, self.action_value_key, self.reward_key = action, action_value, reward
        self.in_keys = list(value_network.in_keys)

    def forward(self, batch: TensorDictBase) -> TensorDict:
        q = self.value_network(batch.select(*self.in_keys, strict=False))[self.action_value_key]
        action = batch[self.action_key]
        chosen = q.gather(-1, action.unsqueeze(-1) if action.ndim < q.ndim else action).squeeze(-1)
        with torch.no_grad():
            nxt = batch["next"].select(*self.in_keys, strict=False)
            q_next = self.target_network(nxt.clone(False))[self.action_value_key]
            if self.double_dqn:
                greedy = self.value_network(nxt)[self.action_key]
                next_value = q_next.gather(-1, greedy.unsqueeze(-1) if greedy.ndim < q_next.ndim else greedy)
            else:
                next_value = q_next.max(-1, keepdim=True).values
            live = (~batch["next", "terminated"]).int()
            target = (batch["next", self.reward_key] + self.gamma * live * next_value).squeeze(-1)
        loss = torch.nn.functional.mse_loss(chosen, target)
        return TensorDict(loss=loss, action_value=q)


def from_torchrl_state(state: Mapping[str, torch.Tensor]) -> dict[str, torch.Tensor]:
    """A :class:`DQNLoss` state dict from a checkpoint written with torchrl's DQNLoss (sgnav before this
    loss): its ``value_network_params.*`` and ``target_value_network_params.*``; a state dict of this
    loss passes through."""
    renamed = {}
    for key, value in state.items():
        if key.startswith("target_value_network_params."):
            renamed["target_network." + key.removeprefix("target_value_network_params.")] = value
        elif key.startswith("value_network_params."):
            renamed["value_network." + key.removeprefix("value_network_params.")] = value
        elif key.startswith(("value_network.", "target_network.")):
            renamed[key] = value
    return renamed


class PolyakUpdate:
    """Soft target update of a :class:`DQNLoss`: target <- (1 - tau) * target + tau * online, per
    parameter, as torchrl's ``SoftUpdate(loss, tau=tau)`` does, in one foreach lerp over the two networks'
    parameter lists (the per-call TensorDict bookkeeping of ``SoftUpdate`` cost more than the update)."""

    def __init__(self, loss: DQNLoss, tau: float) -> None:
        self.online = [p.data for p in loss.value_network.parameters()]
        self.target = [p.data for p in loss.target_network.parameters()]
        self.tau = float(tau)
        torch._foreach_copy_(self.target, self.online)

    def step(self) -> None:
        torch._foreach_lerp_(self.target, self.online, self.tau)
