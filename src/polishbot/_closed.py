"""Compiled kernels closed to one signature (private).

A kernel compiled for one signature and then closed (numba's ``disable_compile``) refuses any
other argument types with a TypeError at dispatch, instead of compiling a specialization for
them. numba refuses to compile a closed kernel again, even for the signature it has, so the first
use is serialized here: threads that plan or evaluate at once each get the one closed kernel.
"""

from __future__ import annotations

import threading
from typing import Any

__all__ = ["closed"]

_lock = threading.Lock()
_done: set[int] = set()  # the kernels closed so far, by id (each is a module's global, kept alive)


def closed(kernel: Any, signature: Any) -> Any:
    """Return the numba dispatcher ``kernel`` compiled, or loaded from numba's cache, for
    ``signature`` and closed to further compilation (any number of times, from any thread)."""
    with _lock:
        if id(kernel) not in _done:
            kernel.compile(signature)
            kernel.disable_compile()
            _done.add(id(kernel))
    return kernel
