"""The two-process collector: the worker acts with the learner's weights as they change, and a resumed
run starts after the last training scenario it received."""

from __future__ import annotations

import torch
from hydra import compose, initialize_config_dir
from tensordict import TensorDict
from tensordict.nn import TensorDictSequential

from sgnav._conf import CONF_DIR
from sgnav.policies.sg_hdrl import build_modules, env_transforms
from sgnav.train.collectors import episodes_begun, make_collector
from sgnav.train.demonstrator import OrcaDemonstrator


def config(*overrides: str):
    with initialize_config_dir(CONF_DIR, version_base="1.3"):
        return compose(
            "config", overrides=["policy=sg_hdrl_l", "train.num_envs=4", "train.steps_per_batch=2", *overrides]
        )


def force_action(modules, action: int) -> None:
    """Make every Q-value but ``action``'s equal, whatever the input (the head's last layer)."""
    last = modules.low_value[0].module.head[-1]
    with torch.no_grad():
        last.weight.zero_()
        last.bias.zero_()
        last.bias[action] = 1.0


def test_the_async_worker_acts_with_the_learners_weights_and_buffers():
    cfg = config("train.collector=async")
    modules = build_modules(cfg.policy)
    modules.low_greedy.eps.fill_(0.0)
    force_action(modules, 7)
    collector, env = make_collector("async", cfg, env_transforms, 2000, modules.policy(explore=True), worker_seed=0)
    assert env is None
    seen = []
    try:
        for i, data in enumerate(collector):
            seen.append(set(data["action"].unique().tolist()))
            if i == 1:
                force_action(modules, 3)  # in place, as the optimiser writes: no explicit weight push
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
    assert env.base_env.next_scenario_seed == episodes_begun(data) == 2004  # no episode ended yet


def test_episodes_begun_is_one_past_the_last_scenario_seen():
    seeds = torch.tensor([[2000, 2000], [2001, 2005]])
    data = TensorDict(
        scenario_seed=seeds, next=TensorDict(scenario_seed=seeds + 1, batch_size=[2, 2]), batch_size=[2, 2]
    )
    assert episodes_begun(data) == 2007


def test_the_demonstrator_drives_only_while_active():
    cfg = config("env.num_humans=0")
    modules = build_modules(cfg.policy)
    force_action(modules, 5)
    modules.low_greedy.eps.fill_(0.0)
    collector, env = make_collector("sync", cfg, env_transforms, 2000, modules.policy(explore=True), worker_seed=0)
    demo = OrcaDemonstrator(env.base_env.cfg, 0.15, env.base_env.actions)
    policy = TensorDictSequential(modules.policy(explore=True), demo)
    td = env.reset()
    assert policy(td.clone())["action"].unique().tolist() == [5]
    demo.active.fill_(True)
    driven = policy(td.clone())["action"]
    # With nobody about, ORCA keeps its preferred velocity: straight up (+y) to the goal at v_pref,
    # the nearest of the 81 actions is the fastest one at heading pi/2 (rotation 4 of 16, speed 5 of 5).
    assert driven.tolist() == [1 + 4 * 5 + 4] * 4
    assert torch.allclose(
        env.base_env.actions[driven], torch.tensor([0.0, 1.0], dtype=env.base_env.actions.dtype), atol=1e-6
    )
