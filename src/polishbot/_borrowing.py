"""numba's ``njit`` for a kernel whose arrays are all borrowed: one that neither allocates nor
returns an array, compiled without numba's reference counting.

numba counts the references of every array a compiled function receives: an atomic increment at
its entry and a decrement at each exit, for each array, which LLVM keeps even where it inlines
the function. On a small per-sample function they cost as much as its arithmetic (the plant's
step and observation, inlined and on their own scratch: 2.1–2.2 µs with them, 1.0–1.3 µs
without). Without the counting (numba's
``_nrt=False``, with which numba compiles its own string and sort helpers) the arrays are the
caller's for the call's duration, as they are anyway; numba refuses, at compile time, an
allocation in such a function, so it cannot leak or free what it does not own.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, TypeVar, cast

from numba import njit

__all__ = ["borrowing"]

F = TypeVar("F", bound=Callable[..., Any])


def borrowing(signature: str | None = None, **options: Any) -> Callable[[F], F]:
    """Return a decorator that compiles a function as ``njit(signature, cache=True,
    error_model="numpy", **options)`` without reference counting."""
    opts: dict[str, Any] = {"cache": True, "error_model": "numpy", "_nrt": False, **options}

    def wrap(fn: F) -> F:
        return cast(F, njit(signature, **opts)(fn) if signature is not None else njit(**opts)(fn))

    return wrap
