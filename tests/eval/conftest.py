from __future__ import annotations

from pathlib import Path

import matplotlib
import pytest
from hydra import compose, initialize_config_dir

from sgnav._conf import CONF_DIR

matplotlib.use("Agg")

ROOT = Path(__file__).resolve().parents[2]
SG_HDRL = ROOT / "experiments" / "checkpoints" / "sg_hdrl_circle5.pt"


def eval_cfg(*overrides: str):
    with initialize_config_dir(str(CONF_DIR), version_base="1.3"):
        return compose("eval", list(overrides))


@pytest.fixture(scope="session")
def sg_traces():
    """The shipped SG-HDRL on test seeds 1000 and 1001."""
    from sgnav.eval.trace import trace_policy

    cfg = eval_cfg("policy=sg_hdrl")
    return trace_policy(cfg.env, cfg.policy, str(SG_HDRL), 1000, 2)


@pytest.fixture(scope="session")
def orca_trace():
    """ORCA on test seed 1000 (it collides there)."""
    from sgnav.eval.trace import trace_policy

    cfg = eval_cfg("policy=orca")
    return trace_policy(cfg.env, cfg.policy, None, 1000, 1)[0]
