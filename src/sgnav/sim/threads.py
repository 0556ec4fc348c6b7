"""Calling numba's parallel kernels without changing torch's thread count.

numba's OpenMP layer and torch share libgomp: the first parallel launch in a process can set the count
torch reports (``torch.get_num_threads``) to numba's, so a user's ``torch.set_num_threads(1)`` (one job
per core in a sweep) would silently become every core after the first reset.
"""

from __future__ import annotations

import contextlib
import os
from collections.abc import Callable, Iterator
from typing import Any

import numba
import torch


def keep_torch_threads(kernel: Callable[..., Any], *args: Any) -> Any:
    """``kernel(*args)``, then torch's thread count put back as it was."""
    threads = torch.get_num_threads()
    try:
        return kernel(*args)
    finally:
        if torch.get_num_threads() != threads:
            torch.set_num_threads(threads)


def on_threads(threads: int, kernel: Callable[..., Any], *args: Any) -> Any:
    """``kernel(*args)`` on ``threads`` numba threads, then numba's and torch's thread counts put back."""
    previous = numba.get_num_threads()
    numba.set_num_threads(threads)
    try:
        return keep_torch_threads(kernel, *args)
    finally:
        numba.set_num_threads(previous)


def threads_for(items: int, per_thread: int, threads: int | None = None) -> int:
    """How many numba threads a parallel call over ``items`` uses: at most ``threads`` (torch's count by
    default) and numba's, and a launch only pays off with ``per_thread`` items per thread."""
    limit = torch.get_num_threads() if threads is None else threads
    return max(1, min(limit, items // per_thread, numba.config.NUMBA_NUM_THREADS))


def usable_cores() -> int:
    """The cores this process may run on (its CPU affinity: a SLURM job's allocation, say)."""
    return len(os.sched_getaffinity(0))


@contextlib.contextmanager
def torch_threads(threads: int | None) -> Iterator[None]:
    """torch's thread count (which the compiled step follows) set to ``threads`` inside (None: left as it
    is), put back after."""
    previous = torch.get_num_threads()
    torch.set_num_threads(previous if threads is None else int(threads))
    try:
        yield
    finally:
        torch.set_num_threads(previous)
