"""A measured removal target onto the planning grid, as metrology delivers it (SI inside: m, rad,
m of depth). Three shapes of data, each with its own stated method:

* a **grid**, complete in (s, φ) with any spacing (:func:`grid_target`): bilinear, periodic in φ,
  as it stands;
* **meridian traces**, a profilometer's few lines along s at fixed angles (:func:`traces_target`):
  each trace linear along s; around the circumference a periodic cubic spline through the traces
  (scipy's ``CubicSpline``, ``bc_type="periodic"``; linear between two traces, the trace's own
  value with one);
* **scattered points**, a CMM's or a point cloud's once it is on the surface
  (:func:`scattered_target`, :func:`onto_meridian`): scipy's ``RBFInterpolator``, a thin-plate
  spline with a linear term and a stated smoothing, over the surface's own metric (each point at
  (s, ρ(s)·cos φ, ρ(s)·sin φ), so that φ is periodic and a pole is a point).

Traces and scattered points are evaluated once on a resampling grid of :data:`RESAMPLE_DS` ×
:data:`RESAMPLE_DPHI` over the whole meridian, and the planner reads that grid bilinearly.

Where the data does not reach, nothing is extrapolated: those nodes are marked uncovered
(:attr:`TargetMap.covered`), the plan removes the covered mean depth there, and the metrics and the
removal figure leave them out and report them. A grid and traces cover the arc lengths between
their first and last nodes (for traces: the lengths every trace reaches); scattered points cover
the triangles of their Delaunay triangulation in (s, ρ(s)·φ), periodic in φ, whose longest edge
is at most :data:`GAP_FACTOR` times the median triangle's.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import numpy as np
import numpy.typing as npt

from polishbot.geometry.curves import Path
from polishbot.sim.coverage.target import TargetMap

__all__ = [
    "GAP_FACTOR",
    "RESAMPLE_DPHI",
    "RESAMPLE_DS",
    "grid_target",
    "onto_meridian",
    "scattered_target",
    "traces_target",
]

Array = npt.NDArray[np.float64]
#: The resampling grid of traces and scattered points: arc length [m] and angle [rad] per node.
RESAMPLE_DS = 0.005
RESAMPLE_DPHI = math.radians(2.0)
#: A triangle of scattered points whose longest edge is over this times the median triangle's
#: longest edge is a gap in the data, not covered.
GAP_FACTOR = 3.0
#: Scattered sets larger than this are interpolated by the RBF on each query's nearest
#: :data:`NEIGHBORS` points, not on all of them (the global system grows as the cube).
GLOBAL_RBF_MAX = 2000
NEIGHBORS = 64
#: The resampling's queries evaluated at once (memory).
CHUNK = 20000
#: The share of φ's period either side of the seam whose points the triangulation copies across.
SEAM_BAND = 0.2


def _nodes(length: float) -> tuple[Array, Array]:
    """Return the resampling grid's nodes: s over [0, length], φ over [0, 2π)."""
    n_s = max(2, math.ceil(length / RESAMPLE_DS - 1e-9) + 1)
    n_phi = max(4, round(2.0 * math.pi / RESAMPLE_DPHI))
    return np.linspace(0.0, length, n_s), 2.0 * math.pi * np.arange(n_phi) / n_phi


def grid_target(s: Array, phi: Array, depth: Array, source: str) -> TargetMap:
    """Return the target of a complete grid: ``s`` [m] and ``phi`` [rad] its increasing nodes,
    ``depth`` [m] of shape (len(s), len(phi)); bilinear, periodic in φ (see the module)."""
    return TargetMap(s, phi, depth, source, method="bilinear on the map's own grid, periodic in φ")


def traces_target(
    phis: Sequence[float] | Array, s: Sequence[Array], depth: Sequence[Array], length: float, source: str
) -> TargetMap:
    """Return the target of meridian traces: trace k at the angle ``phis[k]`` [rad] holds depths
    ``depth[k]`` [m] at increasing arc lengths ``s[k]`` [m]; resampled over a meridian ``length``
    [m] long (see the module)."""
    from scipy.interpolate import CubicSpline

    order = np.argsort(np.asarray(phis, dtype=np.float64))
    angles = np.asarray(phis, dtype=np.float64)[order]
    s_nodes, phi_nodes = _nodes(length)
    lo = max(float(s[k][0]) for k in order)
    hi = min(float(s[k][-1]) for k in order)
    rows = np.stack([np.interp(s_nodes, s[k], depth[k]) for k in order], axis=1)
    n = len(angles)
    if n == 1:
        values = np.repeat(rows, len(phi_nodes), axis=1)
        how = "one meridian trace, linear along s, the same all round"
    elif n == 2:
        ext = np.concatenate([angles, angles[:1] + 2.0 * math.pi])
        values = np.stack([np.interp(phi_nodes, ext, np.append(r, r[0]), period=2.0 * math.pi) for r in rows])
        how = "2 meridian traces, linear along s and linear around the circumference"
    else:
        ext = np.concatenate([angles, angles[:1] + 2.0 * math.pi])
        spline = CubicSpline(ext, np.concatenate([rows, rows[:, :1]], axis=1), axis=1, bc_type="periodic")
        values = spline(np.where(phi_nodes < ext[0], phi_nodes + 2.0 * math.pi, phi_nodes))
        how = (
            f"{n} meridian traces, linear along s; around the circumference a periodic cubic "
            "spline through them (scipy CubicSpline, bc_type='periodic')"
        )
    covered = np.broadcast_to(((s_nodes >= lo - 1e-12) & (s_nodes <= hi + 1e-12))[:, None], values.shape)
    return _filled(s_nodes, phi_nodes, values, covered, source, how)


def scattered_target(
    s: Array, phi: Array, depth: Array, rho_of: Callable[[Array], Array], length: float,
    smoothing: float, source: str,
) -> TargetMap:  # fmt: skip
    """Return the target of scattered points (s [m], φ [rad], depth [m]) on a meridian ``length``
    [m] long whose wall lies ``rho_of(s)`` [m] off the axis: a thin-plate-spline RBF with
    ``smoothing`` (scipy's), resampled; covered where the data's triangulation is (see the module).
    Raises ValueError where the points cannot define a surface (all on one line or one ring)."""
    from scipy.interpolate import RBFInterpolator

    s_nodes, phi_nodes = _nodes(length)
    points = _embed(s, phi, rho_of(s))
    neighbors = None if len(s) <= GLOBAL_RBF_MAX else NEIGHBORS
    try:
        rbf = RBFInterpolator(
            points, depth, kernel="thin_plate_spline", smoothing=smoothing, degree=1, neighbors=neighbors
        )
    except (ValueError, np.linalg.LinAlgError) as exc:
        raise ValueError(
            f"the points do not span the surface (they lie on one line or one ring): {exc}"
        ) from None
    ss, pp = np.meshgrid(s_nodes, phi_nodes, indexing="ij")
    queries = _embed(ss.ravel(), pp.ravel(), np.repeat(rho_of(s_nodes), len(phi_nodes)))
    values = np.concatenate([rbf(queries[i : i + CHUNK]) for i in range(0, len(queries), CHUNK)])
    covered = _triangulated(s, phi, rho_of(s), s_nodes, phi_nodes, rho_of(s_nodes))
    how = (
        f"{len(s)} scattered points: a thin-plate-spline RBF (scipy RBFInterpolator, degree 1, "
        f"smoothing {smoothing:g}{'' if neighbors is None else f', the nearest {neighbors} points'}) "
        "over (s, ρ·cos φ, ρ·sin φ)"
    )
    return _filled(s_nodes, phi_nodes, values.reshape(ss.shape), covered, source, how)


def onto_meridian(points: Array, wall: Path) -> tuple[Array, Array, Array]:
    """Return (s [m], φ [rad] in [0, 2π), distance [m]) of points (x, y, z) [m] in the drawing's
    frame on the surface of revolution of ``wall`` about x: φ = atan2(z, y), and s and the
    distance of the meridian's nearest point to (x, √(y² + z²)) (the wall's own nearest-point
    query, :meth:`polishbot.environment.Surface.closest`, on vertices every 0.2 mm)."""
    from polishbot.environment import Surface

    meridian = Surface.from_path(wall, spacing=2e-4, name="drawing")
    s, _, dist = meridian.closest(np.column_stack([points[:, 0], np.hypot(points[:, 1], points[:, 2])]))
    phi = np.mod(np.arctan2(points[:, 2], points[:, 1]), 2.0 * math.pi)
    return np.asarray(s), phi, np.asarray(dist)


def _embed(s: Array, phi: Array, rho: Array) -> Array:
    """Return points (s, ρ·cos φ, ρ·sin φ) [m]: the surface's own metric, φ periodic."""
    return np.column_stack([s, rho * np.cos(phi), rho * np.sin(phi)])


def _triangulated(
    s: Array, phi: Array, rho: Array, s_nodes: Array, phi_nodes: Array, rho_nodes: Array
) -> npt.NDArray[np.bool_]:
    """Return which nodes (len(s_nodes), len(phi_nodes)) lie in a triangle of the data's Delaunay
    triangulation in (s, ρ·φ), unrolled with the points near φ = 0 and 2π copied across the seam,
    that is not a gap (its longest edge at most GAP_FACTOR times the median triangle's)."""
    from scipy.spatial import Delaunay, QhullError

    # The points within a fifth of the period of φ = 0 and 2π copied across the seam.
    shift = 2.0 * math.pi
    low, high = phi < SEAM_BAND * shift, phi > (1.0 - SEAM_BAND) * shift
    pts = np.concatenate(
        [
            np.column_stack([s[high], rho[high] * (phi[high] - shift)]),
            np.column_stack([s, rho * phi]),
            np.column_stack([s[low], rho[low] * (phi[low] + shift)]),
        ]
    )
    try:
        tri = Delaunay(pts)
    except (QhullError, ValueError):
        return np.zeros((len(s_nodes), len(phi_nodes)), dtype=bool)
    corners = pts[tri.simplices]
    edges = np.linalg.norm(corners - np.roll(corners, 1, axis=1), axis=2).max(axis=1)
    keep = edges <= GAP_FACTOR * float(np.median(edges))
    ss, pp = np.meshgrid(s_nodes, phi_nodes, indexing="ij")
    rr = np.broadcast_to(rho_nodes[:, None], ss.shape)
    found = tri.find_simplex(np.column_stack([ss.ravel(), (rr * pp).ravel()]))
    inside = (found >= 0) & keep[np.maximum(found, 0)]
    return np.asarray(inside.reshape(ss.shape), dtype=bool)


def _filled(
    s: Array, phi: Array, values: Array, covered: npt.NDArray[np.bool_], source: str, how: str
) -> TargetMap:
    """Return the resampled target (depths below 0, an interpolant's overshoot, at 0). The
    uncovered nodes keep the interpolant's value, so that a covered cell beside them is
    interpolated from it; the target there is the covered mean (:meth:`TargetMap.on`)."""
    depth = np.maximum(values, 0.0)
    return TargetMap(
        s, phi, np.asarray(depth, dtype=np.float64), source, covered=np.array(covered, dtype=bool), method=how
    )
