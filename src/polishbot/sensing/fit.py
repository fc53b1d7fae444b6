"""The wall estimator's fit, one source: the beam model's ranges and Jacobian, the robust
Gauss-Newton, the order's choice and its lowering, the covariance, the echoes, the focus and the
frame; and the fit's answers (the ray's hit, the wall's point and γ there, their σ).

A fit is the wall v = c0 + c1 u + c2 u² + c3 u³ in a frame at a focus turned by an angle (u along
the wall, v across, the sensors on the frame's right, at −v), fitted to the ranges of the
readings whose echoes lie near the focus: the range each sensor *would* read from that wall —
the distance to the wall's nearest point inside its beam: the foot of a perpendicular if it lies
in the cone, else the nearer hit of the cone's edges — against the range it did read. Tricube
weights of the echo's distance to the focus, Huber weights of the residuals and a hard gate
against multipath spikes; the order as high as the echoes allow (a cubic where they reach
``cubic_reach``·h to both sides of the focus, a parabola where they spread over 20 mm), then
lowered while its top term is not significant.

These kernels are run by the estimator (:mod:`polishbot.sensing.estimator`) compiled, or in the
interpreter; the compiled loop runs them through it. Their oracles are other methods: the beam
model against a dense brute force, its Jacobian against central differences, the whole fit
against SciPy's least squares on the same beam model (``tests/sensing``).
"""

from __future__ import annotations

import math

import numpy as np

from polishbot._jitmath import remainder
from polishbot.kernels import kernel
from polishbot.layout import Field, layout

__all__ = [
    "CFG", "FIT", "answer_at", "coefficients_in", "fit_ranges", "focus", "foot_step",
    "gamma_at_point", "predict",
    "principal_angle", "quadratic_roots", "ray_hit", "refit_window", "world_point",
]  # fmt: skip

#: The estimator's settings, as its kernels take them (:class:`~polishbot.sensing.EstimatorConfig`).
CFG = layout(
    "estimator settings",
    Field("noise_std", "m", "the assumed range noise σ"),
    Field("window_time", "s", "how long readings are kept"),
    Field("max_points", "", "the most readings kept", "i8"),
    Field("min_points", "", "readings needed near the query for a fit", "i8"),
    Field("refit_every", "", "refit after this many new readings", "i8"),
    Field("stale_after", "s", "time without echoes before 'stale'"),
    Field("gamma_growth", "rad/s", "growth of σ_γ when stale"),
    Field("distance_growth", "m/s", "growth of σ_d when stale"),
    Field("bandwidth", "m", "the local fit's radius h around the query"),
    Field("iterations", "", "Gauss-Newton iterations of a warm-started fit", "i8"),
    Field("max_sigma_gamma", "rad", "the largest σ_γ of a valid estimate"),
    Field("max_extrapolation", "m", "the largest distance of a valid query beyond the echoes"),
    Field("top", "", "the highest order of the wall's polynomial", "i8"),
    Field("half_angle", "rad", "the beams' half-angle α"),
    Field("cold_extra", "", "Gauss-Newton iterations added to a cold start", "i8"),
    Field("restart_after", "", "failed refits in a row after which the fit restarts", "i8"),
    Field("huber", "", "the Huber threshold in units of σ"),
    Field("gate", "m", "the largest residual accepted once fitted"),
    Field("curvature_significance", "", "keep c2 only if |c2| > this × σ(c2)"),
    Field("cubic_significance", "", "keep c3 only if |c3| > this × σ(c3)"),
    Field("cubic_reach", "", "fit c3 only where the echoes reach this × h to both sides"),
)
#: A fit: its frame, σ, the readings weighed, the span of its echoes, coefficients, covariance.
FIT = layout(
    "wall fit",
    Field("ox", "m", "the frame's origin, x"),
    Field("oy", "m", "the frame's origin, y"),
    Field("angle", "rad", "the frame's angle (u along it)"),
    Field("sigma", "m", "the residuals' robust σ"),
    Field("n", "", "the readings weighed", "i8"),
    Field("u_lo", "m", "the lowest u of the echoes weighed"),
    Field("u_hi", "m", "the highest"),
    Field("coef", "m, 1, 1/m, 1/m²", "c0, c1, c2, c3", length=4),
    Field("cov", "", "the coefficients' covariance (4 × 4, by rows)", length=16),
)

_INF = math.inf


@kernel
def smallest_positive_root(a: float, b: float, c: float) -> float:
    """:func:`polishbot.sensing.estimator._smallest_positive_root` for one entry."""
    q = -0.5 * (b + math.copysign(np.sqrt(b * b - 4.0 * a * c), b))
    r1 = q / a
    r2 = c / q
    if not (r1 > 1e-9 and r1 < 1e3):
        r1 = _INF
    if not r2 > 1e-9:
        r2 = _INF
    return r1 if r1 < r2 else r2


@kernel
def foot_step(c0: float, c1: float, c2: float, c3: float, fu: float, fv: float, u: float) -> float:
    """Return Newton's step toward the foot of the perpendicular from the face (fu, fv) on the
    wall v(u) = c0 + c1 u + c2 u² + c3 u³, from u: g/g' with g = (u − fu) + (v − fv)·v' (half
    the squared distance's derivative) and g' = 1 + v'² + (v − fv)·v''; a slope |g'| under 1e-9
    (either sign) is taken as 1e-9."""
    dv = c0 + u * (c1 + u * (c2 + u * c3)) - fv
    sl = c1 + u * (2.0 * c2 + 3.0 * c3 * u)
    dg = 1.0 + sl * sl + dv * (2.0 * c2 + 6.0 * c3 * u)
    return ((u - fu) + dv * sl) / (dg if abs(dg) > 1e-9 else 1e-9)


@kernel
def predict(
    c0: float, c1: float, c2: float, c3: float, fu: np.ndarray, fv: np.ndarray, au: np.ndarray,
    av: np.ndarray, half_angle: float, rng: np.ndarray, best_u: np.ndarray, jac: np.ndarray,
) -> None:  # fmt: skip
    """Fill ``rng``, ``best_u`` and ``jac`` (n, 4) with each beam's predicted range, the u of its
    echo and the Jacobian of the range in the coefficients, for faces (fu, fv) and beam axes
    (au, av) in the fit's frame.

    The echo is the wall point nearest to the face inside the beam: the foot of a perpendicular
    if it lies in the cone, else the nearer hit of the cone's two edge rays; NaN where the beam
    misses the wall. The foot: on a line in closed form, else by Newton from the foot on the
    tangent at u = fu (:func:`foot_step`), until no foot moves by more than 1e-13 m. The edge
    rays: fv + t ev = v(fu + t eu), a cubic in t whose coefficients are v's Taylor terms at fu,
    its smallest positive root (the quadratic's, then Newton on the cubic). Each reading's
    Jacobian row is [1, u, u², u³] times a factor: the foot's (v − fv)/h, or 1/(e_v − v'(u) e_u)
    for an edge hit."""
    n = fu.shape[0]
    cos_a = math.cos(half_angle)
    curved = c2 != 0.0 or c3 != 0.0
    u = np.empty(n)
    if not curved:
        for i in range(n):
            u[i] = (fu[i] + c1 * (fv[i] - c0)) / (1.0 + c1 * c1)
    else:
        for i in range(n):
            u[i] = fu[i]
        for _ in range(6):
            biggest = 0.0
            for i in range(n):
                step = foot_step(c0, c1, c2, c3, fu[i], fv[i], u[i])
                u[i] = u[i] - step
                if abs(step) > biggest:  # NaN feet are left behind, as np.fmax does
                    biggest = abs(step)
            if not biggest > 1e-13:
                break
    s = math.sin(half_angle)
    for i in range(n):
        ui = u[i]
        wu = ui - fu[i]
        wv = c0 + ui * (c1 + ui * (c2 + ui * c3)) - fv[i]
        h_foot = np.hypot(wu, wv)  # numpy's: libm's in both runs (CPython's math.hypot is its own)
        best = _INF
        bu = math.nan
        mult = 0.0
        div = 1.0
        if (wu * au[i] + wv * av[i]) >= cos_a * h_foot:
            best = h_foot
            bu = ui
            mult = wv / (1e-12 if h_foot < 1e-12 else h_foot)
        f_u = fu[i]
        qc = c0 + f_u * (c1 + f_u * (c2 + f_u * c3)) - fv[i]
        d1 = c1 + f_u * (2.0 * c2 + 3.0 * c3 * f_u)
        d2 = c2 + 3.0 * c3 * f_u
        for sgn in (1.0, -1.0):
            eu = cos_a * au[i] - sgn * s * av[i]
            ev = sgn * s * au[i] + cos_a * av[i]
            qb = d1 * eu - ev
            if curved:
                t = smallest_positive_root(d2 * eu * eu, qb, qc)
            else:
                t = -qc / qb
                if not t > 1e-9:
                    t = _INF
            if c3 != 0.0:
                qa, q3 = d2 * eu * eu, c3 * eu * eu * eu
                for _ in range(3):
                    t = t - (qc + t * (qb + t * (qa + t * q3))) / (qb + t * (2.0 * qa + 3.0 * q3 * t))
                if not t > 1e-9:  # also NaN: no root found
                    t = _INF
            if t < best:
                uh = f_u + t * eu
                best = t
                bu = uh
                den = ev - (c1 + uh * (2.0 * c2 + 3.0 * c3 * uh)) * eu
                mult = 1.0
                div = den if abs(den) > 1e-9 else 1e-9
        rng[i] = best if math.isfinite(best) else math.nan
        best_u[i] = bu
        uj = bu if math.isfinite(bu) else 0.0
        j0 = mult / div
        j1 = uj * j0
        j2 = uj * j1
        j3 = uj * j2
        # a wall far out of reach: no gradient there
        jac[i, 0] = j0 if math.isfinite(j0) else 0.0
        jac[i, 1] = j1 if math.isfinite(j1) else 0.0
        jac[i, 2] = j2 if math.isfinite(j2) else 0.0
        jac[i, 3] = j3 if math.isfinite(j3) else 0.0


@kernel
def _solve(a: np.ndarray, b: np.ndarray, k: int) -> np.ndarray:
    """Return x with a[:k, :k] x = b[:k], by Gaussian elimination with partial pivoting."""
    m = a[:k, :k].copy()
    x = b[:k].copy()
    for col in range(k):
        p = col
        for r in range(col + 1, k):
            if abs(m[r, col]) > abs(m[p, col]):
                p = r
        if p != col:
            for c in range(k):
                m[col, c], m[p, c] = m[p, c], m[col, c]
            x[col], x[p] = x[p], x[col]
        for r in range(col + 1, k):
            f = m[r, col] / m[col, col]
            for c in range(col, k):
                m[r, c] -= f * m[col, c]
            x[r] -= f * x[col]
    for r in range(k - 1, -1, -1):
        acc = x[r]
        for c in range(r + 1, k):
            acc -= m[r, c] * x[c]
        x[r] = acc / m[r, r]
    return x


@kernel
def _inverse(a: np.ndarray, k: int, scale: float) -> np.ndarray:
    """Return scale · a[:k, :k]⁻¹, column by column."""
    out = np.empty((k, k))
    e = np.zeros(k)
    for c in range(k):
        e[:] = 0.0
        e[c] = 1.0
        col = _solve(a, e, k)
        for r in range(k):
            out[r, c] = scale * col[r]
    return out


@kernel
def _leading(a: np.ndarray, k: int, ridge: float) -> np.ndarray:
    """Return a[:k, :k] + ridge · I, a copy."""
    out = np.empty((k, k))
    for r in range(k):
        for c in range(k):
            out[r, c] = a[r, c] + (ridge if r == c else 0.0)
    return out


@kernel
def _normal(jac: np.ndarray, w: np.ndarray, k: int, ridge: float) -> np.ndarray:
    """Return (J[:, :k] · w)ᵀ J[:, :k] + ridge · I."""
    out = np.zeros((k, k))
    for i in range(jac.shape[0]):
        wi = w[i]
        if wi == 0.0:
            continue
        for r in range(k):
            jr = jac[i, r] * wi
            for c in range(k):
                out[r, c] += jr * jac[i, c]
    for r in range(k):
        out[r, r] += ridge
    return out


@kernel
def coefficients_in(
    ox: float, oy: float, angle: float, coef: np.ndarray, px: float, py: float, other: float, reach: float
) -> np.ndarray:
    """Return the wall (ox, oy, angle, coef) in the frame (px, py, other): the cubic through four
    of its points near the other origin, at u0 + (−1/2, −1/6, 1/6, 1/2)·reach (exact when the
    frames differ by a shift and a small turn and the wall is at most a parabola)."""
    ca, sa = math.cos(angle), math.sin(angle)
    cb, sb = math.cos(other), math.sin(other)
    u0 = ca * (px - ox) + sa * (py - oy)
    c0, c1, c2, c3 = coef[0], coef[1], coef[2], coef[3]
    us = np.empty(4)
    d = np.empty(4)
    fracs = (-0.5, -1.0 / 6.0, 1.0 / 6.0, 0.5)
    for i in range(4):
        u = u0 + fracs[i] * reach
        v = c0 + u * (c1 + u * (c2 + u * c3))
        wx, wy = ox + ca * u - sa * v - px, oy + sa * u + ca * v - py
        us[i] = cb * wx + sb * wy
        d[i] = -sb * wx + cb * wy
    for level in range(1, 4):  # Newton's divided differences, in place
        for i in range(3, level - 1, -1):
            gap = us[i] - us[i - level]
            if gap == 0.0:
                return np.zeros(4)
            d[i] = (d[i] - d[i - 1]) / gap
    poly = np.zeros(4)
    poly[0] = d[3]
    size = 1
    for i in (2, 1, 0):  # Horner on the Newton form: poly ← poly·(u − us[i]) + d[i]
        shifted = np.zeros(4)
        for j in range(size):
            shifted[j + 1] = poly[j]
        for j in range(size):
            shifted[j] -= us[i] * poly[j]
        shifted[0] += d[i]
        poly = shifted
        size += 1
    return poly


@kernel
def _within(points: np.ndarray, fx: float, fy: float, radius: float) -> np.ndarray:
    """Return the indices of the points closer than ``radius`` to (fx, fy), in order."""
    n = points.shape[0]
    idx = np.empty(n, dtype=np.int64)
    m = 0
    for i in range(n):
        if np.hypot(points[i, 0] - fx, points[i, 1] - fy) < radius:
            idx[m] = i
            m += 1
    return idx[:m]


@kernel
def _take(a: np.ndarray, idx: np.ndarray) -> np.ndarray:
    """Return a[idx] of a 1-D array (a loop: numba's fancy indexing costs seconds to compile)."""
    out = np.empty(idx.shape[0])
    for j in range(idx.shape[0]):
        out[j] = a[idx[j]]
    return out


@kernel
def _take_rows(a: np.ndarray, idx: np.ndarray) -> np.ndarray:
    """Return a[idx] of a 2-D array (rows)."""
    out = np.empty((idx.shape[0], a.shape[1]))
    for j in range(idx.shape[0]):
        for c in range(a.shape[1]):
            out[j, c] = a[idx[j], c]
    return out


@kernel
def _median(x: np.ndarray) -> float:
    """Return the median of x (not empty) as numpy's sort-then-middle gives it: a Shell sort of a
    copy (numba's np.sort costs seconds to compile; the order statistics are the same)."""
    n = x.shape[0]
    a = x.copy()
    gap = 1
    while gap < n // 3:
        gap = 3 * gap + 1
    while gap > 0:
        for i in range(gap, n):
            v = a[i]
            j = i
            while j >= gap and a[j - gap] > v:
                a[j] = a[j - gap]
                j -= gap
            a[j] = v
        gap //= 3
    k2 = n // 2
    return float(a[k2]) if n % 2 else 0.5 * float(a[k2 - 1] + a[k2])


@kernel
def fit_ranges(
    faces: np.ndarray, axes: np.ndarray, ranges: np.ndarray, points: np.ndarray, fx: float, fy: float,
    angle: float, cfg: np.ndarray, has_init: bool, init: np.ndarray, iterations: int,
    coef: np.ndarray, cov: np.ndarray, pred_all: np.ndarray, echoes: np.ndarray,
) -> tuple[bool, float, float, int, float, float]:  # fmt: skip
    """Fit the wall to the ranges of the readings whose echoes fall within 1.5h of the focus
    (fx, fy), in the frame turned by ``angle`` (by π more where the sensors would be on its
    left), started from the fit ``init`` (:data:`FIT`) where ``has_init``; into ``coef`` (4),
    ``cov`` (4, 4), ``pred_all`` (n: every reading's predicted range, NaN where its beam misses
    the wall) and ``echoes`` (n, 2: each reading's echo on the fitted wall). Return (fitted, the
    frame's angle, σ, the readings weighed, the echoes' span u_lo, u_hi); nothing is meaningful
    unless fitted. ``iterations`` counts the cold start's extra ones already.
    """
    noise_std, h, huber, gate = cfg[CFG.noise_std], cfg[CFG.bandwidth], cfg[CFG.huber], cfg[CFG.gate]
    z_curv, z_cubic = cfg[CFG.curvature_significance], cfg[CFG.cubic_significance]
    cubic_reach, half_angle = cfg[CFG.cubic_reach], cfg[CFG.half_angle]
    min_points, top = int(cfg[CFG.min_points]), int(cfg[CFG.top])
    n_all = faces.shape[0]
    idx = _within(points, fx, fy, 1.5 * h)
    m = idx.shape[0]
    if m < min_points:
        return False, angle, 0.0, 0, 0.0, 0.0
    # The frame: the faces' and axes' coordinates turned by the angle (u along, v across).
    c, s = math.cos(angle), math.sin(angle)
    all_fu, all_fv = np.empty(n_all), np.empty(n_all)
    all_au, all_av = np.empty(n_all), np.empty(n_all)
    for i in range(n_all):
        dx, dy = faces[i, 0] - fx, faces[i, 1] - fy
        all_fu[i], all_fv[i] = dx * c + dy * s, dx * -s + dy * c
        all_au[i], all_av[i] = axes[i, 0] * c + axes[i, 1] * s, axes[i, 0] * -s + axes[i, 1] * c
    mean_v = 0.0
    for j in range(m):
        mean_v += all_fv[idx[j]]
    if mean_v / m > 0.0:  # the sensors on the right of the tangent (at −v)
        angle += math.pi
        for i in range(n_all):
            all_fu[i], all_fv[i], all_au[i], all_av[i] = -all_fu[i], -all_fv[i], -all_au[i], -all_av[i]
    fu, fv, au, av = _take(all_fu, idx), _take(all_fv, idx), _take(all_au, idx), _take(all_av, idx)
    r_w = _take(ranges, idx)
    start = np.zeros(4)
    if has_init:
        start = coefficients_in(
            init[FIT.ox], init[FIT.oy], init[FIT.angle], init[FIT.coef : FIT.coef + 4], fx, fy, angle, h
        )  # fmt: skip
    for r in range(4):
        coef[r] = start[r] if r <= top else 0.0
    sigma = noise_std
    w = np.ones(m)
    order = 1
    pred, u, jac = np.empty(m), np.empty(m), np.empty((m, 4))
    p_u, res = np.empty(m), np.empty(m)
    for _ in range(iterations):
        predict(coef[0], coef[1], coef[2], coef[3], fu, fv, au, av, half_angle, pred, u, jac)
        n_ok = 0
        for i in range(m):
            if math.isfinite(pred[i]):
                n_ok += 1
        if n_ok < min_points:
            return False, angle, 0.0, 0, 0.0, 0.0
        core = np.empty(m)
        n_core = 0
        kern = np.empty(m)
        for i in range(m):
            ok = math.isfinite(pred[i])
            p_u[i] = u[i] if ok else 0.0
            kd = abs(p_u[i]) / h
            tri = 1.0 - kd * kd * kd  # products, not **, which the interpreter takes to libm's pow
            kern[i] = tri * tri * tri if ok and kd < 1.0 else 0.0
            res[i] = r_w[i] - pred[i] if ok else 0.0
            if kern[i] > 0.3:
                core[n_core] = abs(res[i])
                n_core += 1
        if n_core >= 3:
            sigma = max(noise_std, _median(core[:n_core]) * 1.4826)
        k_h = huber * sigma
        cut = max(gate, 5.0 * sigma)
        n_w = 0
        lo, hi = _INF, -_INF
        for i in range(m):
            ar = abs(res[i])
            wi = kern[i] * (1.0 if ar <= k_h else k_h / max(ar, 1e-300))
            if ar > cut:
                wi = 0.0
            w[i] = wi
            if wi != 0.0:
                n_w += 1
            if wi > 0.0:
                lo = min(lo, p_u[i])
                hi = max(hi, p_u[i])
        if n_w < min_points:
            return False, angle, 0.0, 0, 0.0, 0.0
        # A cubic only where the echoes reach cubic_reach·h to both sides; a parabola where
        # they spread over 20 mm.
        if top >= 3 and n_w >= 12 and min(-lo, hi) > cubic_reach * h:
            order = 3
        elif top >= 2 and n_w >= 8 and hi - lo > 0.02:
            order = 2
        else:
            order = 1
        for r in range(order + 1, 4):
            coef[r] = 0.0
        k = order + 1
        a_n = _normal(jac, w, k, 1e-12)
        b_n = np.zeros(k)
        for i in range(m):
            if w[i] != 0.0:
                for r in range(k):
                    b_n[r] += jac[i, r] * w[i] * res[i]
        step = _solve(a_n, b_n, k)
        for r in range(k):
            coef[r] += step[r]
        if abs(step[0]) < 1e-7 and abs(step[1]) < 1e-6 and (order < 2 or abs(step[2]) < 1e-4):
            break
    # One evaluation at the final coefficients over every reading: the covariance (from the
    # weighed ones) and the echoes placed from this wall.
    u_all, jac_all = np.empty(n_all), np.empty((n_all, 4))
    predict(
        coef[0], coef[1], coef[2], coef[3], all_fu, all_fv, all_au, all_av,
        half_angle, pred_all, u_all, jac_all,
    )  # fmt: skip
    pred, jac = _take(pred_all, idx), _take_rows(jac_all, idx)
    w_ok = np.empty(m)
    n_w = 0
    lo, hi = _INF, -_INF
    for i in range(m):
        w_ok[i] = w[i] if math.isfinite(pred[i]) else 0.0
        if w[i] != 0.0:
            n_w += 1
        if w[i] > 0.0:
            lo = min(lo, p_u[i])
            hi = max(hi, p_u[i])
    normal = _normal(jac, w_ok, jac.shape[1], 0.0)  # all 4 columns (not a literal: one compilation)
    kept = order
    sub = _leading(normal, kept + 1, 1e-12)
    cov_sub = _inverse(sub, kept + 1, sigma * sigma)
    while kept >= 2:
        z = z_curv if kept == 2 else z_cubic
        if abs(coef[kept]) >= z * math.sqrt(max(cov_sub[kept, kept], 0.0)):
            break
        kept -= 1
        sub = _leading(normal, kept + 1, 1e-12)
        cov_sub = _inverse(sub, kept + 1, sigma * sigma)
    if kept < order:
        # Remove the dropped terms (their effect on the ranges is jac[:, dropped]·c[dropped]);
        # then one Gauss-Newton step of the lower model.
        b_n = np.zeros(kept + 1)
        for i in range(m):
            r_i = r_w[i] - pred[i] if math.isfinite(pred[i]) else 0.0
            for q in range(kept + 1, order + 1):
                r_i += jac[i, q] * coef[q]
            for r in range(kept + 1):
                b_n[r] += jac[i, r] * w_ok[i] * r_i
        step = _solve(sub, b_n, kept + 1)
        for r in range(4):
            coef[r] = coef[r] + step[r] if r <= kept else 0.0
        predict(
            coef[0], coef[1], coef[2], coef[3], all_fu, all_fv, all_au, all_av,
            half_angle, pred_all, u_all, jac_all,
        )  # fmt: skip
    for r in range(4):
        for c_ in range(4):
            cov[r, c_] = cov_sub[r, c_] if r <= kept and c_ <= kept else 0.0
    c, s = math.cos(angle), math.sin(angle)
    for i in range(n_all):
        ui = u_all[i]
        vi = coef[0] + ui * (coef[1] + ui * (coef[2] + ui * coef[3]))
        echoes[i, 0] = fx + (ui * c + vi * -s)
        echoes[i, 1] = fy + (ui * s + vi * c)
    return True, angle, sigma, n_w, lo, hi


@kernel
def refit_window(
    faces: np.ndarray, axes: np.ndarray, ranges: np.ndarray, points: np.ndarray, flagged: np.ndarray,
    fx: float, fy: float, angle: float, cfg: np.ndarray, has_init: bool, init: np.ndarray,
    iterations: int, coef: np.ndarray, cov: np.ndarray,
) -> tuple[bool, float, float, int, float, float, int]:  # fmt: skip
    """Fit the readings of the window whose echoes lie within 2h of the focus (:func:`fit_ranges`),
    move their echo points onto the fitted wall and flag, among those within h, the ones whose
    residual exceeds the gate. Return :func:`fit_ranges`'s tuple and the count of readings newly
    flagged."""
    h = cfg[CFG.bandwidth]
    idx = _within(points, fx, fy, 2.0 * h)
    m = idx.shape[0]
    pred, echoes = np.empty(m), np.empty((m, 2))
    fitted, angle, sigma, n_w, u_lo, u_hi = fit_ranges(
        _take_rows(faces, idx), _take_rows(axes, idx), _take(ranges, idx), _take_rows(points, idx), fx, fy,
        angle, cfg, has_init, init, iterations, coef, cov, pred, echoes,
    )  # fmt: skip
    if not fitted:
        return fitted, angle, sigma, n_w, u_lo, u_hi, 0
    gate = max(cfg[CFG.gate], 5.0 * sigma)
    outliers = 0
    for j in range(m):
        if not math.isfinite(pred[j]):
            continue
        i = idx[j]
        points[i, 0], points[i, 1] = echoes[j, 0], echoes[j, 1]
        near = np.hypot(points[i, 0] - fx, points[i, 1] - fy) < h
        if near and abs(ranges[i] - pred[j]) > gate and not flagged[i]:
            flagged[i] = True
            outliers += 1
    return fitted, angle, sigma, n_w, u_lo, u_hi, outliers


@kernel
def focus(
    points: np.ndarray, flagged: np.ndarray, ox: float, oy: float, dx: float, dy: float, k: int
) -> tuple[bool, float, float]:
    """Return (ahead, x, y): the wall points' own guess of where the ray (ox, oy) + t·(dx, dy)
    meets the wall, the mean of the ``k`` points nearest the ray ahead of its origin (unflagged
    ones, if any); (False, 0, 0) if no point lies ahead."""
    n = points.shape[0]
    unflagged = 0
    for i in range(n):
        if not flagged[i]:
            unflagged += 1
    m = unflagged if unflagged > 0 else n
    if m == 0:
        return False, 0.0, 0.0
    px, py = np.empty(m), np.empty(m)
    j = 0
    for i in range(n):
        if unflagged == 0 or not flagged[i]:
            px[j], py[j] = points[i, 0], points[i, 1]
            j += 1
    score = np.empty(m)
    ahead = False
    for j in range(m):
        wx, wy = px[j] - ox, py[j] - oy
        if wx * dx + wy * dy > 0.0:
            score[j] = abs(wx * dy - wy * dx)
            ahead = True
        else:
            score[j] = _INF
    if not ahead:
        return False, 0.0, 0.0
    # The k smallest scores in a stable order (np.argsort(kind="stable")[:k]): insertion into a
    # sorted list of at most k, a later equal score placed after the earlier.
    kk = min(k, m)
    best = np.empty(kk, dtype=np.int64)
    size = 0
    for j in range(m):
        v = score[j]
        if size == kk and not v < score[best[size - 1]]:
            continue
        pos = size if size < kk else kk - 1
        while pos > 0 and score[best[pos - 1]] > v:
            best[pos] = best[pos - 1]
            pos -= 1
        best[pos] = j
        if size < kk:
            size += 1
    sx = sy = 0.0
    for t in range(size):
        sx += px[best[t]]
        sy += py[best[t]]
    return True, sx / size, sy / size


@kernel
def principal_angle(points: np.ndarray, fx: float, fy: float, reach: float, min_points: int) -> float:
    """Return the angle [rad] of the principal axis of the points (n, 2) nearer than ``reach`` to
    (fx, fy), in (−π/2, π/2] (the fit's frame orients it after): the major axis of their
    scatter, 0.5·atan2(2·s_xy, s_xx − s_yy); NaN if fewer than ``min_points``, or than two (a
    single point has no direction). The estimator's and the compiled loop's one source."""
    n = 0
    sx = sy = 0.0
    for i in range(points.shape[0]):
        dx, dy = points[i, 0] - fx, points[i, 1] - fy
        if math.sqrt(dx * dx + dy * dy) < reach:
            n += 1
            sx += points[i, 0]
            sy += points[i, 1]
    if n < min_points or n < 2:
        return math.nan
    mx, my = sx / n, sy / n
    sxx = syy = sxy = 0.0
    for i in range(points.shape[0]):
        dx, dy = points[i, 0] - fx, points[i, 1] - fy
        if math.sqrt(dx * dx + dy * dy) < reach:
            ex, ey = points[i, 0] - mx, points[i, 1] - my
            sxx += ex * ex
            syy += ey * ey
            sxy += ex * ey
    return 0.5 * math.atan2(2.0 * sxy, sxx - syy)


@kernel
def quadratic_roots(a: float, b: float, c: float) -> tuple[int, float, float]:
    """Return (how many, the roots) of a t² + b t + c = 0, the stable pair (q/a, c/q); the line's
    root where a is negligible; NaN past the count."""
    if abs(a) < 1e-12 * max(abs(b), 1e-300):
        if b == 0.0:
            return 0, math.nan, math.nan
        return 1, -c / b, math.nan
    disc = b * b - 4.0 * a * c
    if disc < 0.0:
        return 0, math.nan, math.nan
    sq = math.sqrt(disc)
    q = -0.5 * (b + math.copysign(sq, b))
    if q != 0.0:
        return 2, q / a, c / q
    return 1, 0.0, math.nan  # q = 0: b = 0 and c = 0, the double root 0


@kernel
def _cubic_root_near(r: float, qa: float, qb: float, qc: float, q3: float) -> float:
    """Return the cubic's root near the quadratic's root r, by Newton (at most 4 steps)."""
    for _ in range(4):
        slope = qb + r * (2.0 * qa + 3.0 * q3 * r)
        if slope == 0.0:
            break
        step = (qc + r * (qb + r * (qa + r * q3))) / slope
        r -= step
        if abs(step) < 1e-13:
            break
    return r


@kernel
def ray_hit(
    x0: float, y0: float, ca: float, sa: float, c0: float, c1: float, c2: float, c3: float,
    ox: float, oy: float, dx: float, dy: float,
) -> tuple[float, float]:  # fmt: skip
    """Return (u of the first hit on the wall v = c0 + c1 u + c2 u² + c3 u³, in the frame at
    (x0, y0) turned by (cos, sin) = (ca, sa), of the ray (ox, oy) + t·(dx, dy), and its t; NaN if
    none)."""
    wx, wy = ox - x0, oy - y0
    ou, ov = ca * wx + sa * wy, -sa * wx + ca * wy
    du = ca * dx + sa * dy
    dv = -sa * dx + ca * dy
    # v(ou + t du) − (ov + t dv), by its Taylor terms at ou.
    qc = c0 + ou * (c1 + ou * (c2 + ou * c3)) - ov
    qb = (c1 + ou * (2.0 * c2 + 3.0 * c3 * ou)) * du - dv
    qa = (c2 + 3.0 * c3 * ou) * du * du
    q3 = c3 * du * du * du
    n, r0, r1 = quadratic_roots(qa, qb, qc)
    if q3 != 0.0:  # the cubic's roots near the quadratic's
        if n > 0:
            r0 = _cubic_root_near(r0, qa, qb, qc, q3)
        if n > 1:
            r1 = _cubic_root_near(r1, qa, qb, qc, q3)
    best = math.nan
    if n > 0 and r0 > 0.0 and math.isfinite(r0):
        best = r0
    if n > 1 and r1 > 0.0 and math.isfinite(r1) and not r1 >= best:
        best = r1
    if math.isnan(best):
        return ou, math.nan
    return ou + best * du, best


@kernel
def world_point(
    x0: float, y0: float, ca: float, sa: float, c0: float, c1: float, c2: float, c3: float, u: float
) -> tuple[float, float]:
    """Return the wall's point at u of the fit's frame, in the world [m]."""
    v = c0 + u * (c1 + u * (c2 + u * c3))
    return x0 + ca * u - sa * v, y0 + sa * u + ca * v


@kernel
def gamma_at_point(
    x0: float, y0: float, angle: float, c1: float, c2: float, c3: float, x: float, y: float, reach: float
) -> float:
    """Return the fit's γ at the u of (x, y), u clipped to ±reach."""
    c, s = math.cos(angle), math.sin(angle)
    u = (x - x0) * c + (y - y0) * s
    u = min(max(u, -reach), reach)
    return angle + math.atan(c1 + u * (2.0 * c2 + 3.0 * c3 * u))


@kernel
def answer_at(
    angle: float, c1: float, c2: float, c3: float, c00: float, c01: float, c02: float, c03: float,
    c11: float, c12: float, c13: float, c22: float, c23: float, c33: float, u: float,
) -> tuple[float, float, float, float]:  # fmt: skip
    """Return the fit's γ at u, 1 + slope², and the σ of γ and of the wall's height there, from
    the coefficients' covariance (its upper triangle)."""
    slope = c1 + u * (2.0 * c2 + 3.0 * c3 * u)
    gamma = remainder(angle + math.atan(slope), 2.0 * math.pi)
    k = 1.0 + slope * slope
    # γ's gradient in the coefficients: (0, 1, 2u, 3u²)/k; the height's: (1, u, u², u³).
    g1, g2, g3 = 1.0 / k, 2.0 * u / k, 3.0 * u * u / k
    var_g = (
        g1 * g1 * c11 + g2 * g2 * c22 + g3 * g3 * c33 + 2.0 * (g1 * g2 * c12 + g1 * g3 * c13 + g2 * g3 * c23)
    )
    u2 = u * u
    u3 = u2 * u
    var_d = (
        c00 + u2 * c11 + u2 * u2 * c22 + u3 * u3 * c33
        + 2.0 * (u * c01 + u2 * c02 + u3 * (c03 + c12) + u2 * u2 * c13 + u2 * u3 * c23)
    )  # fmt: skip
    return gamma, k, math.sqrt(max(var_g, 0.0)), math.sqrt(max(var_d, 0.0))
