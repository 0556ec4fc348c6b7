"""Networks: the ST-GANet encoder and the Q-networks built on it."""

from __future__ import annotations

from sgnav.models.heads import STGANetQ
from sgnav.models.st_ganet import GANet, STGANet, mlp

__all__ = ["GANet", "STGANet", "STGANetQ", "mlp"]
