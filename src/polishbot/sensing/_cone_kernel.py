"""A rangefinder's cone range compiled with numba: :func:`polishbot.sensing.array.cone_range`'s
coarse search and exact segment test, statement for statement in machine code.

The Python function stays the reference (``tests/sensing/test_cone_kernel.py`` holds this one
against it, bit for bit, on seeded beams), the rare case of a wall no vertex of which lies in
the cone included: the beam's edge rays, here :func:`ray_kernel`, there the surface's own ray
intersection, the same arithmetic. Cached as :mod:`polishbot.sim._plant_kernel` is.
"""

from __future__ import annotations

import math

import numpy as np

from polishbot._borrowing import borrowing

__all__ = ["cone_range_kernel", "edge_rays", "ray_kernel"]


# The signature given: called with a literal step of 1 as well, which numba would otherwise
# compile as a second specialization.
@borrowing("int64(float64[:, ::1], int64, float64, float64, float64, float64, float64, float64)")
def _nearest_in_cone(
    V: np.ndarray, step: int, ox: float, oy: float, ux: float, uy: float, cos_a: float, reach: float
) -> int:
    """Return the index of the nearest of every ``step``-th vertex inside the cone, or −1."""
    best = math.inf
    bi = -1
    for i in range(0, V.shape[0], step):
        wx, wy = V[i, 0] - ox, V[i, 1] - oy
        d = math.sqrt(wx * wx + wy * wy)
        if wx * ux + wy * uy >= cos_a * d and d <= reach and d < best:
            best, bi = d, i
    return bi


@borrowing()
def cone_range_kernel(
    V: np.ndarray, ox: float, oy: float, ux: float, uy: float, half_angle: float, max_range: float,
    coarse: int,
) -> tuple[int, float, float, float]:  # fmt: skip
    """Return (status, distance [m], x, y [m]) of the wall point nearest to the face (ox, oy)
    inside the beam about (ux, uy): status 1 a hit, 0 no hit. Where no vertex lies in the cone,
    the nearer hit of its two edge rays (:func:`edge_rays`)."""
    cos_a = math.cos(half_angle)
    reach = max_range * 1.05 + 0.01
    n = V.shape[0]
    j = _nearest_in_cone(V, coarse, ox, oy, ux, uy, cos_a, reach)
    if j < 0:
        j = _nearest_in_cone(V, 1, ox, oy, ux, uy, cos_a, reach)
        if j < 0:
            return edge_rays(V, ox, oy, ux, uy, half_angle, max_range)
    lo, hi = max(j - coarse - 2, 0), min(j + coarse + 2, n - 1)
    c, s = math.cos(half_angle), math.sin(half_angle)
    erx, ery = c * ux + s * uy, -s * ux + c * uy
    elx, ely = c * ux - s * uy, s * ux + c * uy
    best = math.inf
    bx = by = 0.0
    for k in range(lo, hi):
        ax, ay = V[k, 0], V[k, 1]
        qx, qy = V[k + 1, 0], V[k + 1, 1]
        ex, ey = qx - ax, qy - ay
        wx, wy = ax - ox, ay - oy
        t_lo, t_hi = 0.0, 1.0
        for edge in range(2):
            if edge == 0:
                c0, c1 = erx * wy - ery * wx, erx * ey - ery * ex
            else:
                c0, c1 = wx * ely - wy * elx, ex * ely - ey * elx
            if c1 > 0.0:
                t_lo = max(t_lo, -c0 / c1)
            elif c1 < 0.0:
                t_hi = min(t_hi, -c0 / c1)
            elif c0 < 0.0:
                t_hi = -1.0
        if t_lo > t_hi:
            continue
        ee = ex * ex + ey * ey
        tau = -(wx * ex + wy * ey) / ee if ee > 0.0 else 0.0
        tau = t_lo if tau < t_lo else (t_hi if tau > t_hi else tau)
        px, py = ax + tau * ex, ay + tau * ey
        dx, dy = px - ox, py - oy
        d = math.sqrt(dx * dx + dy * dy)
        if d < best:
            best, bx, by = d, px, py
    if not math.isfinite(best) or best > reach:
        return 0, 0.0, 0.0, 0.0
    return 1, best, bx, by


@borrowing()
def ray_kernel(
    V: np.ndarray, ox: float, oy: float, dx: float, dy: float, max_distance: float
) -> tuple[int, float]:
    """Return (the segment, t) of the first hit of the ray (ox, oy) + t·(dx, dy), t > 0, with
    the polyline ``V`` within ``max_distance`` (segment −1: none): ``Surface.intersect_ray``'s
    arithmetic, element for element, for a unit direction."""
    best_k = -1
    best_t = math.inf
    for k in range(V.shape[0] - 1):
        ax, ay = V[k, 0], V[k, 1]
        ex, ey = V[k + 1, 0] - ax, V[k + 1, 1] - ay
        wx, wy = ax - ox, ay - oy
        den = dx * ey - dy * ex
        t = (wx * ey - wy * ex) / den
        u = (wx * dy - wy * dx) / den
        ok = abs(den) > 1e-15 and t > 1e-12 and u >= 0.0 and u <= 1.0 and t <= max_distance
        if ok and (best_k < 0 or t < best_t):
            best_k, best_t = k, t
    return best_k, best_t


@borrowing()
def edge_rays(
    V: np.ndarray, ox: float, oy: float, ux: float, uy: float, half_angle: float, max_range: float
) -> tuple[int, float, float, float]:
    """Return (status, distance [m], x, y [m]) of the nearer hit of the beam's two edge rays,
    at ±α about (ux, uy) (status 0: neither hits within ``max_range``): ``array._edge_only``
    through ``Surface.intersect_ray``, the same arithmetic."""
    status, best, bx, by = 0, 0.0, 0.0, 0.0
    for sgn in (1.0, -1.0):
        c, s = math.cos(sgn * half_angle), math.sin(sgn * half_angle)
        dx, dy = c * ux - s * uy, s * ux + c * uy
        norm = math.sqrt(dx * dx + dy * dy)
        dx, dy = dx / norm, dy / norm
        k, t = ray_kernel(V, ox, oy, dx, dy, max_range)
        if k >= 0 and (status == 0 or t < best):
            status, best, bx, by = 1, t, ox + t * dx, oy + t * dy
    return status, best, bx, by
