"""The training loops' data collectors: in the learner's process (``sync``), or in a second process
(``async``) that steps the environments while the learner runs its gradient updates.

With ``async`` the collector is TorchRL's :class:`~torchrl.collectors.AsyncCollector`: its worker holds
the environments and acts with the learner's networks, which it reads from shared memory, so the
updates reach it as they are made; it collects batch k+1 while the learner trains on batch k. The
scenario sequence and the worker's exploration noise are seeded, but which weights act at a given step
depends on the two processes' timing, so an ``async`` run is not bit-reproducible from its seed.
"""

from __future__ import annotations

import contextlib
import functools
import os
from collections.abc import Iterator
from typing import Literal

import torch
from omegaconf import DictConfig
from tensordict import TensorDictBase
from tensordict.nn import TensorDictModuleBase
from torchrl.collectors import AsyncCollector, BaseCollector, Collector
from torchrl.envs import EnvBase

from sgnav.envs.factory import base_env, make_env
from sgnav.policies.registry import Transforms

CollectorKind = Literal["sync", "async"]


def worker_env(
    env_cfg: DictConfig,
    policy_cfg: DictConfig,
    transforms: Transforms,
    num_envs: int,
    first_seed: int,
    torch_seed: int,
) -> EnvBase:
    """The training env, built in the collector's worker process: seeds that process's torch RNG (the
    exploration noise) with ``torch_seed`` first."""
    torch.manual_seed(torch_seed)
    return make_env(env_cfg, num_envs, first_seed, transforms=transforms(policy_cfg))


def make_collector(
    kind: CollectorKind,
    cfg: DictConfig,
    transforms: Transforms,
    first_seed: int,
    policy: TensorDictModuleBase,
    worker_seed: int,
) -> tuple[BaseCollector, EnvBase | None]:
    """A collector of batches [num_envs, steps_per_batch] on training scenarios ``first_seed, ...``.

    Returns the collector and, for ``sync``, its env (``None`` for ``async``: the env lives in the
    worker). ``worker_seed`` seeds the worker's exploration noise (``async`` only; ``sync`` shares the
    learner's RNG).
    """
    tc = cfg.train
    num_envs, frames = int(tc.num_envs), int(tc.num_envs) * int(tc.steps_per_batch)
    if kind == "sync":
        env = make_env(cfg.env, num_envs, first_seed, transforms=transforms(cfg.policy))
        collector = Collector(
            env, policy, frames_per_batch=frames, total_frames=-1, auto_register_policy_transforms=False
        )
        return collector, env
    if kind != "async":
        raise ValueError(f"train.collector must be 'sync' or 'async', got {kind!r}")
    make = functools.partial(worker_env, cfg.env, cfg.policy, transforms, num_envs, first_seed, int(worker_seed))
    # torchrl leaves the worker's thread count at the spawned interpreter's default (all cores), and
    # the compiled step follows torch's count: the worker would contend with the learner. The spawned
    # process reads its counts from the environment, so give it train.threads there.
    with _thread_env(int(tc.threads)):
        collector = AsyncCollector(make, policy, frames_per_batch=frames, total_frames=-1, update_at_each_batch=False)
    return collector, None


@contextlib.contextmanager
def _thread_env(threads: int) -> Iterator[None]:
    """OMP_NUM_THREADS and NUMBA_NUM_THREADS set to ``threads`` for processes started inside."""
    names = ("OMP_NUM_THREADS", "NUMBA_NUM_THREADS")
    saved = {name: os.environ.get(name) for name in names}
    os.environ.update({name: str(threads) for name in names})
    try:
        yield
    finally:
        for name, value in saved.items():
            if value is None:
                os.environ.pop(name, None)
            else:
                os.environ[name] = value


def episodes_begun(data: TensorDictBase) -> int:
    """One past the largest training scenario seed in a collector batch."""
    return int(torch.maximum(data["scenario_seed"].max(), data["next", "scenario_seed"].max())) + 1


def next_train_seed(env: EnvBase | None, data: TensorDictBase) -> int:
    """Where a run resumed after collector batch ``data`` starts: the next scenario seed of ``env`` (sync:
    the env is here, and this is exact), else one past the last scenario received (async: the worker may
    have begun episodes the learner has not seen; those are collected again)."""
    return base_env(env).next_scenario_seed if env is not None else episodes_begun(data)
