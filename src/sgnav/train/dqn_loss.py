"""The (double) DQN loss of both levels: torchrl's :class:`~torchrl.objectives.DQNLoss`, with the online
network run once on s and s' stacked instead of twice.

torchrl's double-DQN forward runs three passes of the value network per update: online on s (with
gradients), online on s' (the argmax) and target on s'. A Q-network that treats the rows of a batch
independently (ST-GANet does: attention over one row's humans, an LSTM over one row's history) gives the
same values when s and s' share one pass, and at batch 100 a pass costs its calls more than its rows.
The parameters, keys, value estimator and state dict stay torchrl's, so checkpoints are unchanged.
"""

from __future__ import annotations

import torch
from tensordict import TensorDict, TensorDictBase
from torchrl.objectives import DQNLoss
from torchrl.objectives.utils import distance_loss


class FusedDQNLoss(DQNLoss):
    """DQNLoss (categorical actions, TD(0) targets) with one online pass over [s; s'].

    Returns ``loss`` and the online Q-values of s, ``action_value`` [B, num_actions] (with gradients), so
    a term added to the loss (the demonstrations' margin) reuses them.
    """

    def forward(self, tensordict: TensorDictBase) -> TensorDict:
        if self.action_space != "categorical":
            raise ValueError(f"FusedDQNLoss takes categorical actions, got {self.action_space!r}")
        keys = self.value_network.in_keys
        n = tensordict.shape[0]
        nxt = tensordict.get("next")
        with self.value_network_params.to_module(self.value_network, preserve_module_state=False):
            if self.double_dqn:
                both = torch.cat([tensordict.select(*keys), nxt.select(*keys)])
                q_both = self.value_network(both).get(self.tensor_keys.action_value)
                q, q_next_online = q_both[:n], q_both[n:].detach()
            else:
                q = self.value_network(tensordict.select(*keys)).get(self.tensor_keys.action_value)
        with (
            torch.no_grad(),
            self.target_value_network_params.to_module(self.value_network, preserve_module_state=False),
        ):
            q_next_target = self.value_network(nxt.select(*keys)).get(self.tensor_keys.action_value)
        if self.double_dqn:
            next_value = q_next_target.gather(-1, q_next_online.argmax(-1, keepdim=True))
        else:
            next_value = q_next_target.max(-1, keepdim=True).values
        target = self.value_estimator.value_estimate(tensordict, next_value=next_value).squeeze(-1)
        action = tensordict.get(self.tensor_keys.action)
        if action.ndim != q.ndim:
            action = action.unsqueeze(-1)
        chosen = q.gather(-1, action).squeeze(-1)
        loss = self._reduce_loss(distance_loss(chosen, target, self.loss_function), tensordict=tensordict)
        return TensorDict(loss=loss, action_value=q)
