"""High-level (SMDP) transitions of SG-HDRL, one per subgoal decision, built from collector batches."""

from __future__ import annotations

from collections.abc import Sequence

import torch
from tensordict import TensorDict, TensorDictBase


class OptionTransitions:
    """Turn consecutive collector batches [B, T] into one transition per high-level decision.

    For a decision at step t (``option_step == 0``) the option lasts k = min(c, steps until the episode
    ends) steps; the transition holds the decision observation (``obs_keys``), the subgoal, the sum of
    the extrinsic rewards over the option (``reward`` = sum_i inner_gamma^i r_{t+i}; the paper's plain
    sum with inner_gamma = 1), ``steps`` = k, and under ``next`` the observation, done, terminated and
    truncated flags after the option's last step, so a bootstrap is cut exactly at episode end.
    Options still open at the end of a batch are finished with the next batch (the last c - 1 steps are
    kept), so none is dropped or cut short by the batch boundary. Batches must be contiguous per env,
    as a ``Collector`` yields them.
    """

    def __init__(self, period: int, obs_keys: Sequence[str], *, inner_gamma: float = 1.0) -> None:
        if isinstance(period, bool) or not isinstance(period, int) or period < 1:
            raise ValueError(f"period must be a positive integer, got {period!r}")
        self.period, self.obs_keys, self.inner_gamma = period, list(obs_keys), float(inner_gamma)
        self._tail: TensorDictBase | None = None

    def __call__(self, data: TensorDictBase) -> TensorDictBase:
        """Transitions [M] for the decisions whose options have ended, from a batch [B, T] (time last)."""
        if data.batch_dims != 2:
            raise ValueError(f"OptionTransitions expects a [B, T] batch, got batch size {tuple(data.batch_size)}")
        keep = self.obs_keys + ["subgoal", "option_step"]
        nxt_keys = self.obs_keys + ["reward", "done", "terminated", "truncated"]
        data = data.select(*keep, *(("next", k) for k in nxt_keys))
        if self._tail is not None:
            data = torch.cat([self._tail, data], dim=1)
        c, t = self.period, data.shape[1]
        self._tail = data[:, max(t - (c - 1), 0) :].clone() if c > 1 else None
        n = t - (c - 1)
        if n <= 0:
            return data[:, :0].reshape(-1)
        reward = data["next", "reward"].squeeze(-1)
        done = data["next", "done"].squeeze(-1)
        ret = torch.zeros_like(reward[:, :n])
        alive = torch.ones_like(done[:, :n])
        steps = torch.zeros(reward.shape[0], n, dtype=torch.long, device=reward.device)
        for i in range(c):
            ret = ret + torch.where(alive, self.inner_gamma**i * reward[:, i : i + n], 0.0)
            steps = steps + alive.long()
            alive = alive & ~done[:, i : i + n]
        last = torch.arange(n, device=steps.device).expand_as(steps) + steps - 1
        nxt = data["next"].select(*self.obs_keys, "done", "terminated", "truncated")
        nxt = nxt[torch.arange(nxt.shape[0], device=last.device).unsqueeze(-1), last]
        out = data[:, :n].select(*self.obs_keys, "subgoal")
        out.set("next", nxt.clone())
        out.set(("next", "reward"), ret.unsqueeze(-1))
        out.set("steps", steps.unsqueeze(-1))
        decision = data["option_step"][:, :n].squeeze(-1) == 0
        return out[decision]

    def state_dict(self) -> dict:
        """The steps kept for unfinished options (for exact resumption)."""
        return {"tail": None if self._tail is None else self._tail.to_dict()}

    def load_state_dict(self, state: dict) -> None:
        tail = state["tail"]
        self._tail = None if tail is None else TensorDict.from_dict(tail, batch_dims=2)
