"""A wall profile fitted from all the echoes of a scan: the measured drawing of an unknown part.

The only prior is that the workpiece is a surface of revolution about the x axis: its meridian in
the arm's xoy plane is a curve y >= 0 from pole to pole, and the wall seen below the axis is its
mirror image. The fit has two stages.

1. **Coarse**: each echo taken along its beam's axis (face + range·axis), mirrored to y >= 0,
   in polar coordinates about a centre on the axis (the echoes' median x; a vessel is
   star-shaped about it); the median radius per 2° of polar angle, outliers (multipath spikes,
   always too long) dropped, gaps bridged, smoothed: a polyline from pole to pole.
2. **Fine**, twice (the first on a 2 mm polyline with half the iterations): the wall as that
   polyline moved along its normal by δ(u), a cubic B-spline
   in its arc length u (knots every ``knot_spacing``), fitted by robust Gauss-Newton to the
   ranges themselves, each predicted by the beam model — the distance to the nearest wall point
   inside the reading's cone (a perpendicular foot, or where a cone edge meets the wall) — as
   the online estimator does locally (:mod:`polishbot.sensing.estimator`). The Jacobian of a
   range in δ at its echo is (n_c·n_w)/(d·n_w)·B(u): the wall point moves along the coarse normal
   n_c, the range along the beam's direction d, n_w the wall's normal there. Huber weights and a
   hard gate reject spikes; a small penalty on the second differences of δ bridges stretches no
   beam saw, and a weaker one on δ itself keeps the coarse curve where hardly any did (near a
   pole). The fitted wall is the next stage's polyline.

The uncertainty of each profile point along the normal is √(B(u)ᵀ C B(u)), C = σ² (JᵀWJ + λD)⁻¹
the coefficients' covariance, σ the residuals' robust scale. Plain numpy; a scan of 25 s at
40 Hz (3000 readings) fits in about a second.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
from scipy.interpolate import BSpline

from polishbot.errors import PolishbotError

__all__ = ["MeasuredProfile", "ProfileFitError", "complete_poles", "fit_profile", "poor_caps"]

Array = npt.NDArray[np.float64]


class ProfileFitError(PolishbotError, ValueError):
    """The echoes do not make a wall profile (too few, or a stretch no beam saw)."""


@dataclass(frozen=True)
class MeasuredProfile:
    """The fitted meridian: points (n, 2) [m] from the near pole to the far one, the 1-σ
    uncertainty of each along the wall's normal [m], the residuals' robust σ [m], and the
    readings used and rejected."""

    points: Array
    sigma: Array
    residual_sigma: float
    used: int
    rejected: int


def _to_poles(points: Array, sigma: Array) -> tuple[Array, Array]:
    """Return the profile cut where it first and last rises above the axis, each end closed by
    one point on the axis where the curve crosses it (a fit may dip below y = 0 near a pole)."""
    above = np.flatnonzero(points[:, 1] > 0.0)
    if above.size < 2:
        raise ProfileFitError("the fitted profile does not rise above the axis")
    i0, i1 = int(above[0]), int(above[-1])

    def crossing(a: int, b: int) -> Array:
        pa, pb = points[a], points[b]
        f = pa[1] / (pa[1] - pb[1]) if pa[1] != pb[1] else 0.0
        return np.array([pa[0] + f * (pb[0] - pa[0]), 0.0])

    start = crossing(i0, i0 - 1) if i0 > 0 else np.array([points[0, 0], 0.0])
    end = crossing(i1, i1 + 1) if i1 < len(points) - 1 else np.array([points[-1, 0], 0.0])
    # Inside, only the points above the axis (a dip to it is a wiggle of the fit, not the wall).
    keep = np.arange(i0, i1 + 1)[points[i0 : i1 + 1, 1] > 0.0]
    pts = np.vstack([start, points[keep], end])
    sig = np.concatenate([[sigma[max(i0 - 1, 0)]], sigma[keep], [sigma[min(i1 + 1, len(sigma) - 1)]]])
    return pts, sig


def _coarse(echo: Array, bin_deg: float, min_per_bin: int) -> Array:
    """Return the coarse profile (polyline, pole to pole) from echo points (mirrored)."""
    p = np.column_stack([echo[:, 0], np.abs(echo[:, 1])])
    cx = float(np.median(p[:, 0]))
    theta = np.arctan2(p[:, 1], p[:, 0] - cx)  # 0 at the far pole, π at the near one
    rad = np.hypot(p[:, 0] - cx, p[:, 1])
    edges = np.radians(np.arange(0.0, 180.0 + bin_deg, bin_deg))
    centres = 0.5 * (edges[1:] + edges[:-1])
    med = np.full(len(centres), np.nan)
    idx = np.clip(np.digitize(theta, edges) - 1, 0, len(centres) - 1)
    for b in range(len(centres)):
        r = rad[idx == b]
        if len(r) >= min_per_bin:
            # Spikes are always too long: the lower part of the distribution is the wall.
            m = np.median(r)
            keep = r[r < m + 0.01]
            med[b] = float(np.median(keep)) if len(keep) else m
    ok = np.isfinite(med)
    if ok.sum() < 0.5 * len(med):
        raise ProfileFitError(
            f"the echoes cover {100 * ok.mean():.0f} % of the directions around the part's axis "
            "(at least 50 % are needed): no wall seen where one is expected"
        )
    # The gaps at the poles and between bins: interpolated in the polar angle.
    med = np.interp(centres, centres[ok], med[ok])
    # Smooth (a running median then a mean over ±2 bins) and close at the poles.
    from scipy.ndimage import median_filter, uniform_filter1d

    med = uniform_filter1d(median_filter(med, size=5, mode="nearest"), size=5, mode="nearest")
    th = np.concatenate([[0.0], centres, [math.pi]])
    rr = np.concatenate([[med[0]], med, [med[-1]]])
    pts = np.column_stack([cx + rr * np.cos(th), rr * np.sin(th)])[::-1]  # near pole first
    pts[0, 1] = pts[-1, 1] = 0.0
    return pts


def _resample(points: Array, spacing: float) -> tuple[Array, Array, Array]:
    """Return the polyline resampled every ``spacing`` [m] along its length: points, unit
    normals (into the free side, right of the travel) and arc lengths."""
    seg = np.linalg.norm(np.diff(points, axis=0), axis=1)
    keep = np.concatenate([[True], seg > 1e-12])
    points = points[keep]
    s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(points, axis=0), axis=1))])
    n = max(int(s[-1] / spacing) + 1, 8)
    u = np.linspace(0.0, s[-1], n)
    pts = np.column_stack([np.interp(u, s, points[:, 0]), np.interp(u, s, points[:, 1])])
    t = np.gradient(pts, u, axis=0)
    t /= np.linalg.norm(t, axis=1, keepdims=True)
    return pts, np.column_stack([t[:, 1], -t[:, 0]]), u


def _basis(u: Array, length: float, spacing: float) -> tuple[BSpline, int]:
    n_int = max(round(length / spacing), 4)
    inner = np.linspace(0.0, length, n_int + 1)
    knots = np.concatenate([[0.0] * 3, inner, [length] * 3])
    n_coef = len(knots) - 4
    return BSpline(knots, np.eye(n_coef), 3, extrapolate=False), n_coef


def _predict(
    faces: Array, axes: Array, ranges: Array, half_angle: float, wall: Array, chunk: int = 128
) -> tuple[Array, npt.NDArray[np.int64], Array, npt.NDArray[np.bool_]]:
    """Return per reading (range, index of the echo's wall vertex, direction d face→echo, whether
    the echo is on the mirrored half) by the beam model over the dense wall (and its mirror);
    NaN range where the beam misses.

    Readings are taken in chunks of nearby faces (sorted along x), each against the wall within
    its reach only. The nearest vertex inside the cone is refined between its neighbours: by the
    parabola through the three distances where both neighbours lie in the cone (a perpendicular
    foot), else at the cone's edge, where the inside margin changes sign (an edge hit)."""
    both = np.vstack([wall, wall * np.array([1.0, -1.0])])
    n_w = len(wall)
    cos_a = math.cos(half_angle)
    rng = np.full(len(faces), np.nan)
    vert = np.zeros(len(faces), dtype=np.int64)
    order = np.argsort(faces[:, 0])
    reach = float(np.max(ranges)) + 0.02
    for i in range(0, len(order), chunk):
        sel = order[i : i + chunk]
        f, a = faces[sel], axes[sel]
        lo, hi = f.min(axis=0) - reach, f.max(axis=0) + reach
        near = np.flatnonzero(
            (both[:, 0] >= lo[0]) & (both[:, 0] <= hi[0]) & (both[:, 1] >= lo[1]) & (both[:, 1] <= hi[1])
        )
        if near.size < 3:
            continue
        near = np.arange(max(near.min() - 1, 0), min(near.max() + 2, len(both)))
        w = both[near][None, :, :] - f[:, None, :]
        dist = np.hypot(w[..., 0], w[..., 1])
        margin = np.einsum("ijk,ik->ij", w, a) - cos_a * dist
        d_in = np.where(margin >= 0.0, dist, np.inf)
        jl = np.argmin(d_in, axis=1)
        rows = np.arange(len(f))
        best = d_in[rows, jl]
        # Sub-vertex refinement between the neighbours (of the same half of the wall).
        jm, jp = np.maximum(jl - 1, 0), np.minimum(jl + 1, len(near) - 1)
        dm, d0, dp = dist[rows, jm], dist[rows, jl], dist[rows, jp]
        mm, mp = margin[rows, jm], margin[rows, jp]
        curv = dm - 2.0 * d0 + dp
        foot = (mm >= 0) & (mp >= 0) & (curv > 0) & (jm < jl) & (jp > jl)
        x = np.where(foot, 0.5 * (dm - dp) / np.where(curv > 0, curv, 1.0), 0.0)
        refined = np.where(foot, d0 - 0.25 * (dm - dp) * x, best)
        # An edge hit: the cone's edge between the vertex and the neighbour outside it.
        m0 = margin[rows, jl]
        for mo, do in ((mm, dm), (mp, dp)):
            edge = ~foot & (mo < 0) & np.isfinite(best)
            frac = np.where(edge, m0 / np.maximum(m0 - mo, 1e-300), 0.0)
            cand = d0 + frac * (do - d0)
            refined = np.where(edge & (cand < refined), cand, refined)
        rng[sel] = np.where(np.isfinite(best), refined, np.nan)
        vert[sel] = near[jl]
    mirrored = vert >= n_w
    base = np.where(mirrored, vert - n_w, vert)
    echo = both[vert]
    d = echo - faces
    d /= np.maximum(np.linalg.norm(d, axis=1, keepdims=True), 1e-12)
    return rng, base, d, mirrored


def fit_profile(
    faces: Array,
    axes: Array,
    ranges: Array,
    half_angle: float,
    noise_std: float = 1e-3,
    knot_spacing: float = 0.02,
    spacing: float = 1e-3,
    smoothness: float = 1e-2,
    iterations: int = 6,
) -> MeasuredProfile:
    """Return the profile fitted to the readings (faces (n, 2) [m], unit axes (n, 2), ranges (n,)
    [m], the beams' half-angle [rad]); see the module. ``noise_std`` [m] floors the residuals'
    scale; ``smoothness`` weighs the second differences of δ against the ranges. Raises
    :class:`ProfileFitError` if the echoes cannot make a profile."""
    f = np.asarray(faces, dtype=np.float64)
    a = np.asarray(axes, dtype=np.float64)
    r = np.asarray(ranges, dtype=np.float64)
    if len(r) < 50:
        raise ProfileFitError(f"the scan has {len(r)} echoes (at least 50 are needed): no wall seen")
    curve = _coarse(f + r[:, None] * a, 2.0, 3)
    sigma = noise_std
    used = rejected = 0
    cov = np.zeros((1, 1))
    basis: BSpline | None = None
    wall = curve
    for stage in range(2):
        pts, nrm, u = _resample(wall, spacing if stage else 2.0 * spacing)
        basis, n_coef = _basis(u, float(u[-1]), knot_spacing)
        b_dense = np.nan_to_num(basis(u))  # (n_vertices, n_coef)
        coef = np.zeros(n_coef)
        second = np.diff(np.eye(n_coef), 2, axis=0)
        penalty = smoothness * (second.T @ second)
        for _ in range(iterations if stage else max(iterations // 2, 1)):
            moved = pts + (b_dense @ coef)[:, None] * nrm
            t = np.gradient(moved, u, axis=0)
            t /= np.linalg.norm(t, axis=1, keepdims=True)
            n_w = np.column_stack([t[:, 1], -t[:, 0]])
            pred, vert, d, mir = _predict(f, a, r, half_angle, moved)
            sign = np.where(mir, -1.0, 1.0)
            nc = nrm[vert] * np.column_stack([np.ones(len(vert)), sign])
            nw = n_w[vert] * np.column_stack([np.ones(len(vert)), sign])
            dn = np.einsum("ij,ij->i", d, nw)
            ok = np.isfinite(pred) & (np.abs(dn) > 0.2)
            res = np.where(ok, r - pred, 0.0)
            core = ok & (np.abs(res) < 0.02)
            if core.sum() < 30:
                raise ProfileFitError(
                    f"only {int(core.sum())} echoes agree with any wall within 20 mm: no profile can be "
                    "fitted"
                )
            sigma = max(noise_std, 1.4826 * float(np.median(np.abs(res[core]))))
            k = 1.5 * sigma
            ar = np.abs(res)
            w = np.where(
                ok & (ar <= max(5.0 * sigma, 3e-3)), np.where(ar <= k, 1.0, k / np.maximum(ar, 1e-300)), 0.0
            )
            g = np.einsum("ij,ij->i", nc, nw) / np.where(ok, dn, 1.0)
            jac = g[:, None] * b_dense[vert]
            jw = jac * w[:, None]
            data = jw.T @ jac
            # The penalty scaled to the data's own weight per coefficient: negligible where the
            # beams saw the wall, decisive where they did not.
            lam = smoothness * float(np.mean(np.diag(data)))
            # And a weak pull toward the coarse curve (δ = 0), which cannot fold (its radius is one
            # value per polar angle): it decides only where hardly any beam saw the wall.
            ridge = 1e-3 * float(np.mean(np.diag(data)))
            normal = data + lam * penalty / smoothness + ridge * np.eye(n_coef)
            rhs = jw.T @ res - (lam / smoothness) * (penalty @ coef) - ridge * coef
            step = np.linalg.solve(normal + 1e-12 * np.eye(n_coef), rhs)
            coef += step
            used, rejected = int((w > 0).sum()), int((ok & (w == 0)).sum())
            if float(np.max(np.abs(step))) < 1e-6:
                break
        cov = sigma**2 * np.linalg.inv(normal + 1e-12 * np.eye(n_coef))
        wall = pts + (b_dense @ coef)[:, None] * nrm
        if stage == 0:
            wall, _ = _to_poles(wall, np.zeros(len(wall)))
    assert basis is not None
    b = np.nan_to_num(basis(np.clip(u, 0.0, float(basis.t[-1]))))
    sig = np.sqrt(np.maximum(np.einsum("ij,jk,ik->i", b, cov, b), 0.0))
    pts, sig = _to_poles(wall, sig)
    return MeasuredProfile(pts, sig, sigma, used, rejected)


#: The least arc length of each pole cap measured by touch [m]: near a pole the beams meet the
#: wall at grazing angles and the mirrored echoes make the fit ambiguous, whatever its σ says.
MIN_CAP = 0.015


def poor_caps(profile: MeasuredProfile, sigma_trust: float) -> tuple[int, int]:
    """Return the indices of the first and last profile points whose σ is within
    ``sigma_trust`` [m] and that lie at least ``MIN_CAP`` of arc from the poles: the caps before
    and after them are measured by touch."""
    p = profile.points
    s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(p, axis=0), axis=1))])
    inner = (s >= MIN_CAP) & (s <= s[-1] - MIN_CAP)
    good = np.flatnonzero((profile.sigma <= sigma_trust) & inner)
    if good.size < 2:
        raise ProfileFitError(f"no stretch of the profile is known within {sigma_trust * 1e3:.3g} mm")
    return int(good[0]), int(good[-1])


def complete_poles(
    profile: MeasuredProfile,
    near: Array,
    far: Array,
    sigma_trust: float,
    touch_sigma: float,
) -> MeasuredProfile:
    """Return the profile with its poorly seen pole caps (before the first and after the last
    point within ``sigma_trust`` [m], :func:`poor_caps`) replaced by the points the tool measured
    there by touch: ``near`` and ``far`` ((k, 2) [m], pole first, each starting with the pole on
    the axis), joined to the fitted wall by a cubic spline square to the axis at the pole and
    tangent to the wall at the first well-seen point. The caps' σ is the touch's."""
    from scipy.interpolate import make_interp_spline

    p, sig = profile.points, profile.sigma
    i0, i1 = poor_caps(profile, sigma_trust)

    def cap(touched: Array, point: Array, tangent: Array) -> Array:
        knots = np.vstack([touched, point])
        seg = np.linalg.norm(np.diff(knots, axis=0), axis=1)
        keep = np.concatenate([[True], seg > 1e-6])
        knots = knots[keep]
        u = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(knots, axis=0), axis=1))])
        if len(knots) < 2:
            return np.asarray(knots, dtype=np.float64)
        spline = make_interp_spline(u, knots, k=3, bc_type=([(1, np.array([0.0, 1.0]))], [(1, tangent)]))
        return np.asarray(spline(np.linspace(0.0, u[-1], max(int(u[-1] / 1e-3), 4))), dtype=np.float64)

    def unit(v: Array) -> Array:
        return v / max(float(np.hypot(*v)), 1e-12)

    head = cap(np.asarray(near, dtype=np.float64), p[i0], unit(p[min(i0 + 1, len(p) - 1)] - p[i0]))
    tail_pts = np.asarray(far, dtype=np.float64) * np.array([-1.0, 1.0])  # mirrored: the same cap code
    tail = cap(
        tail_pts, p[i1] * np.array([-1.0, 1.0]), unit((p[max(i1 - 1, 0)] - p[i1]) * np.array([-1.0, 1.0]))
    )
    tail = (tail * np.array([-1.0, 1.0]))[::-1]
    out = np.vstack([head[:-1], p[i0 : i1 + 1], tail[1:]])
    sigs = np.concatenate(
        [np.full(len(head) - 1, touch_sigma), sig[i0 : i1 + 1], np.full(len(tail) - 1, touch_sigma)]
    )
    out, sigs = _to_poles(out, sigs)
    return MeasuredProfile(out, sigs, profile.residual_sigma, profile.used, profile.rejected)
