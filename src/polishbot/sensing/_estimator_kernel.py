"""The wall estimator's update and query compiled with numba, for the compiled loop.

:class:`polishbot.sensing.estimator.WallEstimator` with its compiled refit, statement for
statement: the window of readings (:meth:`~WallEstimator.update` and the window's trim), the
query (:meth:`~WallEstimator.estimate`: the focus, the refit and its second pass around the
fit's own hit, the restart after failed refits, the stale hold) and the fit's answer
(``_LocalFit._ray`` and ``estimate``, whose arithmetic is one source with the class's:
:func:`~polishbot.sensing.estimator.ray_hit` and its neighbours), on arrays. The refit and the
focus are the estimator's own kernels (:mod:`polishbot.sensing._fit_kernel`). The Python class
stays the reference: the compiled loop's log, which runs this, is held bit for bit against the
interpreter's run of the class (``tests/sim/test_loop_kernel.py``).
"""

from __future__ import annotations

import functools
import math

import numpy as np
from numba import njit, types

from polishbot._firstclass import FirstClass
from polishbot.sensing._fit_kernel import focus_kernel, refit_window_kernel
from polishbot.sensing.estimator import answer_at, gamma_at_point, principal_angle, ray_hit, world_point

__all__ = ["QUERY_SIGNATURE", "UPDATE_SIGNATURE", "est_query", "est_update", "loop_functions"]

# The settings (EstimatorConfig, and the beams' half-angle).
(
    C_NOISE, C_WINDOW, C_MAXPTS, C_MINPTS, C_REFIT, C_STALE, C_GGROW, C_DGROW, C_BW, C_ITER,
    C_MAXSG, C_MAXEXTRAP, C_TOP, C_HALF, C_COLD, C_RESTART,
) = range(16)  # fmt: skip
CFG_SIZE = 16
# The state: the window's rows lo..hi and whether their times are in order; the last accepted
# echo's time and the clock; the stale flag; whether a fit is held; the angle's hint (NaN: none);
# the refit wanted; new readings since the last refit; failed refits in a row; whether a last
# valid estimate is held, and the last trim; the fault counts (estimator.FAULT_KINDS' order).
(
    X_LO, X_HI, X_INORDER, X_ACCEPT, X_NOW, X_WAS_STALE, X_MODEL, X_HINT, X_DIRTY, X_NEW, X_BAD,
    X_HAS_LAST, X_TRIM, X_FAULTS,
) = range(14)  # fmt: skip
F_DROPOUT, F_OOR, F_OUTLIER, F_STALE, F_RESTART = range(5)
X_SIZE = X_FAULTS + 5
# A fit: its origin (x, y), angle, σ, the readings weighed, the span u_lo..u_hi (then its
# coefficients and covariance in arrays of their own).
M_OX, M_OY, M_ANGLE, M_SIGMA, M_N, M_ULO, M_UHI = range(7)
M_SIZE = 7
# The query's answer: valid, stale, the wall point (x, y), γ, σ_γ, σ_d.
A_VALID, A_STALE, A_X, A_Y, A_GAMMA, A_SG, A_SD = range(7)
A_SIZE = 7


@njit(cache=True, error_model="numpy")
def _trim(X: np.ndarray, cfg: np.ndarray, bf: np.ndarray, ba: np.ndarray, br: np.ndarray, bt: np.ndarray,
          bp: np.ndarray, bfl: np.ndarray, t: float) -> None:  # fmt: skip
    """WallEstimator._trim and _Readings.trim: the readings older than the window, or beyond the
    most kept, dropped."""
    X[X_TRIM] = t
    cutoff, most = t - cfg[C_WINDOW], int(cfg[C_MAXPTS])
    lo, hi = int(X[X_LO]), int(X[X_HI])
    n = hi - lo
    if X[X_INORDER] != 0.0:
        a, b = lo, hi  # searchsorted(times, cutoff, "left")
        while a < b:
            mid = (a + b) // 2
            if bt[mid] < cutoff:
                a = mid + 1
            else:
                b = mid
        X[X_LO] = lo + max(a - lo, n - most, 0)
        return
    kept = 0
    for i in range(lo, hi):
        if bt[i] >= cutoff:
            kept += 1
    first_kept = n - most if kept > most else 0  # then also the newest `most` only
    m = 0
    for i in range(lo, hi):
        if bt[i] >= cutoff and i - lo >= first_kept:
            m += 1
    if m == n:
        return
    w = lo
    for i in range(lo, hi):
        if bt[i] >= cutoff and i - lo >= first_kept:
            bf[w, 0], bf[w, 1], ba[w, 0], ba[w, 1] = bf[i, 0], bf[i, 1], ba[i, 0], ba[i, 1]
            br[w], bt[w], bp[w, 0], bp[w, 1], bfl[w] = br[i], bt[i], bp[i, 0], bp[i, 1], bfl[i]
            w += 1
    X[X_HI] = w
    ordered = True
    for i in range(lo + 1, w):
        if bt[i] < bt[i - 1]:
            ordered = False
    X[X_INORDER] = 1.0 if ordered else 0.0


@njit(cache=True, error_model="numpy")
def est_update(
    X: np.ndarray, cfg: np.ndarray, bf: np.ndarray, ba: np.ndarray, br: np.ndarray, bt: np.ndarray,
    bp: np.ndarray, bfl: np.ndarray, rows: np.ndarray, first: int, count: int, t: float,
) -> None:  # fmt: skip
    """WallEstimator.update with the ``count`` readings from row ``first`` of ``rows`` (the
    loop kernel's: taken at column 1, face 3–4, axis 5–6, range 7, status 8) delivered at t."""
    X[X_NOW] = t
    new = 0
    for r in range(first, first + count):
        if rows[r, 8] == 0.0 and math.isfinite(rows[r, 7]):
            new += 1
        elif rows[r, 8] == 1.0:
            X[X_FAULTS + F_DROPOUT] += 1.0
        else:
            X[X_FAULTS + F_OOR] += 1.0
    if new > 0:
        lo, hi = int(X[X_LO]), int(X[X_HI])
        if hi + new > br.shape[0]:  # the window to the front (its rows, its order: the same views)
            for i in range(lo, hi):
                m = i - lo
                bf[m, 0], bf[m, 1], ba[m, 0], ba[m, 1] = bf[i, 0], bf[i, 1], ba[i, 0], ba[i, 1]
                br[m], bt[m], bp[m, 0], bp[m, 1], bfl[m] = br[i], bt[i], bp[i, 0], bp[i, 1], bfl[i]
            lo, hi = 0, hi - lo
        last = bt[hi - 1] if hi > lo else -math.inf
        i = hi
        for r in range(first, first + count):
            if rows[r, 8] == 0.0 and math.isfinite(rows[r, 7]):
                bf[i, 0], bf[i, 1], ba[i, 0], ba[i, 1] = rows[r, 3], rows[r, 4], rows[r, 5], rows[r, 6]
                br[i], bt[i] = rows[r, 7], rows[r, 1]
                if bt[i] < last:
                    X[X_INORDER] = 0.0
                last = bt[i]
                bp[i, 0] = bf[i, 0] + br[i] * ba[i, 0]
                bp[i, 1] = bf[i, 1] + br[i] * ba[i, 1]
                bfl[i] = False
                i += 1
        X[X_LO], X[X_HI] = lo, i
        X[X_ACCEPT] = t
        X[X_NEW] += new
        size = i - lo
        if X[X_NEW] >= min(cfg[C_REFIT], max(1, size // 4)) or X[X_MODEL] == 0.0:
            X[X_DIRTY] = 1.0
    if new > 0 or t - X[X_TRIM] >= 0.01:
        _trim(X, cfg, bf, ba, br, bt, bp, bfl, t)
    stale = t - X[X_ACCEPT] > cfg[C_STALE]
    if stale and X[X_WAS_STALE] == 0.0:
        X[X_FAULTS + F_STALE] += 1.0
    X[X_WAS_STALE] = 1.0 if stale else 0.0


@njit(cache=True, error_model="numpy")
def _ray(fr: np.ndarray, coef: np.ndarray, ox: float, oy: float, dx: float, dy: float) -> tuple[float, float]:
    """_LocalFit._ray of the fit (fr, coef)."""
    a = fr[M_ANGLE]
    return ray_hit(
        fr[M_OX], fr[M_OY], math.cos(a), math.sin(a), coef[0], coef[1], coef[2], coef[3], ox, oy, dx, dy
    )


@njit(cache=True, error_model="numpy")
def _world(fr: np.ndarray, coef: np.ndarray, u: float) -> tuple[float, float]:
    """_LocalFit._world_point of the fit (fr, coef)."""
    a = fr[M_ANGLE]
    return world_point(fr[M_OX], fr[M_OY], math.cos(a), math.sin(a), coef[0], coef[1], coef[2], coef[3], u)


@njit(cache=True, error_model="numpy")
def _gamma_at(fr: np.ndarray, coef: np.ndarray, x: float, y: float, reach: float) -> float:
    """_LocalFit.gamma_at_s of the fit (fr, coef)."""
    return gamma_at_point(fr[M_OX], fr[M_OY], fr[M_ANGLE], coef[1], coef[2], coef[3], x, y, reach)


@njit(cache=True, error_model="numpy")
def _fit(
    X: np.ndarray, cfg: np.ndarray, settings: np.ndarray, bf: np.ndarray, ba: np.ndarray, br: np.ndarray,
    bp: np.ndarray, bfl: np.ndarray, fx: float, fy: float, angle: float, mf: np.ndarray, mc: np.ndarray,
    cf: np.ndarray, cc: np.ndarray, cv: np.ndarray,
) -> bool:  # fmt: skip
    """WallEstimator._fit (compiled) at the focus (fx, fy) in the frame at ``angle``, from the
    held fit (mf, mc) if any, into the candidate (cf, cc, cv); whether it fitted."""
    lo, hi = int(X[X_LO]), int(X[X_HI])
    has_init = X[X_MODEL] != 0.0
    frame = np.zeros(3)
    init_coef = np.zeros(4)
    if has_init:
        frame[0], frame[1], frame[2] = mf[M_OX], mf[M_OY], mf[M_ANGLE]
        for i in range(4):
            init_coef[i] = mc[i]
    iterations = int(cfg[C_ITER]) + (0 if has_init else int(cfg[C_COLD]))
    fitted, fangle, sigma, n_w, u_lo, u_hi, outliers = refit_window_kernel(
        bf[lo:hi], ba[lo:hi], br[lo:hi], bp[lo:hi], bfl[lo:hi], fx, fy, angle, cfg[C_HALF], has_init,
        frame, init_coef, settings, int(cfg[C_MINPTS]), iterations, int(cfg[C_TOP]), cc, cv,
    )  # fmt: skip
    if not fitted:
        return False
    X[X_FAULTS + F_OUTLIER] += outliers
    cf[M_OX], cf[M_OY], cf[M_ANGLE], cf[M_SIGMA], cf[M_N] = fx, fy, fangle, sigma, n_w
    cf[M_ULO], cf[M_UHI] = u_lo, u_hi
    return True


@njit(cache=True, error_model="numpy")
def _hold(
    cf: np.ndarray, cc: np.ndarray, cv: np.ndarray, mf: np.ndarray, mc: np.ndarray, mv: np.ndarray
) -> None:
    """Copy the candidate fit into the held one (loops: numba's slice assignment compiles its
    shape checks' error messages, seconds of compilation)."""
    for i in range(M_SIZE):
        mf[i] = cf[i]
    for i in range(4):
        mc[i] = cc[i]
        for m in range(4):
            mv[i, m] = cv[i, m]


@njit(cache=True, error_model="numpy")
def _failed(X: np.ndarray, cfg: np.ndarray, bf: np.ndarray, ba: np.ndarray, br: np.ndarray,
            bp: np.ndarray, bfl: np.ndarray) -> None:  # fmt: skip
    """WallEstimator._failed."""
    X[X_BAD] += 1.0
    if X[X_BAD] >= cfg[C_RESTART]:
        X[X_BAD] = 0.0
        X[X_MODEL] = 0.0
        X[X_HINT] = math.nan
        for i in range(int(X[X_LO]), int(X[X_HI])):
            bp[i, 0] = bf[i, 0] + br[i] * ba[i, 0]
            bp[i, 1] = bf[i, 1] + br[i] * ba[i, 1]
            bfl[i] = False
        X[X_DIRTY] = 1.0
        X[X_FAULTS + F_RESTART] += 1.0


@njit(cache=True, error_model="numpy")
def est_query(
    X: np.ndarray, cfg: np.ndarray, settings: np.ndarray, bf: np.ndarray, ba: np.ndarray, br: np.ndarray,
    bp: np.ndarray, bfl: np.ndarray, mf: np.ndarray, mc: np.ndarray, mv: np.ndarray, cf: np.ndarray,
    cc: np.ndarray, cv: np.ndarray, last: np.ndarray, ox: float, oy: float, dx: float, dy: float,
    out: np.ndarray,
) -> None:  # fmt: skip
    """WallEstimator.estimate along the ray (ox, oy) + t·(dx, dy) into ``out`` (A_*)."""
    norm = math.sqrt(dx * dx + dy * dy)
    dx, dy = dx / norm, dy / norm
    stale = X[X_NOW] - X[X_ACCEPT] > cfg[C_STALE]
    refit = False
    lo, hi = int(X[X_LO]), int(X[X_HI])
    if hi - lo >= cfg[C_MINPTS] and (X[X_DIRTY] != 0.0 or X[X_MODEL] == 0.0):
        k = max(3, int(cfg[C_MINPTS]))
        ahead, fx, fy = focus_kernel(bp[lo:hi], bfl[lo:hi], ox, oy, dx, dy, k)
        fitted = False
        if ahead:
            if X[X_MODEL] != 0.0:
                angle = _gamma_at(mf, mc, fx, fy, cfg[C_BW])
            elif not math.isnan(X[X_HINT]):
                angle = X[X_HINT]
            else:  # a cold start: the echoes' principal axis (NaN: too few, the refit fails)
                angle = principal_angle(bp[lo:hi], fx, fy, 1.5 * cfg[C_BW], int(cfg[C_MINPTS]))
            if not math.isnan(angle):
                fitted = _fit(X, cfg, settings, bf, ba, br, bp, bfl, fx, fy, angle, mf, mc, cf, cc, cv)
        refit = True
        if not fitted and X[X_MODEL] != 0.0:
            _failed(X, cfg, bf, ba, br, bp, bfl)
        if ahead and fitted:
            u, t_hit = _ray(cf, cc, ox, oy, dx, dy)
            _hold(cf, cc, cv, mf, mc, mv)  # the fit is held (then perhaps the second)
            X[X_MODEL] = 1.0
            if not math.isnan(t_hit):
                hx, hy = _world(cf, cc, u)
                ex, ey = hx - fx, hy - fy
                if math.sqrt(ex * ex + ey * ey) > 0.25 * cfg[C_BW]:
                    # Refit once around the fit's own hit, from it (a failed one keeps it).
                    angle2 = _gamma_at(mf, mc, hx, hy, cfg[C_BW])
                    if _fit(X, cfg, settings, bf, ba, br, bp, bfl, hx, hy, angle2, mf, mc, cf, cc, cv):
                        _hold(cf, cc, cv, mf, mc, mv)
            X[X_HINT] = _gamma_at(mf, mc, mf[M_OX], mf[M_OY], math.inf)
            X[X_DIRTY] = 0.0
            X[X_NEW] = 0.0
    out[A_STALE] = 1.0 if stale else 0.0
    if X[X_MODEL] == 0.0:
        out[A_VALID], out[A_X], out[A_Y], out[A_GAMMA], out[A_SG], out[A_SD] = (
            0.0, math.nan, math.nan, math.nan, math.inf, math.inf,
        )  # fmt: skip
        return
    if stale and X[X_HAS_LAST] != 0.0:
        age = X[X_NOW] - X[X_ACCEPT] - cfg[C_STALE]
        out[A_VALID], out[A_X], out[A_Y], out[A_GAMMA] = 1.0, last[0], last[1], last[2]
        out[A_SG] = last[3] + cfg[C_GGROW] * age
        out[A_SD] = last[4] + cfg[C_DGROW] * age
        return
    # _LocalFit.estimate
    u, _ = _ray(mf, mc, ox, oy, dx, dy)
    px, py = _world(mf, mc, u)
    gamma, _, sig_g, sig_d = answer_at(
        mf[M_ANGLE], mc[1], mc[2], mc[3], mv[0, 0], mv[0, 1], mv[0, 2], mv[0, 3], mv[1, 1], mv[1, 2],
        mv[1, 3], mv[2, 2], mv[2, 3], mv[3, 3], u,
    )  # fmt: skip
    if stale:
        age = X[X_NOW] - X[X_ACCEPT] - cfg[C_STALE]
        sig_g += cfg[C_GGROW] * age
        sig_d += cfg[C_DGROW] * age
    extrap = max(mf[M_ULO] - u, u - mf[M_UHI], 0.0)
    valid = extrap <= cfg[C_MAXEXTRAP]
    usable = sig_g <= cfg[C_MAXSG] and math.isfinite(gamma + px + py) and not math.isnan(sig_d)
    if not usable:
        valid = False
    if valid:
        X[X_BAD] = 0.0
        X[X_HAS_LAST] = 1.0
        last[0], last[1], last[2], last[3], last[4] = px, py, gamma, sig_g, sig_d
    elif refit:
        _failed(X, cfg, bf, ba, br, bp, bfl)
    out[A_VALID], out[A_X], out[A_Y], out[A_GAMMA], out[A_SG], out[A_SD] = (
        1.0 if valid else 0.0, px, py, gamma, sig_g, sig_d,
    )  # fmt: skip


# ---- the loop kernel's view of the estimator: first-class functions --------------------------
_V, _M, _F, _I = types.float64[::1], types.float64[:, ::1], types.float64, types.int64
#: est_update's and est_query's signatures, for the arrays the loop kernel holds.
UPDATE_SIGNATURE = types.none(_V, _V, _M, _M, _V, _V, _M, types.boolean[::1], _M, _I, _I, _F)
QUERY_SIGNATURE = types.none(
    _V, _V, _V, _M, _M, _V, _M, types.boolean[::1], _V, _V, _M, _V, _V, _M, _V, _F, _F, _F, _F, _V
)


@njit(cache=True, error_model="numpy")
def _no_update(
    X: np.ndarray, cfg: np.ndarray, bf: np.ndarray, ba: np.ndarray, br: np.ndarray, bt: np.ndarray,
    bp: np.ndarray, bfl: np.ndarray, rows: np.ndarray, first: int, count: int, t: float,
) -> None:  # fmt: skip
    """est_update's place where the loop kernel does not run the estimator (never called)."""


@njit(cache=True, error_model="numpy")
def _no_query(
    X: np.ndarray, cfg: np.ndarray, settings: np.ndarray, bf: np.ndarray, ba: np.ndarray, br: np.ndarray,
    bp: np.ndarray, bfl: np.ndarray, mf: np.ndarray, mc: np.ndarray, mv: np.ndarray, cf: np.ndarray,
    cc: np.ndarray, cv: np.ndarray, last: np.ndarray, ox: float, oy: float, dx: float, dy: float,
    out: np.ndarray,
) -> None:  # fmt: skip
    """est_query's place where the loop kernel does not run the estimator (never called)."""


@functools.cache
def loop_functions(in_kernel: bool) -> tuple[FirstClass, FirstClass]:
    """Return (update, query): est_update and est_query as the loop kernel calls them, through
    their addresses (:class:`polishbot._firstclass.FirstClass`), so that the loop compiles
    without them; with ``in_kernel`` False, stand-ins of the same signatures that compile in a
    fraction of a second (the loop does not call them then)."""
    if in_kernel:
        return FirstClass(est_update, UPDATE_SIGNATURE), FirstClass(est_query, QUERY_SIGNATURE)
    return FirstClass(_no_update, UPDATE_SIGNATURE), FirstClass(_no_query, QUERY_SIGNATURE)
