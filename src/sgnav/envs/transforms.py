"""Environment transforms: the T+1-frame history of the humans' observations."""

from __future__ import annotations

from torchrl.envs import CatFrames, Compose, UnsqueezeTransform


def human_history(history: int = 3, in_key: str = "human_states", out_key: str = "human_history") -> Compose:
    """Transform adding ``out_key`` [B, history + 1, N, 5]: frames t-history .. t, oldest first.

    After a reset the first frame is repeated (CatFrames' ``padding="same"``), per environment.
    """
    if isinstance(history, bool) or not isinstance(history, int) or history < 0:
        raise ValueError(f"history must be a non-negative integer, got {history!r}")
    return Compose(
        UnsqueezeTransform(-3, in_keys=[in_key], out_keys=[out_key]),
        CatFrames(N=history + 1, dim=-3, in_keys=[out_key], out_keys=[out_key]),
    )
