"""Workpiece surfaces: 2-D wall profiles in the arm's xoy plane, with ground-truth queries.

A :class:`Surface` is a dense polyline (1 mm spacing by default) sampled from an exact curve —
the shell's meridian, an analytic function, or a smoothing spline through measured points —
with the wall's unit tangent at every vertex taken from the curve itself, not from the chords.
It answers, for ground truth: the point, tangent, normal and angle γ at any arc length, the
nearest wall point to any point, and the first hit of a ray.

Conventions (as in :mod:`polishbot.robot.kinematics`): the tangent points along travel, the free
side (where the tool and the sensors are) is on its right, n̂ = (sin γ, −cos γ).

Tolerances: with 1 mm spacing the chords deviate from the curve by at most h²/(8ρ) (1.6 µm at
the shell's tightest radius of curvature, 78 mm); tangents are interpolated between vertices
(error O(h²)).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import numpy.typing as npt
from numba import njit

from polishbot.errors import ParameterError
from polishbot.geometry import Path, shell_inner_wall_path
from polishbot.kernels import call, kernel

__all__ = ["RayHit", "Surface", "folds_back"]


def folds_back(points: Any, max_turn: float = math.radians(120.0)) -> int | None:
    """Return the index of the first point where the profile turns back (by more than
    ``max_turn`` between successive chords, or repeats a point), or None."""
    p = np.asarray(points, dtype=np.float64)
    d = np.diff(p, axis=0)
    norm = np.linalg.norm(d, axis=1)
    if (norm <= 0.0).any():
        return int(np.flatnonzero(norm <= 0.0)[0]) + 1
    u = d / norm[:, None]
    cosang = np.einsum("ij,ij->i", u[:-1], u[1:])
    bad = cosang < math.cos(max_turn)
    return int(np.flatnonzero(bad)[0]) + 1 if bad.any() else None


Array = npt.NDArray[np.float64]


@dataclass(frozen=True)
class RayHit:
    """The first intersection of a ray with the wall: distance [m], point [m], arc length [m]."""

    distance: float
    point: Array
    s: float


@dataclass(frozen=True, eq=False)
class Surface:
    """A wall profile: vertices (n, 2) [m] at arc lengths s (n,) [m], unit tangents (n, 2).

    Build one with :meth:`from_path`, :meth:`from_function`, :meth:`shell` or
    :meth:`from_points`; add deviations with :mod:`polishbot.environment.deviations`.
    """

    vertices: Array
    s: Array
    tangents: Array
    name: str = "surface"
    _tree: tuple[Array, Array] | None = field(init=False, repr=False, default=None)

    def __post_init__(self) -> None:
        v = np.ascontiguousarray(self.vertices, dtype=np.float64)
        if v.ndim != 2 or v.shape[1] != 2 or v.shape[0] < 4:
            raise ParameterError("vertices", f"shape {v.shape}", "must be (n, 2) with n >= 4")
        if not np.isfinite(v).all():
            raise ParameterError("vertices", "array", "must be finite")
        object.__setattr__(self, "vertices", v)
        t = np.asarray(self.tangents, dtype=np.float64)
        t = t / np.linalg.norm(t, axis=1, keepdims=True)
        object.__setattr__(self, "tangents", t)

    # -- construction --------------------------------------------------------------------
    @classmethod
    def from_function(
        cls, point: Callable[[Array], Array], length: float, spacing: float = 1e-3, name: str = "surface"
    ) -> Surface:
        """Return the curve s ↦ point(s) for s in [0, length], sampled every ``spacing`` [m].

        ``point`` must be parameterized by arc length (or close to it: the arc lengths are
        re-measured along the dense samples). Tangents by central differences on a finer grid.
        """
        if not (math.isfinite(length) and length > 0):
            raise ParameterError("length", length, "must be finite and > 0")
        n = max(math.ceil(length / spacing) + 1, 4)
        u = np.linspace(0.0, length, n)
        pts = np.asarray(point(u), dtype=np.float64)
        h = min(spacing, length / n) * 1e-3
        fwd = np.asarray(point(np.minimum(u + h, length)), dtype=np.float64)
        back = np.asarray(point(np.maximum(u - h, 0.0)), dtype=np.float64)
        tan = fwd - back
        return cls._from_samples(pts, tan, name)

    @classmethod
    def from_path(cls, path: Path, spacing: float = 1e-3, name: str = "path") -> Surface:
        """Return the wall along a :class:`~polishbot.geometry.Path`, exact tangents per section."""
        n = max(math.ceil(path.length / spacing) + 1, 4)
        # Include every joint exactly, so that a corner in curvature sits on a vertex.
        u = np.unique(np.concatenate([np.linspace(0.0, path.length, n), path.joint_s]))
        return cls._from_samples(path.point(u), path.tangent(u), name)

    @classmethod
    def shell(
        cls,
        radius: float = 0.313,
        cylinder_length: float = 0.850,
        head_depth: float | None = None,
        x0: float = 0.0,
        spacing: float = 1e-3,
    ) -> Surface:
        """Return the shell's inner wall (2:1 heads and a cylinder), the planning path's geometry."""
        return cls.from_path(shell_inner_wall_path(radius, cylinder_length, head_depth, x0), spacing, "shell")

    @classmethod
    def from_points(
        cls, points: Any, smoothing: float = 0.0, spacing: float = 1e-3, name: str = "profile"
    ) -> Surface:
        """Return the wall through measured points (n, 2) [m], in order along the wall.

        A parametric cubic smoothing spline (scipy's ``splprep``) runs through them:
        ``smoothing`` [m] is the expected RMS scatter of the points about the true wall (0
        interpolates). The points must be finite, at least four, and must not fold back.
        """
        from scipy.interpolate import splev, splprep

        pts = np.asarray(points, dtype=np.float64)
        if pts.ndim != 2 or pts.shape[1] != 2 or len(pts) < 4:
            raise ParameterError("points", f"shape {pts.shape}", "must be (n, 2) with n >= 4")
        if not np.isfinite(pts).all():
            raise ParameterError("points", "array", "must be finite")
        fold = folds_back(pts)
        if fold is not None:
            raise ParameterError("points", f"point {fold}", "the profile folds back on itself there")
        chord = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(pts, axis=0), axis=1))])
        tck, _ = splprep(pts.T, u=chord / chord[-1], s=len(pts) * smoothing**2, k=3)
        n = max(math.ceil(chord[-1] / spacing) + 1, 4)
        u = np.linspace(0.0, 1.0, n)
        xy = np.column_stack(splev(u, tck))
        d = np.column_stack(splev(u, tck, der=1))
        return cls._from_samples(xy, d, name)

    @classmethod
    def _from_samples(cls, pts: Array, tan: Array, name: str) -> Surface:
        seg = np.linalg.norm(np.diff(pts, axis=0), axis=1)
        keep = np.concatenate([[True], seg > 1e-12])
        pts, tan = pts[keep], tan[keep]
        seg = np.linalg.norm(np.diff(pts, axis=0), axis=1)
        s = np.concatenate([[0.0], np.cumsum(seg)])
        return cls(pts, s, tan, name)

    def past_poles(self, length: float = 0.15, max_tilt: float = 0.1) -> Surface:
        """Return the wall continued past its poles by ``length`` [m] of arc each way.

        A meridian of a closed body of revolution ends where it meets the axis, square to it
        (a pole); there the wall goes on as the mirror image of the meridian across the axis
        (the line through the pole parallel to x). The sensors see that part; a profile that
        simply stopped would show them an edge no real shell has. An end whose tangent is more
        than ``max_tilt`` [rad] from square to the axis is not a pole and is left as it is. The
        arc length s starts at the new first vertex.
        """
        v, t, s = self.vertices, self.tangents, self.s
        parts_v, parts_t = [], []
        if length > 0 and abs(t[0, 0]) / np.hypot(*t[0]) < math.sin(max_tilt):
            m = (s > 0) & (s <= length)
            y0 = v[0, 1]
            parts_v.append(np.column_stack([v[m, 0], 2 * y0 - v[m, 1]])[::-1])
            parts_t.append(np.column_stack([-t[m, 0], t[m, 1]])[::-1])
        parts_v.append(v)
        parts_t.append(t)
        if length > 0 and abs(t[-1, 0]) / np.hypot(*t[-1]) < math.sin(max_tilt):
            m = (s < s[-1]) & (s >= s[-1] - length)
            y1 = v[-1, 1]
            parts_v.append(np.column_stack([v[m, 0], 2 * y1 - v[m, 1]])[::-1])
            parts_t.append(np.column_stack([-t[m, 0], t[m, 1]])[::-1])
        if len(parts_v) == 1:
            return self
        return type(self)._from_samples(
            np.vstack(parts_v), np.vstack(parts_t), f"{self.name}, past the poles"
        )

    def with_vertices(self, vertices: Array, tangents: Array, name: str | None = None) -> Surface:
        """Return a surface on new vertices and tangents (arc lengths re-measured)."""
        return type(self)._from_samples(vertices, tangents, name or self.name)

    # -- queries ---------------------------------------------------------------------------
    @property
    def length(self) -> float:
        """Return the wall's length along the profile [m]."""
        return float(self.s[-1])

    def point(self, s: Any) -> Array:
        """Return the wall point(s) at arc length s [m], shape (..., 2)."""
        ss = np.clip(np.asarray(s, dtype=np.float64), 0.0, self.length)
        return np.stack(
            [np.interp(ss, self.s, self.vertices[:, 0]), np.interp(ss, self.s, self.vertices[:, 1])], axis=-1
        )

    def tangent(self, s: Any) -> Array:
        """Return the unit tangent(s) at s, interpolated between vertices, shape (..., 2)."""
        ss = np.clip(np.asarray(s, dtype=np.float64), 0.0, self.length)
        t = np.stack(
            [np.interp(ss, self.s, self.tangents[:, 0]), np.interp(ss, self.s, self.tangents[:, 1])], axis=-1
        )
        return t / np.linalg.norm(t, axis=-1, keepdims=True)  # type: ignore[no-any-return]

    def gamma(self, s: Any) -> Array:
        """Return γ, the tangent's angle from the x axis [rad], at s."""
        t = self.tangent(s)
        return np.arctan2(t[..., 1], t[..., 0])

    def normal(self, s: Any) -> Array:
        """Return n̂ = (sin γ, −cos γ), the unit normal into the free side, at s."""
        t = self.tangent(s)
        return np.stack([t[..., 1], -t[..., 0]], axis=-1)

    def circles(self) -> tuple[Array, Array]:
        """Return the tree of circles bounding the vertices (:func:`_circle_tree`), built at the
        first nearest-point query."""
        if self._tree is None:
            object.__setattr__(self, "_tree", _circle_tree(self.vertices))
        assert self._tree is not None
        return self._tree

    def closest(self, p: Any) -> tuple[Array, Array, Array]:
        """Return (s, wall point, distance) of the wall point nearest to p [m] (p: (2,) or (n, 2)):
        on the two segments beside the nearest vertex (:func:`_nearest_vertices`), compiled
        (:func:`_closest_on_segments`). Raises :class:`ParameterError` for points that are not
        finite (x, y) pairs."""
        pts = np.ascontiguousarray(np.atleast_2d(np.asarray(p, dtype=np.float64)))
        if pts.ndim != 2 or pts.shape[1] != 2:
            raise ParameterError("p", f"shape {np.shape(p)}", "must be a point (x, y) or points (n, 2) [m]")
        if not np.all(np.isfinite(pts)):
            raise ParameterError("p", "NaN or inf", "must be finite [m]")
        idx = np.empty(len(pts), dtype=np.int64)
        _nearest_vertices(self.vertices, *self.circles(), pts, idx)
        best_s, best_q, best_d = np.empty(len(pts)), np.empty((len(pts), 2)), np.empty(len(pts))
        _closest_on_segments(self.vertices, self.s, pts, idx, best_s, best_q, best_d)
        if np.ndim(p) == 1:
            return best_s[0], best_q[0], best_d[0]
        return best_s, best_q, best_d

    def signed_distance(self, p: Any) -> Array:
        """Return the distance of p from the wall, positive on the free side [m]."""
        s, q, d = self.closest(p)
        n = self.normal(s)
        side = np.sign(
            np.sum(
                (np.atleast_2d(np.asarray(p, dtype=np.float64)) - np.atleast_2d(q)) * np.atleast_2d(n),
                axis=-1,
            )
        )
        out = np.where(side == 0, 1.0, side) * np.atleast_1d(d)
        return out[0] if np.ndim(p) == 1 else out

    def intersect_ray(
        self, origin: Any, direction: Any, max_distance: float = math.inf, compiled: bool = True
    ) -> RayHit | None:
        """Return the first hit of the ray origin + t·direction (t > 0) with the wall, or None
        (:func:`ray_kernel`)."""
        o = np.asarray(origin, dtype=np.float64)
        d = np.asarray(direction, dtype=np.float64)
        d = d / math.sqrt(d[0] * d[0] + d[1] * d[1])  # (a compiled loop's arithmetic too)
        ox, oy, dx, dy = float(o[0]), float(o[1]), float(d[0]), float(d[1])
        V = self.vertices
        k, tk = call(ray_kernel, V, ox, oy, dx, dy, float(max_distance), compiled=compiled)
        if k < 0:
            return None
        ax, ay = V[k, 0], V[k, 1]
        ex, ey = V[k + 1, 0] - ax, V[k + 1, 1] - ay
        wx, wy = ax - ox, ay - oy
        u = (wx * dy - wy * dx) / (dx * ey - dy * ex)
        s = float(self.s[k] + u * (self.s[k + 1] - self.s[k]))
        return RayHit(float(tk), o + float(tk) * d, s)


@kernel
def ray_kernel(
    V: np.ndarray, ox: float, oy: float, dx: float, dy: float, max_distance: float
) -> tuple[int, float]:
    """Return (the segment, t) of the first hit of the ray (ox, oy) + t·(dx, dy), t > 0, with
    the polyline ``V`` within ``max_distance`` (segment −1: none), for a unit direction."""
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


#: Vertices per leaf of the tree of bounding circles (:func:`_circle_tree`).
LEAF = 8


def _circle_tree(v: Array) -> tuple[Array, Array]:
    """Return the tree of circles that bound the polyline's vertices, as (centres (2P, 2),
    radii (2P,)), P the leaves rounded up to a power of two: leaf P + j bounds the vertices
    LEAF·j … LEAF·j + LEAF − 1, node i its children 2i and 2i + 1 (node 0 unused; a radius of −1
    marks an empty node). Each radius is widened by 1e-9 of the centre's scale, more than the
    rounding of a distance computed against it, so that the bound never excludes a vertex."""
    n = v.shape[0]
    leaves = -(-n // LEAF)
    size = 1 << max(leaves - 1, 0).bit_length()
    centres = np.zeros((2 * size, 2))
    radii = np.full(2 * size, -1.0)
    pad = np.concatenate([v, np.repeat(v[-1:], leaves * LEAF - n, axis=0)]).reshape(leaves, LEAF, 2)
    lo, hi = pad.min(axis=1), pad.max(axis=1)
    c = 0.5 * (lo + hi)
    centres[size : size + leaves] = c
    radii[size : size + leaves] = np.sqrt(((pad - c[:, None, :]) ** 2).sum(axis=2)).max(axis=1)
    level = size // 2
    while level >= 1:  # each level's nodes from their children's circles
        i = np.arange(level, 2 * level)
        a, b = 2 * i, 2 * i + 1
        lo = np.minimum(centres[a] - radii[a, None], centres[b] - radii[b, None])
        hi = np.maximum(centres[a] + radii[a, None], centres[b] + radii[b, None])
        c = 0.5 * (lo + hi)
        r = np.maximum(np.hypot(*(c - centres[a]).T) + radii[a], np.hypot(*(c - centres[b]).T) + radii[b])
        alone = radii[b] < 0.0  # an empty right child: the left one's circle
        c[alone], r[alone] = centres[a[alone]], radii[a[alone]]
        r[radii[a] < 0.0] = -1.0
        centres[i], radii[i] = c, r
        level //= 2
    live = radii >= 0.0
    radii[live] += 1e-9 * np.maximum(1.0, np.abs(centres[live]).max(axis=1) + radii[live])
    return centres, radii


@njit(cache=True, error_model="numpy")
def _nearest_vertices(
    v: np.ndarray, centres: np.ndarray, radii: np.ndarray, pts: np.ndarray, idx: np.ndarray
) -> None:
    """For each point, the index of its nearest vertex (the lowest on a tie) into ``idx``: a
    depth-first search of the circles' tree (:func:`_circle_tree`), nearer child first, that
    skips a circle whose nearest possible vertex is farther than the best found."""
    n = v.shape[0]
    size = centres.shape[0] // 2
    stack = np.empty(2 * 64, dtype=np.int64)
    for k in range(pts.shape[0]):
        px, py = pts[k, 0], pts[k, 1]
        best, bi = math.inf, -1
        if k > 0:  # the previous point's vertex bounds the search (the points often follow a path)
            bi = idx[k - 1]
            ex, ey = px - v[bi, 0], py - v[bi, 1]
            best = ex * ex + ey * ey
        stack[0] = 1
        top = 1
        while top > 0:
            top -= 1
            node = stack[top]
            dx, dy = px - centres[node, 0], py - centres[node, 1]
            bound = math.sqrt(dx * dx + dy * dy) - radii[node]
            if radii[node] < 0.0 or (bound > 0.0 and bound * bound > best):
                continue
            if node >= size:
                first = (node - size) * LEAF
                for i in range(first, min(first + LEAF, n)):
                    ex, ey = px - v[i, 0], py - v[i, 1]
                    d = ex * ex + ey * ey
                    if d < best or (d == best and i < bi):
                        best, bi = d, i
                continue
            a, b = 2 * node, 2 * node + 1
            ax, ay = px - centres[a, 0], py - centres[a, 1]
            bx, by = px - centres[b, 0], py - centres[b, 1]
            if ax * ax + ay * ay <= bx * bx + by * by:  # the nearer child on top
                stack[top], stack[top + 1] = b, a
            else:
                stack[top], stack[top + 1] = a, b
            top += 2
        idx[k] = bi


@njit(cache=True, error_model="numpy")
def _closest_on_segments(
    v: np.ndarray, s: np.ndarray, pts: np.ndarray, idx: np.ndarray, best_s: np.ndarray,
    best_q: np.ndarray, best_d: np.ndarray,
) -> None:  # fmt: skip
    """For each point, the nearest point of the segments before and after its nearest vertex
    ``idx`` (the one before on a tie): its arc length, the point and the distance, in place."""
    n = v.shape[0]
    for k in range(pts.shape[0]):
        px, py = pts[k, 0], pts[k, 1]
        best_d[k] = math.inf
        for off in (-1, 0):
            i0 = min(max(idx[k] + off, 0), n - 2)
            ax, ay = v[i0, 0], v[i0, 1]
            abx, aby = v[i0 + 1, 0] - ax, v[i0 + 1, 1] - ay
            u = ((px - ax) * abx + (py - ay) * aby) / (abx * abx + aby * aby)
            u = min(max(u, 0.0), 1.0)
            qx, qy = ax + u * abx, ay + u * aby
            d = math.sqrt((px - qx) * (px - qx) + (py - qy) * (py - qy))
            if d < best_d[k]:
                best_d[k] = d
                best_q[k, 0], best_q[k, 1] = qx, qy
                best_s[k] = s[i0] + u * (s[i0 + 1] - s[i0])
