"""One-file checkpoints: policy name, resolved config, state dicts, training counters, sgnav version."""

from __future__ import annotations

import os
import random
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import torch
from omegaconf import DictConfig, OmegaConf
from torch import nn

import sgnav

FORMAT = "sgnav-checkpoint-1"


@dataclass
class Checkpoint:
    """A loaded checkpoint. ``state`` maps names to state dicts or plain values."""

    path: Path
    policy: str
    config: DictConfig
    state: dict[str, Any]
    version: str

    def load_nets(self, nets: dict[str, nn.Module]) -> None:
        """Load the networks' weights; a shape mismatch names the network, the expected and found shapes."""
        for name, net in nets.items():
            if name not in self.state.get("nets", {}):
                raise ValueError(f"{self.path}: checkpoint has no network {name!r} (has {sorted(self.state['nets'])})")
            saved = self.state["nets"][name]
            own = net.state_dict()
            for key, value in saved.items():
                if key in own and own[key].shape != value.shape:
                    raise ValueError(
                        f"{self.path}: network {name!r} parameter {key!r} expected shape {tuple(own[key].shape)}, "
                        f"found {tuple(value.shape)}"
                    )
            net.load_state_dict(saved)


def seed_all(seed: int, threads: int | None = None) -> None:
    """Seed the Python, numpy and torch RNGs, and set torch's thread count when given."""
    if threads is not None:
        torch.set_num_threads(int(threads))
    random.seed(seed)
    np.random.seed(seed)
    torch.manual_seed(seed)


def rng_state() -> dict[str, Any]:
    """The torch, numpy and Python RNG states, for exact resumption."""
    return {"torch": torch.get_rng_state(), "numpy": np.random.get_state(), "python": random.getstate()}


def restore_rng(state: dict[str, Any]) -> None:
    """Restore what :func:`rng_state` returned."""
    torch.set_rng_state(state["torch"])
    np.random.set_state(state["numpy"])
    random.setstate(state["python"])


def save_checkpoint(path: str | Path, policy: str, config: DictConfig, state: dict[str, Any]) -> Path:
    """Write atomically (temporary file, then rename), so an interrupted save never leaves a broken file."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    payload = {
        "format": FORMAT,
        "policy": policy,
        "config": OmegaConf.to_container(config, resolve=True),
        "sgnav_version": sgnav.__version__,
        "state": state,
    }
    tmp = path.with_name(path.name + ".tmp")
    torch.save(payload, tmp)
    os.replace(tmp, path)
    return path


def load_checkpoint(path: str | Path, expected_policy: str | None = None) -> Checkpoint:
    """Read a checkpoint; a missing, corrupt or foreign file, or one of another policy, raises ValueError."""
    path = Path(path)
    if not path.is_file():
        raise ValueError(f"checkpoint {str(path)!r} does not exist")
    try:
        payload = torch.load(path, map_location="cpu", weights_only=False)
    except Exception as err:  # torch raises many types for a damaged file
        raise ValueError(f"checkpoint {str(path)!r} is not a readable torch file: {err}") from err
    if not isinstance(payload, dict) or payload.get("format") != FORMAT:
        found = payload.get("format") if isinstance(payload, dict) else type(payload).__name__
        raise ValueError(f"{path}: expected an sgnav checkpoint ({FORMAT}), found {found!r}")
    if expected_policy is not None and payload["policy"] != expected_policy:
        raise ValueError(
            f"{path}: checkpoint is for policy {payload['policy']!r}, but policy {expected_policy!r} was requested"
        )
    return Checkpoint(
        path, payload["policy"], OmegaConf.create(payload["config"]), payload["state"], payload["sgnav_version"]
    )
