from __future__ import annotations

import os

import pytest

os.environ.setdefault("WANDB_MODE", "disabled")
os.environ.setdefault("RL_WARNINGS", "0")


@pytest.fixture(scope="session")
def paper_diversity():
    """The humans' diversity of the shipped ``env=paper`` config (``sgnav.sim.humans.DiversityConfig``)."""
    from hydra import compose, initialize_config_dir

    from sgnav._conf import CONF_DIR
    from sgnav.sim.config import crowdnav_config

    with initialize_config_dir(CONF_DIR, version_base="1.3"):
        return crowdnav_config(compose("eval", ["env=paper"]).env).diversity


@pytest.fixture
def diversity(request, paper_diversity):
    """``DiversityConfig`` by mode name (parametrize indirectly): none, uniform, or paper (env=paper's)."""
    from sgnav.sim.humans import DiversityConfig

    return paper_diversity if request.param == "paper" else DiversityConfig(mode=request.param)
