"""Networks: ST-GANet encoders (and, later, Q heads and the SARL value network)."""

from __future__ import annotations

from sgnav.models.st_ganet import GANet, STGANet, mlp

__all__ = ["GANet", "STGANet", "mlp"]
