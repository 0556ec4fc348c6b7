"""The two-process collector: the worker acts with the learner's weights as they change, and a resumed
run starts after the last training scenario it received."""

from __future__ import annotations

import pytest
import torch
from tensordict import TensorDict

from sgnav.policies.sg_hdrl import build_modules, env_transforms
from sgnav.train.collectors import episodes_begun, make_collector, next_train_seed

from .agents import config, force_action


@pytest.mark.parametrize("kind", ["sync", "async"])
def test_the_collector_acts_with_the_learners_weights_and_buffers_as_they_change(kind):
    # No explicit weight push: the training loops rely on the collector reading the learner's parameters
    # and buffers in place (the same module for sync, shared memory for async).
    cfg = config(f"train.collector={kind}")
    modules = build_modules(cfg.policy)
    modules.low_greedy.eps.fill_(0.0)
    force_action(modules, 7)
    collector, env = make_collector(kind, cfg, env_transforms, 2000, modules.policy(explore=True), worker_seed=0)
    assert (env is None) == (kind == "async")
    seen = []
    try:
        for i, data in enumerate(collector):
            seen.append(set(data["action"].unique().tolist()))
            if i == 1:
                force_action(modules, 3)  # in place, as the optimiser writes
            if i == 4:
                modules.low_greedy.eps.fill_(1.0)
            if i == 7:
                break
    finally:
        collector.shutdown()
    assert seen[0] == {7}
    # The batch in flight when the weights change may act with either; the ones after act with the new.
    assert seen[3] == seen[4] == {3}
    assert len(seen[7]) > 1  # epsilon 1: uniform actions


def test_the_sync_collector_steps_the_learners_env():
    cfg = config()
    modules = build_modules(cfg.policy)
    collector, env = make_collector("sync", cfg, env_transforms, 2000, modules.policy(explore=True), worker_seed=0)
    try:
        data = next(iter(collector))
    finally:
        collector.shutdown()
    assert data.shape == (4, 2)
    # No episode ended yet: the env's next seed and the last one received agree.
    assert next_train_seed(env, data) == next_train_seed(None, data) == episodes_begun(data) == 2004


def test_episodes_begun_is_one_past_the_last_scenario_seen():
    seeds = torch.tensor([[2000, 2000], [2001, 2005]])
    data = TensorDict(
        scenario_seed=seeds, next=TensorDict(scenario_seed=seeds + 1, batch_size=[2, 2]), batch_size=[2, 2]
    )
    assert episodes_begun(data) == 2007
