"""Registry of robot policies: each name maps to a builder and the environment it needs."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from omegaconf import DictConfig
from tensordict.nn import TensorDictModuleBase
from torchrl.envs import Transform

from sgnav.sim.config import CrowdNavConfig

Builder = Callable[[DictConfig, CrowdNavConfig, "str | None"], TensorDictModuleBase]
Transforms = Callable[[DictConfig], list[Transform]]


@dataclass(frozen=True)
class PolicyEntry:
    """A registered policy.

    ``build(policy_cfg, env_cfg, checkpoint)`` returns a module that reads the env's observation keys and
    writes ``action``; ``action_type`` is the CrowdNavEnv action type it emits and ``transforms(policy_cfg)``
    the env transforms whose keys it reads (e.g. the human history), None for none. ``sees_obstacles``:
    whether it takes the scene's static obstacles into account (from the map or an observation key).
    """

    name: str
    build: Builder
    action_type: str
    transforms: Transforms | None = None
    needs_checkpoint: bool = False
    sees_obstacles: bool = False

    def observes_obstacles(self, policy_cfg: DictConfig) -> bool:
        """Whether this policy, configured by ``policy_cfg``, takes the static obstacles into account:
        from its map, or as the obstacle points its network reads (``policy.obstacle_nodes``)."""
        return self.sees_obstacles or bool(policy_cfg.get("obstacle_nodes"))


_REGISTRY: dict[str, PolicyEntry] = {}


def register_policy(
    name: str,
    *,
    action_type: str,
    transforms: Transforms | None = None,
    needs_checkpoint: bool = False,
    sees_obstacles: bool = False,
) -> Callable[[Builder], Builder]:
    """Decorator registering a policy builder under ``name``."""

    def deco(build: Builder) -> Builder:
        if name in _REGISTRY:
            raise ValueError(f"policy {name!r} is already registered")
        _REGISTRY[name] = PolicyEntry(name, build, action_type, transforms, needs_checkpoint, sees_obstacles)
        return build

    return deco


def get_policy(name: str) -> PolicyEntry:
    """The registered policy ``name``; a ValueError lists the known names otherwise."""
    try:
        return _REGISTRY[name]
    except KeyError:
        raise ValueError(f"unknown policy {name!r}; registered: {', '.join(sorted(_REGISTRY))}") from None


def available_policies() -> list[str]:
    """Names of all registered policies."""
    return sorted(_REGISTRY)
