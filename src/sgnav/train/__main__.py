"""Training CLI: ``python -m sgnav.train policy=sg_hdrl env.num_humans=5 [train.resume=PATH] ...``."""

from __future__ import annotations

import hydra
from omegaconf import DictConfig

from sgnav._conf import CONF_DIR
from sgnav.train.loop import train


@hydra.main(config_path=CONF_DIR, config_name="config", version_base="1.3")
def main(cfg: DictConfig) -> None:
    train(cfg)


if __name__ == "__main__":
    main()
