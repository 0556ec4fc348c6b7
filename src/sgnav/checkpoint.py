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

FORMAT_NAME = "sgnav-checkpoint"
FORMAT_VERSION = 1
"""Version of the payload's layout (the keys below and what ``state`` holds); bumped on any change a reader
of the previous version would misread. ``load_checkpoint`` reads exactly the versions in READABLE."""
READABLE = (1,)
FORMAT = f"{FORMAT_NAME}-{FORMAT_VERSION}"
FIELDS = ("format", "policy", "config", "sgnav_version", "state")


@dataclass
class Checkpoint:
    """A loaded checkpoint. ``state`` maps names to state dicts or plain values; ``version`` is the sgnav
    release that wrote it, ``format_version`` the layout it was written in."""

    path: Path
    policy: str
    config: DictConfig
    state: dict[str, Any]
    version: str
    format_version: int = FORMAT_VERSION

    def check_obstacle_nodes(self, policy_cfg: DictConfig) -> None:
        """Refuse to act without the obstacle points a network was trained to read (``policy.obstacle_nodes``):
        it would take every wall for open space. The other way round, a network trained without them may
        read them (as static humans)."""
        if self.config.policy.get("obstacle_nodes") and not policy_cfg.get("obstacle_nodes"):
            raise ValueError(
                f"{self.path} was trained reading the obstacle points as static humans: set "
                "policy.obstacle_nodes=true (and env.obstacle_points as in training)"
            )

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
    check_format(path, payload)
    if expected_policy is not None and payload["policy"] != expected_policy:
        raise ValueError(
            f"{path}: checkpoint is for policy {payload['policy']!r}, but policy {expected_policy!r} was requested"
        )
    return Checkpoint(
        path,
        payload["policy"],
        OmegaConf.create(payload["config"]),
        payload["state"],
        payload["sgnav_version"],
        format_version(payload["format"]),
    )


def format_version(fmt: object) -> int | None:
    """The version in a ``format`` field (``sgnav-checkpoint-<version>``), None when it is not one."""
    name, _, version = str(fmt).rpartition("-")
    return int(version) if name == FORMAT_NAME and version.isdigit() else None


def check_format(path: Path, payload: object) -> None:
    """Refuse a payload that is not an sgnav checkpoint of a readable format version, or lacks a field."""
    if not isinstance(payload, dict) or format_version(payload.get("format")) is None:
        found = payload.get("format") if isinstance(payload, dict) else type(payload).__name__
        raise ValueError(f"{path}: expected an sgnav checkpoint ({FORMAT}), found {found!r}")
    version = format_version(payload["format"])
    if version not in READABLE:
        written = payload.get("sgnav_version", "an unknown version")
        hint = "upgrade sgnav to read it" if version > max(READABLE) else "re-train, or load it with that sgnav release"
        raise ValueError(
            f"{path}: checkpoint format version {version} (written by sgnav {written}) cannot be read by sgnav "
            f"{sgnav.__version__}, which reads format version{'s' * (len(READABLE) > 1)} "
            f"{', '.join(map(str, READABLE))}; {hint}"
        )
    missing = [k for k in FIELDS if k not in payload]
    if missing:
        raise ValueError(f"{path}: checkpoint format version {version} lacks {', '.join(missing)}")
