"""Scalar math that numba lacks, written so that its compiled run gives Python's bits.

numba compiles neither ``math.remainder`` nor ``math.fmod``. :func:`remainder` is CPython's own
algorithm (``m_remainder`` in ``Modules/mathmodule.c``) on ``np.fmod``, which numba lowers to
LLVM's ``frem``: fmod's result is exact, so both give the same double. The tests hold it against
``math.remainder`` (``tests/test_jitmath.py``).
"""

from __future__ import annotations

import math

import numpy as np
from numba.extending import register_jitable

__all__ = ["remainder"]


@register_jitable
def remainder(x: float, y: float) -> float:
    """Return x − n·y, n the integer nearest x/y (ties to even): ``math.remainder``, except that
    y = 0 gives NaN where Python raises."""
    if math.isfinite(x) and math.isfinite(y):
        if y == 0.0:
            return math.nan
        absx, absy = abs(x), abs(y)
        m = np.fmod(absx, absy)
        c = absy - m
        if m < c:
            r = m
        elif m > c:
            r = -c
        else:  # halfway: the even multiple
            r = m - 2.0 * np.fmod(0.5 * (absx - m), absy)
        return float(math.copysign(1.0, x) * r)
    if math.isnan(x):
        return x
    if math.isnan(y):
        return y
    if math.isinf(x):
        return math.nan
    return x
