"""Imitation stage: ORCA demonstrations with discounted-return targets, time-outs dropped, MSE pretraining."""

from __future__ import annotations

import torch
from omegaconf import OmegaConf
from tensordict.nn import TensorDictModule

from sgnav import _conf
from sgnav.envs.factory import make_env
from sgnav.eval.evaluate import run_episodes
from sgnav.policies.lm_sarl import build_value
from sgnav.policies.orca_robot import OrcaRobot
from sgnav.sim.rewards import Outcome
from sgnav.train.imitation import collect_demonstrations, pretrain

ENV = OmegaConf.load(f"{_conf.CONF_DIR}/env/circle_crossing.yaml")
DISCOUNT = 0.9**0.25


def test_targets_are_the_discounted_returns_of_orca_episodes_without_timeouts():
    demos = collect_demonstrations(ENV, 12, 2000, safety_space=0.15, gamma=0.9, reward_scale=0.1, num_envs=5)
    reward, term, target = demos["next", "reward"], demos["next", "terminated"], demos["value_target"]
    # Rows are episode after episode, in time order: a non-terminal row's successor is its next state.
    for i in torch.nonzero(~term.squeeze(-1)).squeeze(-1).tolist():
        torch.testing.assert_close(target[i], reward[i] + DISCOUNT * target[i + 1])
        torch.testing.assert_close(demos["next", "robot_state"][i], demos["robot_state"][i + 1])
    torch.testing.assert_close(target[term], reward[term])
    assert bool(term[-1])

    # The same 12 scenarios with the same ORCA robot: every success/collision kept, step for step.
    env = make_env(ENV, 12, 2000, action_type="velocity")
    orca = TensorDictModule(OrcaRobot(env.cfg, 0.15), in_keys=["robot_state", "human_states"], out_keys=["action"])
    rec = run_episodes(env, orca, 12)
    kept = rec.outcome != Outcome.TIMEOUT
    assert int(term.sum()) == int(kept.sum())
    assert demos.shape[0] == int(rec.steps[kept].sum())
    torch.testing.assert_close(
        reward[term].squeeze(-1).sort().values,
        torch.tensor([0.1 * (10.0 if o == Outcome.SUCCESS else -2.5) for o in rec.outcome[kept]]).sort().values.float(),
    )


def test_pretraining_fits_the_targets():
    torch.manual_seed(0)
    demos = collect_demonstrations(ENV, 20, 2000, safety_space=0.15, gamma=0.9, reward_scale=0.1)
    value = build_value(OmegaConf.load(f"{_conf.CONF_DIR}/policy/sarl.yaml"))
    losses = pretrain(value, demos, epochs=6, lr=0.01, momentum=0.9, batch_size=100)
    assert len(losses) == 6 and losses[-1] < 0.5 * losses[0]


def test_demonstrations_with_obstacle_nodes_are_the_same_episodes_with_the_points_after_the_humans():
    from hydra import compose, initialize_config_dir

    with initialize_config_dir(_conf.CONF_DIR, version_base="1.3"):
        walls = compose("config", ["env=corridor", "env.obstacle_points=4"]).env
    kw = {"safety_space": 0.15, "gamma": 0.9, "reward_scale": 0.1, "num_envs": 4}
    plain = collect_demonstrations(walls, 8, 2000, **kw)
    nodes = collect_demonstrations(walls, 8, 2000, obstacle_nodes=True, **kw)
    assert plain.shape[0] > 0 and nodes.shape == plain.shape
    # The demonstrator is not misled by the points: the same robot states, rewards and targets ...
    for key in ("robot_state", ("next", "robot_state"), ("next", "reward"), "value_target"):
        torch.testing.assert_close(nodes[key], plain[key], rtol=0, atol=0)
    # ... and the network's inputs are the humans, then the robot's 4 nearest wall points, as in training.
    for prefix in ((), ("next",)):
        n = plain[(*prefix, "human_states")].shape[1]
        torch.testing.assert_close(nodes[(*prefix, "human_states")][:, :n], plain[(*prefix, "human_states")])
        points = nodes[(*prefix, "human_states")][:, n:]
        assert points.shape[1] == 4 and (points[..., 2:] == 0).all()  # static, radius 0
        # The corridor's two walls, segments at x = +-1.5 m: two points each state, the other two rows padding.
        seen = nodes[(*prefix, "human_mask")][:, n:]
        assert (seen.sum(-1) == 2).all()
        torch.testing.assert_close(points[..., 0][seen].abs(), torch.full((int(seen.sum()),), 1.5))
