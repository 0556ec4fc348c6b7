"""Bridge CLI: ``python -m sgnav.bridge role=robot car_id=robot checkpoint=PATH`` (and the other roles).

Roles (one module each, see ``sgnav.bridge.roles``): router (ground station), world (simulated cars +
motion capture), robot, orca, driver (on the car: safety, then MAVLink or ROS 2 cmd_vel), mocap
(PoseStamped in, Odometry out), recorder, estop (one message: ``estop.value=true|false``,
``estop.fleet=true|false``) and sil (the whole fleet on 127.0.0.1 for one episode, ``make sil``;
``sil.driver=mavlink`` through the driver, ``make sil-driver``).
"""

from __future__ import annotations

import logging

import hydra
import torch
import zenoh
from omegaconf import DictConfig

from sgnav._conf import CONF_DIR
from sgnav.config import validate_as
from sgnav.config.cli import run_cli

log = logging.getLogger("sgnav.bridge")


@hydra.main(config_path=CONF_DIR, config_name="bridge", version_base="1.3")
def main(cfg: DictConfig) -> None:
    from sgnav.bridge.estop import send_estop
    from sgnav.bridge.roles import make_node
    from sgnav.bridge.sil import run_sil

    validate_as(cfg, "bridge")
    torch.set_grad_enabled(False)
    zenoh.init_log_from_env_or("error")
    if cfg.role == "sil":
        from hydra.core.hydra_config import HydraConfig

        run_sil(cfg, list(HydraConfig.get().overrides.task))
    elif cfg.role == "estop":
        log.info("sent %s", send_estop(cfg))
    else:
        make_node(cfg).run()


if __name__ == "__main__":
    run_cli(main, "bridge")
