"""Where the Hydra configs live (inside the wheel, sgnav/conf, or ./conf in a source checkout), and the
config resolvers the sweeps use."""

from __future__ import annotations

from pathlib import Path

from omegaconf import OmegaConf

_PACKAGED = Path(__file__).resolve().parent / "conf"
CONF_DIR = str(_PACKAGED if _PACKAGED.is_dir() else Path(__file__).resolve().parents[2] / "conf")


def run_name(policy: str, condition: str, num_humans: int, seed: int = 0) -> str:
    """A trained policy's name: ``<policy>_<condition><N>`` (``env.condition``: ``sg_hdrl_circle5``,
    ``lm_sarl_paper5``), plus ``_seed<k>`` for training seeds other than 0 (the names of the shipped
    checkpoints and of the Table 1 result folders)."""
    return f"{policy}_{condition}{int(num_humans)}" + ("" if int(seed) == 0 else f"_seed{int(seed)}")


def checkpoint_for(policy: str, path: str) -> str | None:
    """``path`` for a learned policy, None for one that takes no checkpoint (ORCA)."""
    from sgnav.policies import get_policy

    return path if get_policy(policy).needs_checkpoint else None


def first_set(value: object, default: object) -> object:
    """``value`` unless it is None (a policy that leaves a training default as it is), else ``default``."""
    return default if value is None else value


OmegaConf.register_new_resolver("sgnav_default", first_set, replace=True)
OmegaConf.register_new_resolver("sgnav_run", run_name, replace=True)
OmegaConf.register_new_resolver("sgnav_checkpoint", checkpoint_for, replace=True)
