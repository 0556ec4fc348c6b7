"""Training CLI: ``python -m sgnav.train policy=sg_hdrl env.num_humans=5 [train.resume=PATH] ...``.

sg_hdrl and sg_hdrl_l train with the two-level DQN loop (``loop.py``), lm_sarl and sarl with imitation
then TD learning of their value network (``value_loop.py``).
"""

from __future__ import annotations

import hydra
from omegaconf import DictConfig

from sgnav._conf import CONF_DIR
from sgnav.config.cli import run_cli
from sgnav.policies.lm_sarl import VALUE_POLICIES
from sgnav.train.loop import train
from sgnav.train.value_loop import train_value


@hydra.main(config_path=CONF_DIR, config_name="config", version_base="1.3")
def main(cfg: DictConfig) -> None:
    (train_value if cfg.policy.name in VALUE_POLICIES else train)(cfg)


if __name__ == "__main__":
    run_cli(main, "train")
