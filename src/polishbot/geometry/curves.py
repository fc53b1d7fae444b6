"""Plane curves parameterized by arc length: lines, circular and elliptical arcs, and paths.

Every section maps an arc length s ∈ [0, length] [m] to a point (x, y) [m], a unit tangent
(the direction of travel), and a signed curvature κ [1/m] (positive when the path turns left,
i.e. counter-clockwise). All methods take a float or an array of s and return arrays.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np
import numpy.typing as npt
from scipy.special import ellipeinc

from polishbot.errors import ParameterError, PolishbotError

__all__ = [
    "JOINT_POSITION_TOL",
    "JOINT_TANGENT_TOL",
    "CircularArc",
    "EllipticalArc",
    "Line",
    "Path",
    "PathJoinError",
    "Section",
    "SplineCurve",
]

Array = npt.NDArray[np.float64]

#: Largest gap between one section's end and the next one's start [m].
JOINT_POSITION_TOL = 1e-9
#: Largest change of the tangent's direction at a joint [rad].
JOINT_TANGENT_TOL = 1e-6


class PathJoinError(PolishbotError, ValueError):
    """Sections that do not join: a gap or a kink at a joint, beyond the stated tolerances."""


class Section(Protocol):
    """What every section provides (arc-length parameterization, SI)."""

    @property
    def length(self) -> float: ...

    def point(self, s: Any) -> Array: ...

    def tangent(self, s: Any) -> Array: ...

    def curvature(self, s: Any) -> Array: ...


def _s_array(s: Any, length: float) -> Array:
    arr = np.asarray(s, dtype=np.float64)
    if not np.isfinite(arr).all():
        raise ParameterError("s", s, "must be finite")
    return np.clip(arr, 0.0, length)


def _point2(name: str, value: Any) -> tuple[float, float]:
    try:
        x, y = (float(v) for v in value)
    except (TypeError, ValueError):
        raise ParameterError(name, value, "must be a point (x, y) in metres") from None
    if not (math.isfinite(x) and math.isfinite(y)):
        raise ParameterError(name, value, "must be finite")
    return x, y


def _positive(name: str, value: Any) -> float:
    x = float(value)
    if not (math.isfinite(x) and x > 0.0):
        raise ParameterError(name, value, "must be finite and > 0")
    return x


@dataclass(frozen=True)
class Line:
    """A straight section from ``start`` to ``end`` [m]."""

    start: tuple[float, float]
    end: tuple[float, float]

    def __post_init__(self) -> None:
        object.__setattr__(self, "start", _point2("start", self.start))
        object.__setattr__(self, "end", _point2("end", self.end))
        if self.length <= 0.0:
            raise ParameterError("end", self.end, "must differ from start")

    @property
    def length(self) -> float:
        """Return the section's length [m]."""
        return math.dist(self.start, self.end)

    def point(self, s: Any) -> Array:
        """Return (x, y) [m] at arc length s, shape (..., 2)."""
        u = _s_array(s, self.length) / self.length
        p0, p1 = np.array(self.start), np.array(self.end)
        out: Array = p0 + u[..., None] * (p1 - p0)
        return out

    def tangent(self, s: Any) -> Array:
        """Return the unit tangent at s, shape (..., 2)."""
        u = _s_array(s, self.length)
        d = (np.array(self.end) - np.array(self.start)) / self.length
        return np.broadcast_to(d, (*u.shape, 2)).copy()

    def curvature(self, s: Any) -> Array:
        """Return κ = 0 [1/m]."""
        return np.zeros_like(_s_array(s, self.length))


@dataclass(frozen=True)
class CircularArc:
    """A circular arc: ``centre`` [m], ``radius`` [m], start angle and signed sweep [rad].

    A positive sweep turns counter-clockwise (left, κ = +1/radius).
    """

    centre: tuple[float, float]
    radius: float
    start_angle: float
    sweep: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "centre", _point2("centre", self.centre))
        object.__setattr__(self, "radius", _positive("radius", self.radius))
        if not (math.isfinite(self.sweep) and self.sweep != 0.0 and abs(self.sweep) <= 2 * math.pi):
            raise ParameterError("sweep", self.sweep, "must be finite, non-zero and at most 2π in size")

    @property
    def length(self) -> float:
        """Return the arc's length [m]."""
        return self.radius * abs(self.sweep)

    def _angle(self, s: Any) -> Array:
        return self.start_angle + math.copysign(1.0, self.sweep) * _s_array(s, self.length) / self.radius

    def point(self, s: Any) -> Array:
        """Return (x, y) [m] at arc length s, shape (..., 2)."""
        th = self._angle(s)
        return np.stack(
            [self.centre[0] + self.radius * np.cos(th), self.centre[1] + self.radius * np.sin(th)],
            axis=-1,
        )

    def tangent(self, s: Any) -> Array:
        """Return the unit tangent at s, shape (..., 2)."""
        th = self._angle(s)
        sign = math.copysign(1.0, self.sweep)
        return np.stack([-sign * np.sin(th), sign * np.cos(th)], axis=-1)

    def curvature(self, s: Any) -> Array:
        """Return κ = ±1/radius [1/m] (sign of the sweep)."""
        return np.full(np.shape(_s_array(s, self.length)), math.copysign(1.0, self.sweep) / self.radius)


@dataclass(frozen=True)
class EllipticalArc:
    """An arc of the ellipse centre + (ax cos t, by sin t), t from ``t_start`` to ``t_end`` [rad].

    ``ax`` and ``by`` are the semi-axes along x and y [m]. t_end < t_start runs clockwise. The
    arc length s(t) = by·E(t | 1 − ax²/by²) (incomplete elliptic integral of the second kind,
    scipy's ``ellipeinc``) is inverted by Newton's method to machine precision.
    """

    centre: tuple[float, float]
    ax: float
    by: float
    t_start: float
    t_end: float
    _e0: float = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "centre", _point2("centre", self.centre))
        object.__setattr__(self, "ax", _positive("ax", self.ax))
        object.__setattr__(self, "by", _positive("by", self.by))
        for name in ("t_start", "t_end"):
            if not math.isfinite(getattr(self, name)):
                raise ParameterError(name, getattr(self, name), "must be finite")
        if self.t_start == self.t_end or abs(self.t_end - self.t_start) > 2 * math.pi:
            raise ParameterError("t_end", self.t_end, "must differ from t_start by at most 2π")
        object.__setattr__(self, "_e0", self._arc(self.t_start))

    @property
    def _sign(self) -> float:
        return 1.0 if self.t_end > self.t_start else -1.0

    def _arc(self, t: Any) -> Any:
        """Return the signed arc length from t = 0 to t [m]."""
        m = 1.0 - (self.ax / self.by) ** 2
        return self.by * ellipeinc(t, m)

    @property
    def length(self) -> float:
        """Return the arc's length [m]."""
        return float(abs(self._arc(self.t_end) - self._e0))

    def _speed(self, t: Array) -> Array:
        return np.hypot(self.ax * np.sin(t), self.by * np.cos(t))

    def parameter(self, s: Any) -> Array:
        """Return the ellipse parameter t [rad] at arc length s [m] (the last answer is kept:
        a path's points and tangents ask for the same arc lengths in turn)."""
        ss = _s_array(s, self.length)
        last = self.__dict__.get("_last_parameter")
        if last is not None and last[0].shape == ss.shape and np.array_equal(last[0], ss):
            return last[1].copy()  # type: ignore[no-any-return]
        t = self._solve_parameter(ss)
        object.__setattr__(self, "_last_parameter", (ss.copy(), t.copy()))  # one assignment
        return t

    def __getstate__(self) -> dict[str, Any]:
        """Pickle the arc without its last answer and its inverse's table (caches)."""
        return {k: v for k, v in self.__dict__.items() if k not in ("_last_parameter", "_inverse")}

    def _solve_parameter(self, ss: Array) -> Array:
        """Return t at the arc lengths ``ss`` by Newton on the incomplete elliptic integral, from
        the inverse interpolated on 257 nodes (two or three steps to machine precision)."""
        sign = self._sign
        target = self._e0 + sign * ss
        table = self.__dict__.get("_inverse")
        if table is None:
            t_nodes = np.linspace(self.t_start, self.t_end, 257)
            s_nodes = np.maximum.accumulate(sign * (self._arc(t_nodes) - self._e0))
            table = (s_nodes, t_nodes)
            object.__setattr__(self, "_inverse", table)
        t = np.interp(ss, table[0], table[1])
        lo, hi = min(self.t_start, self.t_end), max(self.t_start, self.t_end)
        for _ in range(50):
            err = self._arc(t) - target
            t_new = np.clip(t - err / self._speed(t), lo, hi)
            if np.max(np.abs(t_new - t), initial=0.0) <= 1e-15 * max(1.0, abs(hi)):
                t = t_new
                break
            t = t_new
        return t

    def point(self, s: Any) -> Array:
        """Return (x, y) [m] at arc length s, shape (..., 2)."""
        t = self.parameter(s)
        return np.stack([self.centre[0] + self.ax * np.cos(t), self.centre[1] + self.by * np.sin(t)], axis=-1)

    def tangent(self, s: Any) -> Array:
        """Return the unit tangent at s, shape (..., 2)."""
        t = self.parameter(s)
        d = np.stack([-self.ax * np.sin(t), self.by * np.cos(t)], axis=-1) * self._sign
        return d / np.linalg.norm(d, axis=-1, keepdims=True)  # type: ignore[no-any-return]

    def curvature(self, s: Any) -> Array:
        """Return the signed curvature κ = ±ax·by / (ax² sin²t + by² cos²t)^(3/2) [1/m]."""
        t = self.parameter(s)
        return self._sign * self.ax * self.by / self._speed(t) ** 3


class SplineCurve:
    """A smooth section along a parametric cubic spline (scipy's ``splprep`` form), between
    spline parameters ``u0`` < ``u1``, parameterized by arc length.

    The arc length s(u) is integrated by Gauss-Legendre quadrature on 4096 panels and inverted by
    interpolation then two Newton steps, so that point(s) lies on the spline and s is exact to
    ~1e-12 relative. Tangent and signed curvature come from the spline's derivatives.
    Build one through ordered points with :meth:`through_points`.
    """

    def __init__(self, tck: Any, u0: float = 0.0, u1: float = 1.0, panels: int = 4096) -> None:
        from scipy.interpolate import splev

        if not (math.isfinite(u0) and math.isfinite(u1) and u1 > u0):
            raise ParameterError("u1", u1, "must be finite and above u0")
        self._splev = splev
        self.tck = tck
        self.u0, self.u1 = float(u0), float(u1)
        edges = np.linspace(self.u0, self.u1, panels + 1)
        gx, gw = np.polynomial.legendre.leggauss(5)
        mid, half = 0.5 * (edges[1:] + edges[:-1]), 0.5 * np.diff(edges)
        nodes = mid[:, None] + half[:, None] * gx[None, :]
        speed = self._speed(nodes.ravel()).reshape(nodes.shape)
        cum = np.concatenate([[0.0], np.cumsum((speed * gw[None, :]).sum(axis=1) * half)])
        if not (np.isfinite(cum).all() and cum[-1] > 0.0):
            raise ParameterError("points", "spline", "the curve has no finite, positive length")
        self._u_table, self._s_table = edges, cum

    @classmethod
    def through_points(cls, points: Any, smoothing: float = 0.0) -> SplineCurve:
        """Return the cubic spline through ordered points (n >= 4, (n, 2) [m]), chord-length
        parameterized; ``smoothing`` [m] is the expected RMS scatter (0 interpolates)."""
        from scipy.interpolate import splprep

        pts = np.asarray(points, dtype=np.float64)
        if pts.ndim != 2 or pts.shape[1] != 2 or len(pts) < 4:
            raise ParameterError("points", f"shape {pts.shape}", "must be (n, 2) with n >= 4")
        if not np.isfinite(pts).all():
            raise ParameterError("points", "array", "must be finite")
        chord = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(pts, axis=0), axis=1))])
        if not (np.diff(chord) > 0).all():
            raise ParameterError("points", "array", "must not repeat a point")
        tck, _ = splprep(pts.T, u=chord / chord[-1], s=len(pts) * smoothing**2, k=3)
        return cls(tck, 0.0, 1.0)

    def _speed(self, u: Array) -> Array:
        dx, dy = self._splev(u, self.tck, der=1)
        return np.hypot(dx, dy)  # type: ignore[no-any-return]

    @property
    def length(self) -> float:
        """Return the section's length [m]."""
        return float(self._s_table[-1])

    def split(self, s_cut: Any) -> list[SplineCurve]:
        """Return the pieces of this curve between the arc lengths ``s_cut`` [m] (inner cuts)."""
        u = self.parameter(np.sort(np.asarray(s_cut, dtype=np.float64)))
        bounds = [self.u0, *(float(x) for x in u), self.u1]
        return [SplineCurve(self.tck, a, b) for a, b in itertools.pairwise(bounds)]

    def parameter(self, s: Any) -> Array:
        """Return the spline parameter u at arc length s [m]."""
        ss = _s_array(s, self.length)
        u = np.interp(ss, self._s_table, self._u_table)
        for _ in range(2):  # Newton on s(u) = ss, s(u) from the table's panel plus the local speed
            s_u = np.interp(u, self._u_table, self._s_table)
            u = np.clip(u - (s_u - ss) / np.maximum(self._speed(u), 1e-300), self.u0, self.u1)
        return u

    def point(self, s: Any) -> Array:
        """Return (x, y) [m] at arc length s, shape (..., 2)."""
        u = self.parameter(s)
        x, y = self._splev(u, self.tck)
        return np.stack([np.asarray(x), np.asarray(y)], axis=-1)

    def tangent(self, s: Any) -> Array:
        """Return the unit tangent at s, shape (..., 2)."""
        u = self.parameter(s)
        dx, dy = self._splev(u, self.tck, der=1)
        d = np.stack([np.asarray(dx), np.asarray(dy)], axis=-1)
        return d / np.linalg.norm(d, axis=-1, keepdims=True)  # type: ignore[no-any-return]

    def curvature(self, s: Any) -> Array:
        """Return the signed curvature (x'y'' − y'x'')/|P'|³ [1/m]."""
        u = self.parameter(s)
        dx, dy = self._splev(u, self.tck, der=1)
        ddx, ddy = self._splev(u, self.tck, der=2)
        return (np.asarray(dx) * ddy - np.asarray(dy) * ddx) / np.hypot(dx, dy) ** 3  # type: ignore[no-any-return]


def _angle_between(a: Array, b: Array) -> float:
    return abs(math.atan2(float(a[0] * b[1] - a[1] * b[0]), float(a @ b)))


@dataclass(frozen=True)
class Path:
    """Sections joined end to start, with continuous position and tangent.

    Raises :class:`PathJoinError` if a joint has a gap > ``position_tol`` (default
    ``JOINT_POSITION_TOL``, 1e-9 m) or a change of tangent direction > ``tangent_tol`` (default
    ``JOINT_TANGENT_TOL``, 1e-6 rad); a drawing read from a file is joined with the file's own
    tolerances. The curvature may jump at a joint (line to arc); the feed planner bounds the
    speed there.
    """

    sections: tuple[Section, ...]
    position_tol: float = JOINT_POSITION_TOL
    tangent_tol: float = JOINT_TANGENT_TOL

    def __post_init__(self) -> None:
        secs = tuple(self.sections)
        if not secs:
            raise ParameterError("sections", secs, "must hold at least one section")
        object.__setattr__(self, "sections", secs)
        for i in range(len(secs) - 1):
            a, b = secs[i], secs[i + 1]
            gap = float(np.linalg.norm(a.point(a.length) - b.point(0.0)))
            if gap > self.position_tol:
                raise PathJoinError(
                    f"sections {i} and {i + 1} do not join: gap {gap:.3g} m > {self.position_tol:g} m"
                )
            kink = _angle_between(a.tangent(a.length), b.tangent(0.0))
            if kink > self.tangent_tol:
                raise PathJoinError(
                    f"sections {i} and {i + 1} meet at a kink of {kink:.3g} rad > {self.tangent_tol:g} rad"
                )

    @property
    def lengths(self) -> Array:
        """Return each section's length [m], shape (n,)."""
        return np.array([sec.length for sec in self.sections])

    @property
    def length(self) -> float:
        """Return the total length [m]."""
        return float(self.lengths.sum())

    @property
    def joint_s(self) -> Array:
        """Return the arc length of each section's start and of the end, shape (n + 1,) [m]."""
        return np.concatenate([[0.0], np.cumsum(self.lengths)])

    def locate(self, s: Any) -> tuple[npt.NDArray[np.intp], Array]:
        """Return (section index, arc length within it) for path arc lengths s [m]."""
        ss = np.clip(np.asarray(s, dtype=np.float64), 0.0, self.length)
        idx = np.clip(np.searchsorted(self.joint_s, ss, side="right") - 1, 0, len(self.sections) - 1)
        return idx, ss - self.joint_s[idx]

    def _each(self, s: Any, method: str, width: int) -> Array:
        idx, local = self.locate(s)
        out = np.empty((*np.shape(local), width)) if width else np.empty(np.shape(local))
        for k, sec in enumerate(self.sections):
            mask = idx == k
            if np.any(mask):
                out[mask] = getattr(sec, method)(local[mask])
        return out

    def point(self, s: Any) -> Array:
        """Return (x, y) [m] at path arc length s, shape (..., 2)."""
        return self._each(s, "point", 2)

    def tangent(self, s: Any) -> Array:
        """Return the unit tangent at s, shape (..., 2)."""
        return self._each(s, "tangent", 2)

    def curvature(self, s: Any) -> Array:
        """Return the signed curvature at s [1/m]; at a joint, the next section's."""
        return self._each(s, "curvature", 0)
