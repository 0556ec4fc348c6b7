"""Typed, validated configs: the schema of every config group and the checks the CLIs run before any work."""

from __future__ import annotations

from typing import Any

from omegaconf import DictConfig

from sgnav.config.check import ConfigError, validate
from sgnav.config.schema import SCHEMAS

__all__ = ["SCHEMAS", "ConfigError", "validate", "validate_as"]


def validate_as(cfg: DictConfig, schema: str) -> Any:
    """``cfg`` checked against the schema of CLI ``schema`` (train, eval, bench or bridge); raises
    :class:`ConfigError` naming every bad key, its value and what is allowed."""
    return validate(cfg, SCHEMAS[schema])
