"""The threads that split a large batch for the compiled kernels that release the GIL (private).

A kernel compiled with ``nogil=True`` runs in parallel on Python threads, without numba's own
threading layer (whose default, the work queue, may not be entered from two threads at once).
"""

from __future__ import annotations

import functools
import os
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from typing import TypeVar

__all__ = ["PART_ROWS", "pool", "run_parts", "workers"]

T = TypeVar("T")

#: The least rows per thread: below, one thread does the batch (a thread's hand-off costs as
#: much as some thousand rows of work).
PART_ROWS = 2048


def workers() -> int:
    """Return the threads a large batch is split across: the cores this process may use."""
    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1


@functools.cache
def pool() -> ThreadPoolExecutor:
    """Return the threads that run the parts of a large batch (made at the first; a process
    forked from this one makes its own, the parent's threads not being copied)."""
    return ThreadPoolExecutor(max_workers=workers(), thread_name_prefix="polishbot-batch")


def run_parts(n: int, work: Callable[[int, int], T]) -> list[T]:
    """Return ``work(start, stop)`` over the rows [0, n) split into parts of at least
    :data:`PART_ROWS` rows, one part a thread (all of them in this thread below that)."""
    parts = min(workers(), n // PART_ROWS) or 1
    if parts == 1:
        return [work(0, n)]
    bounds = [n * k // parts for k in range(parts + 1)]
    return list(pool().map(lambda k: work(bounds[k], bounds[k + 1]), range(parts)))


if hasattr(os, "register_at_fork"):  # POSIX (Windows does not fork)
    os.register_at_fork(after_in_child=pool.cache_clear)
