"""The wall estimator's refit compiled with numba: :meth:`polishbot.sensing.estimator._LocalFit.
fit_ranges` (the beam model's ranges and Jacobian, the robust Gauss-Newton, the order's choice
and its lowering, the covariance, the echoes) step for step in machine code, on plain loops.

The numpy method stays the reference. ``tests/sensing/test_fit_kernel.py`` holds this kernel
against it on seeded scans of flat, curved and cubic walls, with and without a previous fit.
They agree to round-off, not bit for bit: numpy's matrix products and solves go through BLAS and
LAPACK, whose order of summation is their own. The kernel is cached as
:mod:`polishbot.sim._plant_kernel` is.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

__all__ = ["fit_ranges_kernel"]

_INF = math.inf


@njit(cache=True, error_model="numpy")
def _smallest_positive_root(a: float, b: float, c: float) -> float:
    """:func:`polishbot.sensing.estimator._smallest_positive_root` for one entry."""
    q = -0.5 * (b + math.copysign(np.sqrt(b * b - 4.0 * a * c), b))
    r1 = q / a
    r2 = c / q
    if not (r1 > 1e-9 and r1 < 1e3):
        r1 = _INF
    if not r2 > 1e-9:
        r2 = _INF
    return r1 if r1 < r2 else r2


@njit(cache=True, error_model="numpy")
def _predict(
    c0: float, c1: float, c2: float, c3: float, fu: np.ndarray, fv: np.ndarray, au: np.ndarray,
    av: np.ndarray, half_angle: float, rng: np.ndarray, best_u: np.ndarray, jac: np.ndarray,
) -> None:  # fmt: skip
    """``_LocalFit._predict_local`` into ``rng``, ``best_u`` and ``jac`` (n, 4), the Jacobian
    always (a flag would compile this twice: numba specializes on a literal True and False)."""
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
                ui = u[i]
                dv = c0 + ui * (c1 + ui * (c2 + ui * c3)) - fv[i]
                sl = c1 + ui * (2.0 * c2 + 3.0 * c3 * ui)
                dg = 1.0 + sl * sl + dv * (2.0 * c2 + 6.0 * c3 * ui)
                step = ((ui - fu[i]) + dv * sl) / (dg if abs(dg) > 1e-9 else 1e-9)
                u[i] = ui - step
                if abs(step) > biggest:  # NaN feet are left behind, as np.fmax does
                    biggest = abs(step)
            if not biggest > 1e-13:
                break
    s = math.sin(half_angle)
    for i in range(n):
        ui = u[i]
        wu = ui - fu[i]
        wv = c0 + ui * (c1 + ui * (c2 + ui * c3)) - fv[i]
        h_foot = math.hypot(wu, wv)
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
                t = _smallest_positive_root(d2 * eu * eu, qb, qc)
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


@njit(cache=True, error_model="numpy")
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


@njit(cache=True, error_model="numpy")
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


@njit(cache=True, error_model="numpy")
def _leading(a: np.ndarray, k: int, ridge: float) -> np.ndarray:
    """Return a[:k, :k] + ridge · I, a copy."""
    out = np.empty((k, k))
    for r in range(k):
        for c in range(k):
            out[r, c] = a[r, c] + (ridge if r == c else 0.0)
    return out


@njit(cache=True, error_model="numpy")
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


@njit(cache=True, error_model="numpy")
def _coefficients_in(
    ox: float, oy: float, angle: float, coef: np.ndarray, px: float, py: float, other: float, reach: float
) -> np.ndarray:
    """``_LocalFit.coefficients_in``: the wall (ox, oy, angle, coef) in the frame (px, py, other)."""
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


@njit(cache=True, error_model="numpy")
def _within(points: np.ndarray, fx: float, fy: float, radius: float) -> np.ndarray:
    """Return the indices of the points closer than ``radius`` to (fx, fy), in order."""
    n = points.shape[0]
    idx = np.empty(n, dtype=np.int64)
    m = 0
    for i in range(n):
        if math.hypot(points[i, 0] - fx, points[i, 1] - fy) < radius:
            idx[m] = i
            m += 1
    return idx[:m]


@njit(cache=True, error_model="numpy")
def _take(a: np.ndarray, idx: np.ndarray) -> np.ndarray:
    """Return a[idx] of a 1-D array (a loop: numba's fancy indexing costs seconds to compile)."""
    out = np.empty(idx.shape[0])
    for j in range(idx.shape[0]):
        out[j] = a[idx[j]]
    return out


@njit(cache=True, error_model="numpy")
def _take_rows(a: np.ndarray, idx: np.ndarray) -> np.ndarray:
    """Return a[idx] of a 2-D array (rows)."""
    out = np.empty((idx.shape[0], a.shape[1]))
    for j in range(idx.shape[0]):
        for c in range(a.shape[1]):
            out[j, c] = a[idx[j], c]
    return out


@njit(cache=True, error_model="numpy")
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


@njit(cache=True, error_model="numpy")
def fit_ranges_kernel(
    faces: np.ndarray, axes: np.ndarray, ranges: np.ndarray, points: np.ndarray, fx: float, fy: float,
    angle: float, half_angle: float, has_init: bool, init_frame: np.ndarray, init_coef: np.ndarray,
    settings: np.ndarray, min_points: int, iterations: int, top: int,
    coef: np.ndarray, cov: np.ndarray, pred_all: np.ndarray, echoes: np.ndarray,
) -> tuple[bool, float, float, int, float, float]:  # fmt: skip
    """Fit the wall as ``_LocalFit.fit_ranges`` does, into ``coef`` (4), ``cov`` (4, 4),
    ``pred_all`` (n) and ``echoes`` (n, 2). Return (fitted, the frame's angle, σ, the readings
    weighed, the echoes' span u_lo, u_hi); nothing is meaningful unless fitted.

    ``init_frame`` is the previous fit's (x, y, angle); ``settings`` are (noise_std, bandwidth,
    huber, gate, curvature_significance, cubic_significance, cubic_reach); ``iterations`` counts
    the cold start's extra ones already; ``top`` is the highest order allowed.
    """
    noise_std, h, huber, gate = settings[0], settings[1], settings[2], settings[3]
    z_curv, z_cubic, cubic_reach = settings[4], settings[5], settings[6]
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
        start = _coefficients_in(init_frame[0], init_frame[1], init_frame[2], init_coef, fx, fy, angle, h)
    for r in range(4):
        coef[r] = start[r] if r <= top else 0.0
    sigma = noise_std
    w = np.ones(m)
    order = 1
    pred, u, jac = np.empty(m), np.empty(m), np.empty((m, 4))
    p_u, res = np.empty(m), np.empty(m)
    for _ in range(iterations):
        _predict(coef[0], coef[1], coef[2], coef[3], fu, fv, au, av, half_angle, pred, u, jac)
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
            kern[i] = (1.0 - kd**3) ** 3 if ok and kd < 1.0 else 0.0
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
    _predict(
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
        _predict(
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


@njit(cache=True, error_model="numpy")
def refit_window_kernel(
    faces: np.ndarray, axes: np.ndarray, ranges: np.ndarray, points: np.ndarray, flagged: np.ndarray,
    fx: float, fy: float, angle: float, half_angle: float, has_init: bool, init_frame: np.ndarray,
    init_coef: np.ndarray, settings: np.ndarray, min_points: int, iterations: int, top: int,
    coef: np.ndarray, cov: np.ndarray,
) -> tuple[bool, float, float, int, float, float, int]:  # fmt: skip
    """``WallEstimator._fit`` on the whole window: fit the readings whose echoes lie within 2h
    of the focus (:func:`fit_ranges_kernel`), move their echo points onto the fitted wall and
    flag, among those within h, the ones whose residual exceeds the gate. Return
    :func:`fit_ranges_kernel`'s tuple and the count of readings newly flagged."""
    h = settings[1]
    idx = _within(points, fx, fy, 2.0 * h)
    m = idx.shape[0]
    pred, echoes = np.empty(m), np.empty((m, 2))
    fitted, angle, sigma, n_w, u_lo, u_hi = fit_ranges_kernel(
        _take_rows(faces, idx), _take_rows(axes, idx), _take(ranges, idx), _take_rows(points, idx), fx, fy,
        angle, half_angle, has_init,
        init_frame, init_coef, settings, min_points, iterations, top, coef, cov, pred, echoes,
    )  # fmt: skip
    if not fitted:
        return fitted, angle, sigma, n_w, u_lo, u_hi, 0
    gate = max(settings[3], 5.0 * sigma)
    outliers = 0
    for j in range(m):
        if not math.isfinite(pred[j]):
            continue
        i = idx[j]
        points[i, 0], points[i, 1] = echoes[j, 0], echoes[j, 1]
        near = math.hypot(points[i, 0] - fx, points[i, 1] - fy) < h
        if near and abs(ranges[i] - pred[j]) > gate and not flagged[i]:
            flagged[i] = True
            outliers += 1
    return fitted, angle, sigma, n_w, u_lo, u_hi, outliers


@njit(cache=True, error_model="numpy")
def focus_kernel(
    points: np.ndarray, flagged: np.ndarray, ox: float, oy: float, dx: float, dy: float, k: int
) -> tuple[bool, float, float]:
    """``WallEstimator._focus``: the mean of the ``k`` points nearest the ray ahead of its
    origin (unflagged ones, if any); (False, 0, 0) if no point lies ahead."""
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
