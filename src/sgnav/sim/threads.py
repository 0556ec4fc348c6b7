"""Calling numba's parallel kernels without changing torch's thread count.

numba's OpenMP layer and torch share libgomp: the first parallel launch in a process can set the count
torch reports (``torch.get_num_threads``) to numba's, so a user's ``torch.set_num_threads(1)`` (one job
per core in a sweep) would silently become every core after the first reset.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import torch


def keep_torch_threads(kernel: Callable[..., Any], *args: Any) -> Any:
    """``kernel(*args)``, then torch's thread count put back as it was."""
    threads = torch.get_num_threads()
    try:
        return kernel(*args)
    finally:
        if torch.get_num_threads() != threads:
            torch.set_num_threads(threads)
