"""Wall profiles as drawings: the checks every profile passes, and a point list made a path.

A profile is the generatrix of a surface of revolution about the x axis: points (x, y) in the
arm's xoy plane with y >= 0, from pole (y = 0) to pole. :func:`check_profile` refuses what
cannot be such a wall and orients the rest from the near pole (smaller x) to the far one, so
that the axis side lies on the right of the travel (:mod:`polishbot.robot.kinematics`).

:func:`path_from_points` makes the points a path for the planner: one cubic spline through
them (a :class:`~polishbot.geometry.SplineCurve`), split where its curvature jumps — a knuckle
between a crown and a cylinder, say. A jump is where the curvature's change across a window of
±w (w = two point spacings, at least 2 mm) exceeds both ``jump_min`` (1 /m: a radius change
from ∞ to 1 m) and twice its change over the windows on either side: a smooth change of
curvature (an ellipse's) is spread over both and is not a jump. Candidates closer than 3w keep
the largest; sections shorter than 10 mm are merged into their neighbour. An interpolating
spline smears a jump over about one point spacing, so the cut lands within about one spacing
of the true knuckle (docs/simulation.md shows it on a torispherical head). A curvature that
fades into a straight stretch without a jump (a measured profile) is also cut at the ends of
every straight run (|κ| < 0.2 /m) of at least 50 mm, so that a cylinder gets its own feed.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt
from scipy.spatial import cKDTree

from polishbot.errors import PolishbotError
from polishbot.geometry.curves import Path, SplineCurve

__all__ = ["ProfileError", "check_profile", "path_from_measured", "path_from_points", "self_intersection"]

Array = npt.NDArray[np.float64]

#: Largest |y| at an end that still counts as a pole [m], and the most negative y allowed.
POLE_TOL = 5e-4
#: Longest and shortest plausible profile [m].
MAX_LENGTH = 20.0
MIN_LENGTH = 0.01
#: The farthest a profile's point may lie from the arm's origin [m].
MAX_COORDINATE = 50.0


class ProfileError(PolishbotError, ValueError):
    """A point list that cannot be a wall profile; the message says where and why."""


@dataclass(frozen=True)
class CheckedProfile:
    """Points oriented from the near pole, and what was done to them (notes for the user)."""

    points: Array
    notes: tuple[str, ...] = ()


def self_intersection(points: Any) -> tuple[int, int] | None:
    """Return the indices (i, j) of two non-adjacent segments of the polyline that cross, or None.

    Candidate pairs come from a k-d tree of the segments' midpoints (within the longest
    segment's length), then an exact orientation test on each pair.
    """
    p = np.asarray(points, dtype=np.float64)
    a, b = p[:-1], p[1:]
    n = len(a)
    if n < 3:
        return None
    mid = 0.5 * (a + b)
    reach = float(np.linalg.norm(b - a, axis=1).max())
    pairs = cKDTree(mid).query_pairs(reach * 1.0001, output_type="ndarray")
    if len(pairs) == 0:
        return None
    i, j = pairs[:, 0], pairs[:, 1]
    keep = np.abs(i - j) > 1
    i, j = i[keep], j[keep]

    def orient(p0: Array, p1: Array, q: Array) -> Array:
        return (p1[:, 0] - p0[:, 0]) * (q[:, 1] - p0[:, 1]) - (p1[:, 1] - p0[:, 1]) * (q[:, 0] - p0[:, 0])

    o1, o2 = orient(a[i], b[i], a[j]), orient(a[i], b[i], b[j])
    o3, o4 = orient(a[j], b[j], a[i]), orient(a[j], b[j], b[i])
    cross = (o1 * o2 < 0) & (o3 * o4 < 0)
    if not cross.any():
        return None
    k = int(np.flatnonzero(cross)[0])
    lo, hi = sorted((int(i[k]), int(j[k])))
    return lo, hi


def check_scale(points: Any, hint: str = "") -> None:
    """Refuse, with :class:`ProfileError`, finite points of an implausible scale for a workpiece
    in the arm's cell: a coordinate beyond ``MAX_COORDINATE`` [m], or a polyline longer than
    ``MAX_LENGTH`` or shorter than ``MIN_LENGTH`` [m]. ``hint`` is added to a message of too
    large a scale (e.g. that millimetres under a metre header give a wall 1000 times too long)."""
    p = np.asarray(points, dtype=np.float64)
    far = np.abs(p).max(axis=1) > MAX_COORDINATE
    hint = f": {hint}" if hint else ""
    if far.any():
        k = int(np.flatnonzero(far)[0])
        raise ProfileError(
            f"point {k + 1} = {p[k].tolist()} m lies beyond {MAX_COORDINATE:g} m of the arm{hint}"
        )
    length = float(np.linalg.norm(np.diff(p, axis=0), axis=1).sum())
    if length > MAX_LENGTH:
        raise ProfileError(f"the profile is {length:.4g} m long (at most {MAX_LENGTH:g} m){hint}")
    if length < MIN_LENGTH:
        raise ProfileError(f"the profile is {length:.3g} m long (at least {MIN_LENGTH:g} m)")


def check_profile(points: Any, pole_tol: float = POLE_TOL) -> CheckedProfile:
    """Return the profile oriented from its near pole, or raise :class:`ProfileError`.

    Refused: fewer than 4 points or non-finite ones; y < −``pole_tol`` anywhere; an end more than
    ``pole_tol`` [m] off the axis (not pole to pole); both poles at one x; a profile that turns
    back on itself or crosses itself; one longer than 20 m (with a hint that millimetres under a
    metre header give that) or shorter than 1 cm. A profile listed from the far pole is
    reversed, and a note says so. Point numbers in messages count from 1.
    """
    p = np.asarray(points, dtype=np.float64)
    if p.ndim != 2 or p.shape[1] != 2 or len(p) < 4:
        raise ProfileError(f"needs at least 4 points (x, y), got shape {p.shape}")
    if not np.isfinite(p).all():
        k = int(np.flatnonzero(~np.isfinite(p).all(axis=1))[0])
        raise ProfileError(f"point {k + 1} is not finite: {p[k].tolist()}")
    seg = np.linalg.norm(np.diff(p, axis=0), axis=1)
    if (seg <= 0).any():
        k = int(np.flatnonzero(seg <= 0)[0])
        raise ProfileError(f"point {k + 2} repeats point {k + 1}")
    check_scale(p)
    if (p[:, 1] < -pole_tol).any():
        k = int(np.flatnonzero(p[:, 1] < -pole_tol)[0])
        raise ProfileError(f"point {k + 1} has y = {p[k, 1]:.6g} m < 0: a profile lies at y >= 0")
    for end, k in (("first", 0), ("last", len(p) - 1)):
        if abs(p[k, 1]) > pole_tol:
            raise ProfileError(
                f"the {end} point has y = {p[k, 1]:.6g} m: a profile runs from pole to pole "
                f"(both ends on the axis, |y| <= {pole_tol:g} m)"
            )
    notes: list[str] = []
    if p[-1, 0] < p[0, 0]:
        p = p[::-1].copy()
        notes.append("the profile was listed from the far pole; it is taken in reverse")
    elif p[-1, 0] == p[0, 0]:
        raise ProfileError("both poles lie at the same x: the profile encloses no length of axis")
    p[0, 1] = max(p[0, 1], 0.0)
    p[-1, 1] = max(p[-1, 1], 0.0)
    d = np.diff(p, axis=0)
    u = d / np.linalg.norm(d, axis=1)[:, None]
    turn = np.einsum("ij,ij->i", u[:-1], u[1:])
    if (turn < math.cos(math.radians(120.0))).any():
        k = int(np.flatnonzero(turn < math.cos(math.radians(120.0)))[0])
        raise ProfileError(f"the profile turns back on itself at point {k + 2}")
    hit = self_intersection(p)
    if hit is not None:
        raise ProfileError(
            f"the profile crosses itself: segment {hit[0] + 1}-{hit[0] + 2} and segment "
            f"{hit[1] + 1}-{hit[1] + 2}"
        )
    return CheckedProfile(p, tuple(notes))


def _curvature_jumps(curve: SplineCurve, spacing: float, jump_min: float) -> list[float]:
    ds = min(5e-4, 0.25 * spacing)
    s = np.linspace(0.0, curve.length, max(int(curve.length / ds), 8))
    k = curve.curvature(s)
    w = max(2.0 * spacing, 2e-3)
    kp, km = np.interp(s + w, s, k), np.interp(s - w, s, k)
    kpp, kmm = np.interp(s + 2 * w, s, k), np.interp(s - 2 * w, s, k)
    jump = np.abs(kp - km)
    side = np.abs(kpp - kp) + np.abs(km - kmm)
    inside = (s > w) & (s < curve.length - w)
    cand = np.flatnonzero((jump > jump_min) & (jump > 2.0 * side) & inside)
    cuts: list[tuple[float, float]] = []  # (s, jump), merged within 3w keeping the largest
    for i in cand:
        if cuts and s[i] - cuts[-1][0] < 3.0 * w:
            if jump[i] > cuts[-1][1]:
                cuts[-1] = (float(s[i]), float(jump[i]))
            continue
        cuts.append((float(s[i]), float(jump[i])))
    out = [c for c, _ in cuts]
    # Where the curvature fades smoothly into a straight stretch (a measured profile has no
    # jumps), cut at the ends of every straight run of at least 50 mm: |κ| below 0.2 /m.
    straight = np.abs(k) < 0.2
    edges = np.flatnonzero(np.diff(straight.astype(np.int8)))
    bounds_run = np.concatenate([[0], edges + 1, [len(s)]])
    for a, b in itertools.pairwise(bounds_run):
        if straight[a] and s[b - 1] - s[a] >= 0.05:
            for c in (float(s[a]), float(s[b - 1])):
                if w < c < curve.length - w and all(abs(c - x) >= 3.0 * w for x in out):
                    out.append(c)
    out.sort()
    # No section shorter than 10 mm (merge a short one into its neighbour).
    bounds = [0.0, *out, curve.length]
    keep = [
        b for i, b in enumerate(bounds[1:-1], 1) if b - bounds[i - 1] >= 0.01 and bounds[i + 1] - b >= 0.01
    ]
    return keep


def path_from_points(
    points: Any, smoothing: float = 0.0, jump_min: float = 1.0, square_poles: bool = False
) -> Path:
    """Return the path through a checked profile's points [m]: one cubic spline, split into
    sections where its curvature jumps by more than ``jump_min`` [1/m] (see the module).

    With ``square_poles`` the spline runs through the points continued past each pole by their
    mirror image across the axis (50 mm of them), then is cut back to the poles: a smooth body of
    revolution meets its axis square, and the spline's ends then do too (for a measured profile,
    whose points near the poles are the least certain).
    """
    p = np.asarray(points, dtype=np.float64)
    spacing = float(np.median(np.linalg.norm(np.diff(p, axis=0), axis=1)))
    if square_poles:
        s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(p, axis=0), axis=1))])
        head = p[1 : max(int(np.searchsorted(s, 0.05)), 2)][::-1] * np.array([1.0, -1.0])
        tail = p[min(int(np.searchsorted(s, s[-1] - 0.05)), len(p) - 2) : -1][::-1] * np.array([1.0, -1.0])
        whole = SplineCurve.through_points(np.vstack([head, p, tail]), smoothing)
        dense = whole.point(np.linspace(0.0, whole.length, max(int(whole.length / 2e-4), 16)))
        u = np.linspace(0.0, whole.length, len(dense))
        s0 = float(u[np.argmin(np.hypot(*(dense - p[0]).T))])
        s1 = float(u[np.argmin(np.hypot(*(dense - p[-1]).T))])
        curve = whole.split([s0, s1])[1]
    else:
        curve = SplineCurve.through_points(p, smoothing)
    cuts = _curvature_jumps(curve, spacing, jump_min)
    sections = curve.split(cuts) if cuts else [curve]
    return Path(tuple(sections), position_tol=1e-9, tangent_tol=1e-6)


def path_from_measured(points: Any, sigma: Any) -> Path:
    """Return the path of a measured profile (points (n, 2) [m] and their σ (n,) [m] along the
    normal): a smoothing spline at the profile's median σ through every fourth point, square to
    the axis at the poles (:func:`path_from_points`). The tool's angle follows the drawing's
    tangent, which the measurement's own wiggles within its σ would otherwise shake by degrees.
    The scan-first job plans on this, and so does a ``measured_profile.csv`` read back."""
    p = np.asarray(points, dtype=np.float64)
    step = 4 if len(p) >= 64 else 1
    pts = p[::step] if (len(p) - 1) % step == 0 else np.vstack([p[::step], p[-1:]])
    keep = np.concatenate([[True], np.linalg.norm(np.diff(pts, axis=0), axis=1) > 1e-9])
    return path_from_points(pts[keep], smoothing=float(np.median(np.asarray(sigma))), square_poles=True)
