"""The threads that split a large batch for the compiled kernels that release the GIL (private).

A kernel compiled with ``nogil=True`` runs in parallel on Python threads, without numba's own
threading layer (whose default, the work queue, may not be entered from two threads at once).
"""

from __future__ import annotations

import functools
import os
from concurrent.futures import ThreadPoolExecutor

__all__ = ["PART_ROWS", "pool", "workers"]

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


if hasattr(os, "register_at_fork"):  # POSIX (Windows does not fork)
    os.register_at_fork(after_in_child=pool.cache_clear)
