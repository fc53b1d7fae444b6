"""Timing helpers for the benchmarks (run by hand; never part of the tests)."""

from __future__ import annotations

import time
from collections.abc import Callable


def per_call(fn: Callable[[], object], repeat: int = 5, min_time: float = 0.2) -> float:
    """Return the best-of-``repeat`` time of one call of ``fn`` [s]."""
    n = 1
    while True:
        t0 = time.perf_counter()
        for _ in range(n):
            fn()
        dt = time.perf_counter() - t0
        if dt >= min_time / repeat:
            break
        n *= 2
    best = dt / n
    for _ in range(repeat - 1):
        t0 = time.perf_counter()
        for _ in range(n):
            fn()
        best = min(best, (time.perf_counter() - t0) / n)
    return best


def interleaved(
    fns: dict[str, Callable[[], object]], rounds: int = 9, min_time: float = 0.02
) -> dict[str, float]:
    """Return the best time of one call of each of ``fns`` [s], timed in turn, round after
    round, so that each sees the same machine: this one's speed drifts by tens of per cent
    within a minute."""
    counts = {}
    for name, fn in fns.items():  # calls per timing: enough for ``min_time``
        n = 1
        while True:
            t0 = time.perf_counter()
            for _ in range(n):
                fn()
            if time.perf_counter() - t0 >= min_time:
                break
            n *= 2
        counts[name] = n
    best = dict.fromkeys(fns, float("inf"))
    for _ in range(rounds):
        for name, fn in fns.items():
            n = counts[name]
            t0 = time.perf_counter()
            for _ in range(n):
                fn()
            best[name] = min(best[name], (time.perf_counter() - t0) / n)
    return best


def fmt(seconds: float) -> str:
    """Return a duration with a readable unit."""
    if seconds < 1e-6:
        return f"{seconds * 1e9:8.1f} ns"
    if seconds < 1e-3:
        return f"{seconds * 1e6:8.2f} µs"
    if seconds < 1:
        return f"{seconds * 1e3:8.2f} ms"
    return f"{seconds:8.3f} s "
