"""Where a policy looks: the robot's attention over the humans, read from the policy's own network."""

from __future__ import annotations

from collections.abc import Callable

import torch
from tensordict import TensorDictBase
from tensordict.nn import TensorDictModule, TensorDictModuleBase

from sgnav.models import STGANetQ
from sgnav.policies.lm_sarl import OneStepLookahead


def attention_reader(policy: TensorDictModuleBase) -> Callable[[TensorDictBase], torch.Tensor] | None:
    """A function giving the robot's attention over the humans [B, N] for an observation: the current-slice
    weights of the ST-GANet Q-network that writes ``action_value``, or SARL's attention pooling in the
    current state for a lookahead policy; None for policies without attention (ORCA)."""
    for m in policy.modules():
        if isinstance(m, TensorDictModule) and isinstance(m.module, STGANetQ) and "action_value" in m.out_keys:
            net = m.module
            return lambda td: net.attention(td["robot_state"], td["human_history"], td["human_history_mask"])[
                ..., -1, 1:
            ]
        if isinstance(m, OneStepLookahead):

            def sarl_attention(td: TensorDictBase, value=m.value) -> torch.Tensor:
                humans = td["human_states"]
                return value.net.value_and_attention(td["robot_state"], humans, value.maps(humans))[1]

            return sarl_attention
    return None
