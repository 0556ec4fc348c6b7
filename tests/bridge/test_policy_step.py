"""The one-step policy of a car takes the very actions the policy takes inside the simulator."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from hydra import compose, initialize_config_dir
from torchrl.envs.utils import step_mdp

from sgnav._conf import CONF_DIR
from sgnav.bridge.policy_step import PolicyStepper
from sgnav.envs.factory import base_env, make_env
from sgnav.policies import get_policy

ROOT = Path(__file__).resolve().parents[2]


@pytest.mark.parametrize("name", ["sg_hdrl", "sg_hdrl_l", "lm_sarl", "sarl", "orca"])
def test_stepper_matches_the_policy_in_the_env(name):
    with initialize_config_dir(str(CONF_DIR), version_base="1.3"):
        cfg = compose("bridge", [f"policy={name}"])
    checkpoint = None if name == "orca" else str(ROOT / "experiments" / "checkpoints" / f"{name}_circle5.pt")
    entry = get_policy(name)
    env = make_env(
        cfg.env,
        1,
        1003,
        action_type=entry.action_type,
        transforms=entry.transforms(cfg.policy) if entry.transforms else None,
    )
    base = base_env(env)
    policy = entry.build(cfg.policy, base.cfg, checkpoint)
    stepper = PolicyStepper(cfg.policy, cfg.env, checkpoint)
    td = env.reset()
    for _ in range(30):
        td = policy(td)
        vel = stepper.step(td["robot_state"][0].numpy(), td["human_states"][0].numpy())
        expected = base.robot_command(td["action"])[0]
        np.testing.assert_allclose(vel, expected.numpy(), atol=1e-6)
        if name == "sg_hdrl":
            assert stepper.subgoal == pytest.approx(tuple(td["subgoal_pos"][0].tolist()))
        td = env.step(td)
        if td["next", "done"].any():
            break
        td = step_mdp(td)
    assert stepper.steps >= 10


def test_stepper_refuses_query_env():
    with initialize_config_dir(str(CONF_DIR), version_base="1.3"):
        cfg = compose("bridge", ["policy=sarl", "policy.lookahead.query_env=true"])
    with pytest.raises(ValueError, match="query_env=false"):
        PolicyStepper(cfg.policy, cfg.env, str(ROOT / "experiments" / "checkpoints" / "sarl_circle5.pt"))
