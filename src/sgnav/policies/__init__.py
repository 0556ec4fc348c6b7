"""Robot policies, registered by name for training and evaluation."""

from __future__ import annotations

from sgnav.policies import lm_sarl, orca_robot, sg_hdrl
from sgnav.policies.registry import PolicyEntry, available_policies, get_policy, register_policy

__all__ = ["PolicyEntry", "available_policies", "get_policy", "lm_sarl", "orca_robot", "register_policy", "sg_hdrl"]
