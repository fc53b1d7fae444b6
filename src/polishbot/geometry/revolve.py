"""A wall profile made a surface: its generatrix sampled where it bends, and revolved about x.

The workpiece is a body of revolution about the x axis (the deputy body's axis). Its inner wall
is the profile (x, y ≥ 0) turned through 2π: the point at arc length s and angle φ about x is
(x(s), y(s) cos φ, y(s) sin φ). These functions give that surface as a triangle mesh for the
file formats (URDF, MCAP markers); they are plain numpy.
"""

from __future__ import annotations

import itertools
import math

import numpy as np
import numpy.typing as npt

from polishbot.errors import ParameterError
from polishbot.geometry.curves import Path

__all__ = ["revolve_profile", "sample_profile", "thin_polyline"]

Array = npt.NDArray[np.float64]
IndexArray = npt.NDArray[np.int64]

#: A profile point this close to the axis [m] is a pole: one vertex, not a ring.
POLE_RADIUS = 1e-6


def sample_profile(path: Path, max_turn: float = math.radians(3.0), max_step: float = 0.05) -> Array:
    """Return points (n, 2) along ``path`` [m], both ends included, kept where the tangent has
    turned by more than ``max_turn`` [rad] since the last kept point or ``max_step`` [m] of arc
    has passed: few points on straight runs, many on tight bends."""
    if not (0.0 < max_turn < math.pi and max_step > 0.0):
        raise ParameterError("max_turn, max_step", (max_turn, max_step), "must be in (0, π) and > 0")
    fine = min(1e-3, max_step / 4.0)
    s = np.linspace(0.0, path.length, max(math.ceil(path.length / fine) + 1, 2))
    pts, tan = path.point(s), path.tangent(s)
    keep = [0]
    for i in range(1, len(s) - 1):
        j = keep[-1]
        turn = math.acos(min(1.0, max(-1.0, float(tan[i] @ tan[j]))))
        if turn > max_turn or s[i] - s[j] > max_step:
            keep.append(i)
    keep.append(len(s) - 1)
    return np.asarray(pts[keep], dtype=np.float64)


def thin_polyline(points: Array, step: float) -> Array:
    """Return the polyline ``points`` (n, d) thinned to about ``step`` [m] of arc apart, both
    ends kept (for drawing a 1 mm wall polyline in a file or a page)."""
    pts = np.asarray(points, dtype=np.float64)
    seg = np.linalg.norm(np.diff(pts, axis=0), axis=1)
    s = np.concatenate([[0.0], np.cumsum(seg)])
    keep = np.unique(np.searchsorted(s, np.arange(0.0, s[-1], step)))
    keep = np.append(keep[keep < len(pts) - 1], len(pts) - 1)
    return np.asarray(pts[keep], dtype=np.float64)


def revolve_profile(points: Array, segments: int = 64) -> tuple[Array, IndexArray]:
    """Return the surface of revolution of ``points`` (n, 2) about the x axis as (vertices (m, 3)
    [m], triangles (k, 3) of vertex indices), ``segments`` steps in φ.

    A point on the axis (y < 1 µm: a pole) is one vertex closing a fan. The triangles are wound
    so that their normals point toward the axis, into the shell, where the arm works, when the
    profile runs from the near pole to the far one (as :func:`~polishbot.geometry.check_profile`
    orients it).
    """
    pts = np.asarray(points, dtype=np.float64)
    if pts.ndim != 2 or pts.shape[1] != 2 or len(pts) < 2 or not np.isfinite(pts).all():
        raise ParameterError("points", pts.shape, "must be finite (n >= 2, 2) profile points")
    if not 3 <= segments <= 4096:
        raise ParameterError("segments", segments, "must be in [3, 4096]")
    phi = np.arange(segments) * (2.0 * math.pi / segments)
    cos, sin = np.cos(phi), np.sin(phi)
    verts: list[Array] = []
    rings: list[IndexArray] = []  # the vertex indices of each profile point (one for a pole)
    n = 0
    for x, y in pts:
        if abs(y) < POLE_RADIUS:
            verts.append(np.array([[x, 0.0, 0.0]]))
            rings.append(np.full(segments, n, dtype=np.int64))
            n += 1
        else:
            verts.append(np.column_stack([np.full(segments, x), y * cos, y * sin]))
            rings.append(np.arange(n, n + segments, dtype=np.int64))
            n += segments
    tris: list[IndexArray] = []
    nxt = np.roll(np.arange(segments), -1)
    for a, b in itertools.pairwise(rings):
        a0, a1, b0, b1 = a, a[nxt], b, b[nxt]
        # Quad (a0, a1, b1, b0) in two triangles; drop the ones a pole makes degenerate.
        for t in (np.column_stack([a0, b0, a1]), np.column_stack([a1, b0, b1])):
            good = (t[:, 0] != t[:, 1]) & (t[:, 1] != t[:, 2]) & (t[:, 0] != t[:, 2])
            tris.append(t[good])
    return np.vstack(verts), np.vstack(tris).astype(np.int64)
