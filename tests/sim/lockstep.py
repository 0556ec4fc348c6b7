"""Envs stepped side by side with the same actions (through TorchRL's auto-reset), to compare backends."""

from __future__ import annotations

from collections.abc import Iterable, Iterator

from tensordict import TensorDictBase
from torch import Tensor
from torchrl.envs import EnvBase


def lockstep(envs: list[EnvBase], actions: Iterable[Tensor]) -> Iterator[list[TensorDictBase]]:
    """Reset ``envs``, then step each with every action batch of ``actions`` in turn (``step_and_maybe_reset``),
    yielding the envs' ``next`` tensordicts of each step."""
    tds = [env.reset() for env in envs]
    for action in actions:
        outs = []
        for i, env in enumerate(envs):
            tds[i]["action"] = action
            out, tds[i] = env.step_and_maybe_reset(tds[i])
            outs.append(out["next"])
        yield outs
