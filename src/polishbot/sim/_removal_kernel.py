"""The removal's sweep compiled with numba: :func:`polishbot.sim.removal.swept_depth`'s
arithmetic cell by cell, in machine code.

The numpy sweep stays the reference: ``tests/sim/test_removal.py`` holds this kernel against
it to 1e-12 of the deepest cell on random paths, dwells and pole caps included (the two take
``arcsin`` from different libraries, so they need not agree in the last bit).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from polishbot._jitmath import remainder

__all__ = ["swept_depth_kernel"]


@njit(cache=True, error_model="numpy")
def _pmod(x: float, y: float) -> float:
    """Return numpy's remainder of x by y > 0 (the sign of y)."""
    m = np.fmod(x, y)
    if m != 0.0 and m < 0.0:
        m += y
    return float(m)


@njit(cache=True, error_model="numpy")
def _antiderivative(u: float, c2: float) -> float:
    """∫₀ᵘ √(c² − x²) dx for |u| ≤ c (removal._antiderivative)."""
    c = math.sqrt(c2)
    ratio = u / c if c > 0.0 else 0.0
    ratio = min(max(ratio, -1.0), 1.0)
    return 0.5 * (u * math.sqrt(max(c2 - u * u, 0.0)) + c2 * math.asin(ratio))


@njit(cache=True, error_model="numpy", nogil=True)
def swept_depth_kernel(
    grid_s: np.ndarray, grid_phi: np.ndarray, grid_rho: np.ndarray, s: np.ndarray, phi: np.ndarray,
    work: np.ndarray, a: float, preston: float, out: np.ndarray,
) -> None:  # fmt: skip
    """Add to ``out`` (cells along s, along φ) the depth each segment of the footprint's path
    removes (see :func:`~polishbot.sim.removal.swept_depth`). It frees the GIL: parts of a long
    path are swept on threads of their own, each into its own ``out``."""
    n_s, n_phi = grid_s.shape[0], grid_phi.shape[0]
    two_pi = 2.0 * math.pi
    dphi_cell = two_pi / n_phi
    ds_cell = grid_s[1] - grid_s[0] if n_s > 1 else max(a, 1e-3)
    p_scale = preston * 3.0 / (2.0 * math.pi * a * a)
    seen = np.full(n_phi, -1)
    for i in range(work.shape[0]):
        if not work[i] > 0.0:
            continue
        s0, s1 = s[i], s[i + 1]
        p0 = phi[i]
        dp = remainder(phi[i + 1] - p0, two_pi)
        lo, hi = min(s0, s1) - a, max(s0, s1) + a
        r0 = max(0, math.floor(lo / ds_cell - 0.5))
        r1 = min(n_s, math.ceil(hi / ds_cell + 0.5))
        if r0 >= r1:
            continue
        rho_min = grid_rho[r0]
        for r in range(r0 + 1, r1):
            rho_min = min(rho_min, grid_rho[r])
        rho_min = max(rho_min, 1e-9)
        reach = (a / rho_min) + abs(dp)
        mid = p0 + 0.5 * dp
        if reach >= math.pi:
            c0, c1 = 0, n_phi - 1
        else:
            c0 = math.floor((mid - reach) / dphi_cell - 0.5)
            c1 = math.ceil((mid + reach) / dphi_cell + 0.5)
        w = work[i]
        for cc in range(c0, c1 + 1):
            col = cc % n_phi
            if seen[col] == i:  # a column reached twice round the circle counts once
                continue
            seen[col] = i
            dpc = _pmod(grid_phi[col] - p0 + math.pi, two_pi) - math.pi
            for r in range(r0, r1):
                rho = grid_rho[r]
                du_s = grid_s[r] - s0
                du_t = rho * dpc
                es, et = s1 - s0, rho * dp
                length = math.sqrt(es * es + et * et)
                moving = length > 1e-9
                safe = length if moving else 1.0
                ux, uy = es / safe, et / safe
                along = du_s * ux + du_t * uy
                cross = du_s * uy - du_t * ux
                c2 = a * a - cross * cross
                c2p = max(c2, 0.0)
                c = math.sqrt(c2p)
                u0 = min(max(-along, -c), c)
                u1 = min(max(length - along, -c), c)
                line = 0.0
                if moving and c2 > 0.0:
                    line = (_antiderivative(u1, c2p) - _antiderivative(u0, c2p)) / a / safe
                dwell = 0.0
                if not moving:
                    r2 = du_s * du_s + du_t * du_t
                    dwell = math.sqrt(min(max(1.0 - r2 / (a * a), 0.0), math.inf))
                out[r, col] += p_scale * w * line + p_scale * w * dwell
