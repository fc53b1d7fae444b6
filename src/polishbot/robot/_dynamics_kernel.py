"""The arm's inverse and forward dynamics compiled with numba, for one state and for batches.

The generated ``inverse_dynamics_s`` and ``forward_terms_s``
(:mod:`polishbot.robot._dynamics_generated`) and the 3×3 solve (:mod:`polishbot.robot._sym3`)
are compiled as they are: the same source the interpreter runs, which stays the reference the
tests hold these kernels against (``tests/robot/test_dynamics_kernel.py``).

Each kernel checks that its inputs are finite and returns False (a batch: the first row that
is not) instead of computing; the caller then takes the checked path, which names the argument.
The batch kernels release the GIL. Cached beside this file like the plant's kernels.

The single-state kernels are compiled for C-contiguous float64 vectors alone, at their first
use, and then closed to more (:func:`closed`): on arguments of any other type the call raises
TypeError at once, the caller's cue for its checked path. So the fast path needs no type checks
in Python.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numba import njit

from polishbot import _closed
from polishbot.kernels import kernel
from polishbot.robot import _dynamics_generated as gen
from polishbot.robot._sym3 import solve_sym3

# The generated dynamics and the 3×3 solve are kernels of their own: the loop's blocks and the
# plant call them, compiled where they are compiled and interpreted where they are not.
kernel(gen.inverse_dynamics_s)
kernel(gen.forward_terms_s)
kernel(solve_sym3)

__all__ = ["closed", "forward_batch", "forward_one", "inverse_batch", "inverse_one"]

_inverse_s = njit(cache=True, error_model="numpy")(gen.inverse_dynamics_s)
_forward_s = njit(cache=True, error_model="numpy")(gen.forward_terms_s)
_solve = njit(cache=True, error_model="numpy")(solve_sym3)


@njit(cache=True, error_model="numpy")
def _finite9(a: np.ndarray, b: np.ndarray, c: np.ndarray, i: int) -> bool:
    """Return whether row i of a, b, c (nine numbers) is finite (x − x is 0 only for finite x)."""
    s = 0.0
    for k in range(3):
        s += (a[i, k] - a[i, k]) + (b[i, k] - b[i, k]) + (c[i, k] - c[i, k])
    return s == 0.0


@njit(cache=True, error_model="numpy")
def _inverse_row(
    p: np.ndarray, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray, i: int, out: np.ndarray
) -> None:
    t1, t2, t3 = _inverse_s(
        p[0], p[1], p[2], p[3], p[4], p[5], p[6], p[7], p[8], p[9],
        q[i, 0], q[i, 1], q[i, 2], qd[i, 0], qd[i, 1], qd[i, 2], qdd[i, 0], qdd[i, 1], qdd[i, 2],
    )  # fmt: skip
    out[i, 0], out[i, 1], out[i, 2] = t1, t2, t3


@njit(cache=True, error_model="numpy")
def _forward_row(
    p: np.ndarray, q: np.ndarray, qd: np.ndarray, tau: np.ndarray, i: int, out: np.ndarray
) -> None:
    m11, m12, m13, m22, m23, m33, h1, h2, h3 = _forward_s(
        p[0], p[1], p[2], p[3], p[4], p[5], p[6], p[7], p[8], p[9],
        q[i, 0], q[i, 1], q[i, 2], qd[i, 0], qd[i, 1], qd[i, 2],
    )  # fmt: skip
    a1, a2, a3 = _solve(m11, m12, m13, m22, m23, m33, tau[i, 0] - h1, tau[i, 1] - h2, tau[i, 2] - h3)
    out[i, 0], out[i, 1], out[i, 2] = a1, a2, a3


@njit(cache=True, error_model="numpy")
def inverse_one(p: np.ndarray, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray, out: np.ndarray) -> bool:
    """Fill ``out`` (3,) with τ for one state (each (3,)); False if a shape is not (3,), or an
    input or τ is not finite."""
    if q.shape[0] != 3 or qd.shape[0] != 3 or qdd.shape[0] != 3 or out.shape[0] != 3:
        return False
    s = 0.0
    for k in range(3):
        s += (q[k] - q[k]) + (qd[k] - qd[k]) + (qdd[k] - qdd[k])
    if s != 0.0:
        return False
    t1, t2, t3 = _inverse_s(
        p[0], p[1], p[2], p[3], p[4], p[5], p[6], p[7], p[8], p[9],
        q[0], q[1], q[2], qd[0], qd[1], qd[2], qdd[0], qdd[1], qdd[2],
    )  # fmt: skip
    out[0], out[1], out[2] = t1, t2, t3
    return bool((t1 - t1) + (t2 - t2) + (t3 - t3) == 0.0)


@njit(cache=True, error_model="numpy")
def forward_one(p: np.ndarray, q: np.ndarray, qd: np.ndarray, tau: np.ndarray, out: np.ndarray) -> bool:
    """Fill ``out`` (3,) with q̈ for one state (each (3,)); False if a shape is not (3,), or an
    input or q̈ is not finite."""
    if q.shape[0] != 3 or qd.shape[0] != 3 or tau.shape[0] != 3 or out.shape[0] != 3:
        return False
    s = 0.0
    for k in range(3):
        s += (q[k] - q[k]) + (qd[k] - qd[k]) + (tau[k] - tau[k])
    if s != 0.0:
        return False
    m11, m12, m13, m22, m23, m33, h1, h2, h3 = _forward_s(
        p[0], p[1], p[2], p[3], p[4], p[5], p[6], p[7], p[8], p[9], q[0], q[1], q[2], qd[0], qd[1], qd[2]
    )
    a1, a2, a3 = _solve(m11, m12, m13, m22, m23, m33, tau[0] - h1, tau[1] - h2, tau[2] - h3)
    out[0], out[1], out[2] = a1, a2, a3
    return bool((a1 - a1) + (a2 - a2) + (a3 - a3) == 0.0)


@njit(cache=True, error_model="numpy", nogil=True)
def inverse_batch(p: np.ndarray, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray, out: np.ndarray) -> int:
    """Fill ``out`` (N, 3) with τ row by row; return the first row with an input not finite (−1:
    none), where it stops."""
    for i in range(q.shape[0]):
        if not _finite9(q, qd, qdd, i):
            return i
        _inverse_row(p, q, qd, qdd, i, out)
    return -1


@njit(cache=True, error_model="numpy", nogil=True)
def forward_batch(p: np.ndarray, q: np.ndarray, qd: np.ndarray, tau: np.ndarray, out: np.ndarray) -> int:
    """Fill ``out`` (N, 3) with q̈ row by row; return the first row with an input not finite (−1:
    none), where it stops."""
    for i in range(q.shape[0]):
        if not _finite9(q, qd, tau, i):
            return i
        _forward_row(p, q, qd, tau, i, out)
    return -1


#: The one type the single-state kernels take: four C-contiguous float64 vectors (p, and q, q̇
#: and q̈ or τ, each (3,)) and the output, also (3,).
ONE_SIGNATURE = "boolean(float64[::1], float64[::1], float64[::1], float64[::1], float64[::1])"


def closed(kernel: Any) -> Any:
    """Return ``kernel`` (:func:`inverse_one` or :func:`forward_one`) compiled, or loaded from
    the cache, for :data:`ONE_SIGNATURE`, and closed to further compilation: on other argument
    types it raises TypeError at once (:func:`polishbot._closed.closed`)."""
    return _closed.closed(kernel, ONE_SIGNATURE)
