"""The bridge's roles, one module each, by the name ``role=`` takes on the command line."""

from __future__ import annotations

import importlib

from omegaconf import DictConfig

from sgnav.bridge.node import Node

NODES = {
    "router": "sgnav.bridge.router:RouterNode",
    "world": "sgnav.bridge.world:WorldNode",
    "recorder": "sgnav.bridge.recorder:RecorderNode",
    "robot": "sgnav.bridge.robot:RobotNode",
    "orca": "sgnav.bridge.orca_car:OrcaNode",
    "driver": "sgnav.bridge.driver:DriverNode",
    "mocap": "sgnav.bridge.mocap:MocapNode",
    "gcs": "sgnav.bridge.gcs:GcsNode",
}
"""Long-running roles: the module and class of each node (imported on use, so the router loads no torch)."""
CAR_ROLES = ("robot", "orca", "driver")
"""Roles that drive one car of the fleet, named by ``car_id``."""


def make_node(cfg: DictConfig) -> Node:
    """The node of ``cfg.role`` (one of :data:`NODES`)."""
    module, cls = NODES[cfg.role].split(":")
    node_cls = getattr(importlib.import_module(module), cls)
    return node_cls(cfg, cfg.car_id) if cfg.role in CAR_ROLES else node_cls(cfg)
