"""Evaluation CLI.

``python -m sgnav.eval policy=NAME [checkpoint=PATH] env.num_humans=5 eval.episodes=500 eval.seed=1000 eval.out=DIR``
"""

from __future__ import annotations

import hydra
import torch
from omegaconf import DictConfig

from sgnav._conf import CONF_DIR
from sgnav.config.cli import run_cli
from sgnav.eval.evaluate import evaluate


@hydra.main(config_path=CONF_DIR, config_name="eval", version_base="1.3")
def main(cfg: DictConfig) -> None:
    torch.set_grad_enabled(False)
    evaluate(cfg)


if __name__ == "__main__":
    run_cli(main, "eval")
