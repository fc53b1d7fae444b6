"""Online estimation of the wall from the three ranges: distance, angle γ and curvature.

Method: **a local polynomial fitted to the ranges themselves, by robust Gauss-Newton.** The
estimator keeps the raw readings of a sliding window (sensor face, axis, range, time: the arm's
pose at each reading is known). To answer a query (a ray, e.g. the mount's bisector), it fits,
in a frame at the query's neighbourhood turned to the wall, the wall v = c0 + c1 u + c2 u² +
c3 u³ so that the range each sensor *would* read from that wall — the distance to the wall's
nearest point inside its beam: the foot of a perpendicular if it lies in the cone, else the
nearer hit of the cone's edges — matches the range it did read. Readings whose echoes fall
farther than ``bandwidth`` from the query get no weight (tricube kernel); Huber weights and a
hard gate reject multipath spikes (always too long). The order is as high as the data allow
and support: the cubic term only where the echoes reach ``cubic_reach``·h to both sides of the
query and |c3| > 3σ (it follows the curvature's change toward a knuckle; at the edge of its
data it would only add noise), the curvature only where |c2| > 1.5σ, so that flat stretches are
fitted by a line with far less noise.

The defaults suit a scan of a part at 20 mm/s (``polishbot sense``: the 3 s window holds the
kernel's 60 mm of wall behind the query); the closed loop uses its own settings
(``polishbot.sim.job.scenario.LOOP_ESTIMATOR``; docs/sensing.md).

Why this method: ultrasonic sensors have wide beams, so *which* part of the beam answered is
not known from the range alone — on a wall curving tighter than the sensor's distance (the
shell's heads near the cylinder, radius of curvature 78 mm) the echo comes from a cone edge,
not along the axis. Modelling the beam in the fit keeps the wall points and the wall model
consistent. Pooling a window of readings from all three sensors and from successive poses (the
part does not move during a pass) averages the noise; the local kernel keeps the bias small
on curved walls. A Kalman filter on (distance, γ, κ) would need a model of how the wall
changes along the path, which is exactly what is unknown here.

One source: the fit is :mod:`polishbot.sensing.fit`'s kernels, the window's bookkeeping and the
query are :func:`est_update` and :func:`est_query` here, on the estimator's state by name
(:data:`EST`, :data:`LAST`, :data:`ANSWER`). The compiled loop runs them compiled;
:class:`WallEstimator` runs them compiled or (``compiled=False``) in the interpreter.

Faults: readings without an echo count as ``dropout``; readings outside the sensor's range as
``out_of_range``; readings rejected by the gate as ``outlier``; when no reading has been
accepted for ``stale_after`` seconds the estimate is ``stale``: the last estimate is held and
its uncertainty grows linearly with time, until echoes return.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import numpy.typing as npt
from numba import types
from pydantic import Field, model_validator

from polishbot._model import FrozenModel
from polishbot.errors import ParameterError
from polishbot.kernels import Bound, FunctionKind, first_class, kernel
from polishbot.layout import Field as Slot
from polishbot.layout import layout, new, spec, unpack
from polishbot.sensing.array import READING, STATUS_CODES, Reading
from polishbot.sensing.fit import (
    CFG,
    FIT,
    answer_at,
    focus,
    gamma_at_point,
    principal_angle,
    ray_hit,
    refit_window,
    world_point,
)

__all__ = [
    "ANSWER", "EST", "FAULT_KINDS", "LAST", "QUERY", "UPDATE", "ContactTarget", "EstimatorConfig",
    "WallEstimate",
    "WallEstimator", "est_query", "est_update",
]  # fmt: skip

Array = npt.NDArray[np.float64]
FAULT_KINDS = ("dropout", "out_of_range", "outlier", "stale", "restart")
#: Consecutive failed or too uncertain refits after which the fit restarts from the raw echoes.
RESTART_AFTER = 3
#: Gauss-Newton iterations added to a fit without a previous one to start from.
COLD_START_EXTRA = 3


class EstimatorConfig(FrozenModel):
    """Settings of the wall estimator (SI); the defaults suit a scan at 20 mm/s."""

    noise_std: float = Field(0.001, gt=0, le=0.1, description="assumed range noise σ [m]")
    window_time: float = Field(3.0, gt=0, le=60.0, description="how long readings are kept [s]")
    max_points: int = Field(600, ge=6, le=20000, description="most readings kept")
    min_points: int = Field(10, ge=3, le=10000, description="readings needed near the query for a fit")
    refit_every: int = Field(
        24,
        ge=1,
        le=10000,
        description="refit after this many new readings (or a quarter of those kept, if fewer)",
    )
    gate: float = Field(0.008, gt=0, le=1.0, description="largest residual accepted once fitted [m]")
    huber: float = Field(1.5, gt=0, le=100.0, description="Huber threshold in units of σ")
    stale_after: float = Field(0.15, gt=0, le=60.0, description="time without echoes before 'stale' [s]")
    gamma_growth: float = Field(
        math.radians(20.0), ge=0, le=100.0, description="growth of σ_γ when stale [rad/s]"
    )
    distance_growth: float = Field(0.02, ge=0, le=10.0, description="growth of σ_d when stale [m/s]")
    gamma_ref: float = Field(
        math.radians(1.0), gt=0, le=1.6, description="σ_γ at which confidence is 1/2 [rad]"
    )
    bandwidth: float = Field(0.06, gt=0, le=1.0, description="radius of the local fit around the query [m]")
    iterations: int = Field(
        1, ge=1, le=50, description="Gauss-Newton iterations of a warm-started fit (cold: 3 more)"
    )
    max_sigma_gamma: float = Field(
        math.radians(3.0), gt=0, le=1.6, description="largest σ_γ of a valid estimate [rad]"
    )
    curvature_significance: float = Field(
        1.5, ge=0, le=100.0, description="keep c2 only if |c2| > this × σ(c2)"
    )
    cubic_significance: float = Field(3.0, ge=0, le=100.0, description="keep c3 only if |c3| > this × σ(c3)")
    cubic_reach: float = Field(
        0.5, ge=0, le=2.0, description="fit c3 only where the echoes reach this × bandwidth to both sides"
    )
    max_extrapolation: float = Field(
        0.01, ge=0, le=1.0, description="largest distance of a valid query beyond the fitted echoes [m]"
    )
    quadratic: bool = Field(True, description="fit the wall's curvature where significant (else a line)")
    cubic: bool = Field(True, description="fit the change of the curvature along the wall where significant")

    @model_validator(mode="after")
    def _points(self) -> EstimatorConfig:
        if self.min_points > self.max_points:
            raise ParameterError(
                "min_points",
                self.min_points,
                f"must not exceed max_points ({self.max_points}): no fit could start",
            )
        return self

    @property
    def top_order(self) -> int:
        """Return the highest order of the wall's polynomial the settings allow."""
        return 3 if self.cubic and self.quadratic else (2 if self.quadratic else 1)

    def array(self, half_angle: float) -> Array:
        """Return the kernels' settings (:data:`polishbot.sensing.fit.CFG`) with the beams'
        half-angle ``half_angle`` [rad]."""
        c = self
        return new(
            CFG, noise_std=c.noise_std, window_time=c.window_time, max_points=c.max_points,
            min_points=c.min_points, refit_every=c.refit_every, stale_after=c.stale_after,
            gamma_growth=c.gamma_growth, distance_growth=c.distance_growth, bandwidth=c.bandwidth,
            iterations=c.iterations, max_sigma_gamma=c.max_sigma_gamma, max_extrapolation=c.max_extrapolation,
            top=self.top_order, half_angle=half_angle, cold_extra=COLD_START_EXTRA,
            restart_after=RESTART_AFTER,
            huber=c.huber, gate=c.gate, curvature_significance=c.curvature_significance,
            cubic_significance=c.cubic_significance, cubic_reach=c.cubic_reach,
        )  # fmt: skip


@dataclass(frozen=True)
class ContactTarget:
    """A contact point for inverse kinematics: (x, y) [m], γ, β and ψ = γ + π/2 − β [rad]."""

    x: float
    y: float
    gamma: float
    beta: float
    psi: float


@dataclass(frozen=True)
class WallEstimate:
    """The wall as estimated at one query.

    Attributes
    ----------
    valid : bool
        False until enough readings have been fitted, while σ_γ > ``max_sigma_gamma``, where
        the query lies more than ``max_extrapolation`` beyond the echoes of the fit, and
        whenever γ, the point or σ_d is NaN: a valid estimate is always finite.
    point : (float, float)
        The estimated wall point on the query ray (or nearest to its origin) [m].
    distance : float
        From the query's origin to that point [m].
    gamma : float
        The wall's tangent angle there [rad]; curvature κ [1/m] (positive turning left).
    sigma_gamma, sigma_distance : float
        1-σ uncertainties [rad], [m], grown while stale.
    confidence : float
        In [0, 1]: 1 / (1 + (σ_γ / γ_ref)²).
    stale : bool
        No accepted echo for ``stale_after`` seconds.
    faults : dict
        Counts by kind since the last reset.
    extrapolation : float
        How far the query's wall point lies beyond the span of the fitted echoes [m].
    """

    valid: bool
    point: tuple[float, float]
    distance: float
    gamma: float
    curvature: float
    sigma_gamma: float
    sigma_distance: float
    confidence: float
    stale: bool
    n_points: int
    faults: dict[str, int] = field(default_factory=dict)
    extrapolation: float = 0.0

    def contact_target(self, beta: float = math.pi / 2) -> ContactTarget:
        """Return the target for :func:`~polishbot.robot.inverse_kinematics` with tool angle β."""
        return ContactTarget(self.point[0], self.point[1], self.gamma, beta, self.gamma + math.pi / 2 - beta)


#: The estimator's state: the window's rows lo..hi of its buffers and whether their times are
#: in order, the clocks, the fit held, the angle's hint, the refit's bookkeeping, the faults.
EST = layout(
    "estimator state",
    Slot("lo", "", "the window's first row in the buffers", "i8"),
    Slot("hi", "", "one past its last row", "i8"),
    Slot("in_order", "", "the window's times do not decrease", "bool"),
    Slot("accept", "s", "when the last echo was accepted"),
    Slot("now", "s", "the clock: the last update's time"),
    Slot("was_stale", "", "stale at the last update", "bool"),
    Slot("model", "", "a fit is held", "bool"),
    Slot("hint", "rad", "the frame's angle for a fit without one held (NaN: none)"),
    Slot("dirty", "", "a refit is due", "bool"),
    Slot("new", "", "readings since the last refit", "i8"),
    Slot("bad", "", "failed refits in a row", "i8"),
    Slot("has_last", "", "a last valid estimate is held", "bool"),
    Slot("trim", "s", "when the window was last trimmed"),
    Slot("faults", "", "counts by kind (FAULT_KINDS)", "i8", length=len(FAULT_KINDS)),
)
#: The last valid estimate, held through a stale spell.
LAST = layout(
    "held estimate",
    Slot("x", "m", "the wall point, x"),
    Slot("y", "m", "the wall point, y"),
    Slot("gamma", "rad", "γ there"),
    Slot("sigma_gamma", "rad", "its σ"),
    Slot("sigma_distance", "m", "the wall point's σ along the normal"),
    Slot("distance", "m", "from its query's origin to the point"),
    Slot("curvature", "1/m", "the wall's curvature there"),
)
#: A query's answer.
ANSWER = layout(
    "estimator answer",
    Slot("valid", "", "a valid estimate (finite, within its σ and extrapolation limits)", "bool"),
    Slot("stale", "", "no accepted echo for stale_after seconds", "bool"),
    Slot("x", "m", "the estimated wall point on the query ray, x"),
    Slot("y", "m", "the estimated wall point on the query ray, y"),
    Slot("gamma", "rad", "the wall's tangent angle there"),
    Slot("sigma_gamma", "rad", "γ's 1-σ uncertainty (grown while stale)"),
    Slot("sigma_distance", "m", "the point's 1-σ uncertainty (grown while stale)"),
    Slot("curvature", "1/m", "the wall's curvature there (positive turning left)"),
    Slot("distance", "m", "from the query's origin to the point"),
    Slot("extrapolation", "m", "how far the point lies beyond the echoes the fit rests on"),
    Slot("n", "", "readings kept in the window", "i8"),
)
_F_DROPOUT, _F_OOR, _F_OUTLIER, _F_STALE, _F_RESTART = range(5)
_V, _M, _B = types.float64[::1], types.float64[:, ::1], types.boolean[::1]
#: :func:`est_update` as a function of this kind (compiled once, for the estimator and the loop).
UPDATE = FunctionKind(
    "estimator update",
    types.void(_V, _V, _M, _M, _V, _V, _M, _B, _M, types.int64, types.int64, types.float64),
)
#: :func:`est_query` likewise.
QUERY = FunctionKind(
    "estimator query",
    types.void(
        _V, _V, _M, _M, _V, _M, _B, _V, _V, _V, types.float64, types.float64, types.float64, types.float64, _V
    ),
)


@kernel
def est_trim(
    X: np.ndarray, cfg: np.ndarray, bf: np.ndarray, ba: np.ndarray, br: np.ndarray, bt: np.ndarray,
    bp: np.ndarray, bfl: np.ndarray, t: float,
) -> None:  # fmt: skip
    """Drop the readings older than the window, or beyond the most kept."""
    X[EST.trim] = t
    cutoff, most = t - cfg[CFG.window_time], int(cfg[CFG.max_points])
    lo, hi = int(X[EST.lo]), int(X[EST.hi])
    n = hi - lo
    if X[EST.in_order] != 0.0:
        a, b = lo, hi  # searchsorted(times, cutoff, "left")
        while a < b:
            mid = (a + b) // 2
            if bt[mid] < cutoff:
                a = mid + 1
            else:
                b = mid
        X[EST.lo] = lo + max(a - lo, n - most, 0)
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
    X[EST.hi] = w
    ordered = True
    for i in range(lo + 1, w):
        if bt[i] < bt[i - 1]:
            ordered = False
    X[EST.in_order] = 1.0 if ordered else 0.0


@kernel
def est_update(
    X: np.ndarray, cfg: np.ndarray, bf: np.ndarray, ba: np.ndarray, br: np.ndarray, bt: np.ndarray,
    bp: np.ndarray, bfl: np.ndarray, rows: np.ndarray, first: int, count: int, t: float,
) -> None:  # fmt: skip
    """Take the ``count`` readings from row ``first`` of ``rows`` (:data:`~polishbot.sensing.
    array.READING`) delivered at t [s] into the window (faces ``bf``, axes ``ba``, ranges ``br``,
    times ``bt``, echo points ``bp``, outlier flags ``bfl``): the echoes kept, the others counted
    as faults; a refit due after ``refit_every`` new readings (or a quarter of those kept, if
    fewer: the warm-up, after a blackout); the window trimmed."""
    R = READING
    X[EST.now] = t
    new = 0
    for r in range(first, first + count):
        if rows[r, R.status] == 0.0 and math.isfinite(rows[r, R.range]):
            new += 1
        elif rows[r, R.status] == 1.0:
            X[EST.faults + _F_DROPOUT] += 1.0
        else:
            X[EST.faults + _F_OOR] += 1.0
    if new > 0:
        lo, hi = int(X[EST.lo]), int(X[EST.hi])
        if hi + new > br.shape[0]:  # the window to the front (its rows, its order: the same views)
            for i in range(lo, hi):
                m = i - lo
                bf[m, 0], bf[m, 1], ba[m, 0], ba[m, 1] = bf[i, 0], bf[i, 1], ba[i, 0], ba[i, 1]
                br[m], bt[m], bp[m, 0], bp[m, 1], bfl[m] = br[i], bt[i], bp[i, 0], bp[i, 1], bfl[i]
            lo, hi = 0, hi - lo
        last = bt[hi - 1] if hi > lo else -math.inf
        i = hi
        for r in range(first, first + count):
            if rows[r, R.status] == 0.0 and math.isfinite(rows[r, R.range]):
                bf[i, 0], bf[i, 1] = rows[r, R.face_x], rows[r, R.face_y]
                ba[i, 0], ba[i, 1] = rows[r, R.axis_x], rows[r, R.axis_y]
                br[i], bt[i] = rows[r, R.range], rows[r, R.taken]
                if bt[i] < last:
                    X[EST.in_order] = 0.0
                last = bt[i]
                bp[i, 0] = bf[i, 0] + br[i] * ba[i, 0]
                bp[i, 1] = bf[i, 1] + br[i] * ba[i, 1]
                bfl[i] = False
                i += 1
        X[EST.lo], X[EST.hi] = lo, i
        X[EST.accept] = t
        X[EST.new] += new
        size = i - lo
        if X[EST.new] >= min(cfg[CFG.refit_every], max(1, size // 4)) or X[EST.model] == 0.0:
            X[EST.dirty] = 1.0
    if new > 0 or t - X[EST.trim] >= 0.01:
        est_trim(X, cfg, bf, ba, br, bt, bp, bfl, t)
    stale = t - X[EST.accept] > cfg[CFG.stale_after]
    if stale and X[EST.was_stale] == 0.0:
        X[EST.faults + _F_STALE] += 1.0
    X[EST.was_stale] = 1.0 if stale else 0.0


@kernel
def _ray(fit: np.ndarray, ox: float, oy: float, dx: float, dy: float) -> tuple[float, float]:
    """Return the u and t of the first hit of the ray on the fit's wall (t NaN: none)."""
    a = fit[FIT.angle]
    c = FIT.coef
    return ray_hit(
        fit[FIT.ox], fit[FIT.oy], math.cos(a), math.sin(a), fit[c], fit[c + 1], fit[c + 2], fit[c + 3],
        ox, oy, dx, dy,
    )  # fmt: skip


@kernel
def _world(fit: np.ndarray, u: float) -> tuple[float, float]:
    """Return the fit's wall point at u, in the world [m]."""
    a = fit[FIT.angle]
    c = FIT.coef
    return world_point(
        fit[FIT.ox], fit[FIT.oy], math.cos(a), math.sin(a), fit[c], fit[c + 1], fit[c + 2], fit[c + 3], u
    )  # fmt: skip


@kernel
def _gamma_at(fit: np.ndarray, x: float, y: float, reach: float) -> float:
    """Return the fit's γ at the u of (x, y), u clipped to ±reach."""
    c = FIT.coef
    return gamma_at_point(
        fit[FIT.ox], fit[FIT.oy], fit[FIT.angle], fit[c + 1], fit[c + 2], fit[c + 3], x, y, reach
    )


@kernel
def _fit(
    X: np.ndarray, cfg: np.ndarray, bf: np.ndarray, ba: np.ndarray, br: np.ndarray, bp: np.ndarray,
    bfl: np.ndarray, fx: float, fy: float, angle: float, model: np.ndarray, cand: np.ndarray,
) -> bool:  # fmt: skip
    """Refit the window at the focus (fx, fy) in the frame at ``angle``, from the held fit
    ``model`` if any, into ``cand``; whether it fitted (its outliers counted)."""
    lo, hi = int(X[EST.lo]), int(X[EST.hi])
    has_init = X[EST.model] != 0.0
    iterations = int(cfg[CFG.iterations]) + (0 if has_init else int(cfg[CFG.cold_extra]))
    coef = cand[FIT.coef : FIT.coef + 4]
    cov = cand[FIT.cov : FIT.cov + 16].reshape((4, 4))
    fitted, fangle, sigma, n_w, u_lo, u_hi, outliers = refit_window(
        bf[lo:hi], ba[lo:hi], br[lo:hi], bp[lo:hi], bfl[lo:hi], fx, fy, angle, cfg, has_init, model,
        iterations, coef, cov,
    )  # fmt: skip
    if not fitted:
        return False
    X[EST.faults + _F_OUTLIER] += outliers
    cand[FIT.ox], cand[FIT.oy], cand[FIT.angle], cand[FIT.sigma], cand[FIT.n] = fx, fy, fangle, sigma, n_w
    cand[FIT.u_lo], cand[FIT.u_hi] = u_lo, u_hi
    return True


@kernel
def _hold(cand: np.ndarray, model: np.ndarray) -> None:
    """Copy the candidate fit into the held one."""
    for i in range(model.shape[0]):
        model[i] = cand[i]


@kernel
def _failed(
    X: np.ndarray, cfg: np.ndarray, bf: np.ndarray, ba: np.ndarray, br: np.ndarray, bp: np.ndarray,
    bfl: np.ndarray,
) -> None:  # fmt: skip
    """Count a failed or too uncertain refit; after a few in a row, forget the fit (a fit
    locked onto a wrong wall would otherwise place every echo wrong and never recover) and start
    again from the echoes straight along the beams' axes."""
    X[EST.bad] += 1.0
    if X[EST.bad] >= cfg[CFG.restart_after]:
        X[EST.bad] = 0.0
        X[EST.model] = 0.0
        X[EST.hint] = math.nan
        for i in range(int(X[EST.lo]), int(X[EST.hi])):
            bp[i, 0] = bf[i, 0] + br[i] * ba[i, 0]
            bp[i, 1] = bf[i, 1] + br[i] * ba[i, 1]
            bfl[i] = False
        X[EST.dirty] = 1.0
        X[EST.faults + _F_RESTART] += 1.0


@kernel
def est_query(
    X: np.ndarray, cfg: np.ndarray, bf: np.ndarray, ba: np.ndarray, br: np.ndarray, bp: np.ndarray,
    bfl: np.ndarray, model: np.ndarray, cand: np.ndarray, last: np.ndarray, ox: float, oy: float,
    dx: float, dy: float, out: np.ndarray,
) -> None:  # fmt: skip
    """Answer the query along the ray (ox, oy) + t·(dx, dy) into ``out`` (:data:`ANSWER`): refit
    where one is due (around the focus of the points nearest the ray, then once more around the
    fit's own hit where that lies more than h/4 away), hold the last valid estimate while stale
    (its σ growing), and count a refit that leaves the query unanswered as failed."""
    norm = math.sqrt(dx * dx + dy * dy)
    dx, dy = dx / norm, dy / norm
    stale = X[EST.now] - X[EST.accept] > cfg[CFG.stale_after]
    refit = False
    lo, hi = int(X[EST.lo]), int(X[EST.hi])
    h = cfg[CFG.bandwidth]
    if hi - lo >= cfg[CFG.min_points] and (X[EST.dirty] != 0.0 or X[EST.model] == 0.0):
        k = max(3, int(cfg[CFG.min_points]))
        ahead, fx, fy = focus(bp[lo:hi], bfl[lo:hi], ox, oy, dx, dy, k)
        fitted = False
        if ahead:
            if X[EST.model] != 0.0:
                angle = _gamma_at(model, fx, fy, h)
            elif not math.isnan(X[EST.hint]):
                angle = X[EST.hint]
            else:  # a cold start: the echoes' principal axis (NaN: too few, the refit fails)
                angle = principal_angle(bp[lo:hi], fx, fy, 1.5 * h, int(cfg[CFG.min_points]))
            if not math.isnan(angle):
                fitted = _fit(X, cfg, bf, ba, br, bp, bfl, fx, fy, angle, model, cand)
        refit = True
        if not fitted and X[EST.model] != 0.0:
            _failed(X, cfg, bf, ba, br, bp, bfl)
        if ahead and fitted:
            u, t_hit = _ray(cand, ox, oy, dx, dy)
            _hold(cand, model)  # the fit is held (then perhaps the second)
            X[EST.model] = 1.0
            if not math.isnan(t_hit):
                hx, hy = _world(cand, u)
                ex, ey = hx - fx, hy - fy
                if math.sqrt(ex * ex + ey * ey) > 0.25 * h:
                    # Refit once around the fit's own hit, from it (a failed one keeps it).
                    angle2 = _gamma_at(model, hx, hy, h)
                    if _fit(X, cfg, bf, ba, br, bp, bfl, hx, hy, angle2, model, cand):
                        _hold(cand, model)
            X[EST.hint] = _gamma_at(model, model[FIT.ox], model[FIT.oy], math.inf)
            X[EST.dirty] = 0.0
            X[EST.new] = 0.0
    out[ANSWER.stale] = 1.0 if stale else 0.0
    out[ANSWER.n] = hi - lo
    out[ANSWER.curvature], out[ANSWER.extrapolation], out[ANSWER.distance] = 0.0, 0.0, math.nan
    if X[EST.model] == 0.0:
        out[ANSWER.valid], out[ANSWER.x], out[ANSWER.y], out[ANSWER.gamma] = 0.0, math.nan, math.nan, math.nan
        out[ANSWER.sigma_gamma], out[ANSWER.sigma_distance] = math.inf, math.inf
        return
    if stale and X[EST.has_last] != 0.0:
        age = X[EST.now] - X[EST.accept] - cfg[CFG.stale_after]
        out[ANSWER.valid], out[ANSWER.x], out[ANSWER.y] = 1.0, last[LAST.x], last[LAST.y]
        out[ANSWER.gamma] = last[LAST.gamma]
        out[ANSWER.sigma_gamma] = last[LAST.sigma_gamma] + cfg[CFG.gamma_growth] * age
        out[ANSWER.sigma_distance] = last[LAST.sigma_distance] + cfg[CFG.distance_growth] * age
        out[ANSWER.distance], out[ANSWER.curvature] = last[LAST.distance], last[LAST.curvature]
        return
    u, t_hit = _ray(model, ox, oy, dx, dy)
    px, py = _world(model, u)
    c, v = FIT.coef, FIT.cov
    gamma, kk, sig_g, sig_d = answer_at(
        model[FIT.angle], model[c + 1], model[c + 2], model[c + 3], model[v], model[v + 1], model[v + 2],
        model[v + 3], model[v + 5], model[v + 6], model[v + 7], model[v + 10], model[v + 11],
        model[v + 15], u,
    )  # fmt: skip
    if stale:
        age = X[EST.now] - X[EST.accept] - cfg[CFG.stale_after]
        sig_g += cfg[CFG.gamma_growth] * age
        sig_d += cfg[CFG.distance_growth] * age
    extrap = max(model[FIT.u_lo] - u, u - model[FIT.u_hi], 0.0)
    valid = extrap <= cfg[CFG.max_extrapolation]
    usable = sig_g <= cfg[CFG.max_sigma_gamma] and math.isfinite(gamma + px + py) and not math.isnan(sig_d)
    if not usable:
        valid = False
    curvature = (2.0 * model[c + 2] + 6.0 * model[c + 3] * u) / (kk * math.sqrt(kk))
    dist = math.sqrt((px - ox) * (px - ox) + (py - oy) * (py - oy)) if math.isnan(t_hit) else t_hit
    if valid:
        X[EST.bad] = 0.0
        X[EST.has_last] = 1.0
        last[LAST.x], last[LAST.y], last[LAST.gamma] = px, py, gamma
        last[LAST.sigma_gamma], last[LAST.sigma_distance] = sig_g, sig_d
        last[LAST.distance], last[LAST.curvature] = dist, curvature
    elif refit:
        _failed(X, cfg, bf, ba, br, bp, bfl)
    out[ANSWER.valid], out[ANSWER.x], out[ANSWER.y], out[ANSWER.gamma] = 1.0 if valid else 0.0, px, py, gamma
    out[ANSWER.sigma_gamma], out[ANSWER.sigma_distance] = sig_g, sig_d
    out[ANSWER.curvature], out[ANSWER.extrapolation], out[ANSWER.distance] = curvature, extrap, dist


@dataclass
class Window:
    """The estimator's buffers of readings (rows lo..hi of :data:`EST` are the window): faces
    and beam axes (n, 2), ranges and times (n), echo points (n, 2) and outlier flags (n)."""

    faces: Array
    axes: Array
    ranges: Array
    times: Array
    points: Array
    flagged: npt.NDArray[np.bool_]

    @classmethod
    def empty(cls, capacity: int) -> Window:
        """Return buffers for ``capacity`` readings."""
        return cls(
            np.zeros((capacity, 2)), np.zeros((capacity, 2)), np.zeros(capacity), np.zeros(capacity),
            np.zeros((capacity, 2)), np.zeros(capacity, dtype=np.bool_),
        )  # fmt: skip

    @property
    def capacity(self) -> int:
        """Return how many readings the buffers hold."""
        return len(self.ranges)

    def arrays(self) -> tuple[Array, Array, Array, Array, Array, npt.NDArray[np.bool_]]:
        """Return the buffers in the kernels' order."""
        return self.faces, self.axes, self.ranges, self.times, self.points, self.flagged


@dataclass(frozen=True)
class Fit:
    """A fit held by the estimator (a copy): v = c0 + c1 u + c2 u² + c3 u³ in the frame at
    ``origin`` turned by ``angle`` [rad], its coefficients' covariance, the residuals' σ [m], the
    readings weighed and the span (u_lo, u_hi) [m] of their echoes along u."""

    origin: Array
    angle: float
    coef: Array
    cov: Array
    sigma: float
    n: int
    u_lo: float
    u_hi: float

    @classmethod
    def of(cls, fit: Array) -> Fit:
        """Return the fit of a :data:`~polishbot.sensing.fit.FIT` array."""
        f = unpack(FIT, fit)
        return cls(
            np.array([f["ox"], f["oy"]]), f["angle"], np.array(f["coef"]), np.array(f["cov"]).reshape(4, 4),
            f["sigma"], f["n"], f["u_lo"], f["u_hi"],
        )  # fmt: skip

    def local(self, p: Array) -> Array:
        """Return world points (..., 2) [m] in the fit's frame (u along, v across)."""
        c, s = math.cos(self.angle), math.sin(self.angle)
        out: Array = (np.asarray(p) - self.origin) @ np.array([[c, -s], [s, c]])
        return out

    def height(self, u: Any) -> Any:
        """Return v(u) [m]."""
        c0, c1, c2, c3 = self.coef.tolist()
        return c0 + u * (c1 + u * (c2 + u * c3))

    def gamma_at(self, x: float, y: float, reach: float = math.inf) -> float:
        """Return the fit's γ [rad] at the u of (x, y), u clipped to ±reach."""
        _, c1, c2, c3 = self.coef.tolist()
        return float(
            gamma_at_point(float(self.origin[0]), float(self.origin[1]), self.angle, c1, c2, c3, x, y, reach)
        )


class WallEstimator:
    """The online estimator; feed it readings with :meth:`update`, ask with :meth:`estimate`.

    It keeps the raw readings (face, axis, range, time) of the window; each query fits the wall
    around the query's neighbourhood, computing every echo's wall point from the fitted wall
    itself (two passes), so that the points and the wall model stay consistent. ``compiled``:
    the kernels run compiled (numba), else in the interpreter; the same numbers.
    """

    def __init__(
        self,
        config: EstimatorConfig | None = None,
        initial_gamma: float | None = None,
        half_angle: float = math.radians(8.0),
        compiled: bool = True,
    ) -> None:
        self.config = config or EstimatorConfig()
        self.initial_gamma = initial_gamma
        self.half_angle = half_angle
        self.compiled = compiled
        self.reset()

    def reset(self) -> None:
        """Forget every reading, fault count and fit."""
        self.cfg = self.config.array(self.half_angle)
        self.X = new(EST, in_order=1.0, accept=-math.inf, trim=-math.inf)
        self.X[EST.hint] = math.nan if self.initial_gamma is None else self.initial_gamma
        self.window = Window.empty(self.config.max_points + 64)
        self.fit_held, self.fit_cand = new(FIT), new(FIT)
        self.last_held = new(LAST)
        self.out = new(ANSWER)

    # The readings of the window, oldest first (views; the echo points and flags are updated
    # in place by the fits).
    def _view(self, a: Any) -> Any:
        return a[int(self.X[EST.lo]) : int(self.X[EST.hi])]

    @property
    def faces(self) -> Array:
        """Each reading's sensor face [m], (n, 2)."""
        return self._view(self.window.faces)  # type: ignore[no-any-return]

    @property
    def axes(self) -> Array:
        """Each reading's beam axis (unit), (n, 2)."""
        return self._view(self.window.axes)  # type: ignore[no-any-return]

    @property
    def ranges(self) -> Array:
        """Each reading's range [m], (n,)."""
        return self._view(self.window.ranges)  # type: ignore[no-any-return]

    @property
    def times(self) -> Array:
        """When each reading was taken [s], (n,)."""
        return self._view(self.window.times)  # type: ignore[no-any-return]

    @property
    def points(self) -> Array:
        """Each reading's latest wall point (its echo on the fitted wall) [m], (n, 2)."""
        return self._view(self.window.points)  # type: ignore[no-any-return]

    @property
    def flagged(self) -> npt.NDArray[np.bool_]:
        """Readings rejected as outliers, (n,)."""
        return self._view(self.window.flagged)  # type: ignore[no-any-return]

    @property
    def faults(self) -> dict[str, int]:
        """Return the fault counts by kind since the last reset."""
        f = self.X[EST.faults : EST.faults + len(FAULT_KINDS)]
        return {k: int(v) for k, v in zip(FAULT_KINDS, f.tolist(), strict=True)}

    @property
    def model(self) -> Fit | None:
        """Return the fit held (a copy), or None."""
        return Fit.of(self.fit_held) if self.X[EST.model] != 0.0 else None

    @property
    def gamma_hint(self) -> float | None:
        """Return the frame's angle for the next fit without one held [rad] (None: none)."""
        h = float(self.X[EST.hint])
        return None if math.isnan(h) else h

    @property
    def now(self) -> float:
        """Return the clock: the last update's time [s]."""
        return float(self.X[EST.now])

    @property
    def last_accept(self) -> float:
        """Return when the last echo was accepted [s] (−inf: never)."""
        return float(self.X[EST.accept])

    @property
    def refit_due(self) -> bool:
        """Return whether the next query refits."""
        return bool(self.X[EST.dirty] != 0.0 or self.X[EST.model] == 0.0)

    def update(self, readings: list[Reading], t: float, half_angle: float | None = None) -> None:
        """Take the readings delivered at time t [s]; ``half_angle`` is the beams' α [rad]."""
        if half_angle is not None:
            if not 0.0 < half_angle < 0.5 * math.pi:
                raise ParameterError("half_angle", half_angle, "must be in (0, π/2) rad")
            self.half_angle = half_angle
            self.cfg[CFG.half_angle] = half_angle
        if not math.isfinite(t):
            raise ParameterError("t", t, "must be finite")
        rows = np.zeros((len(readings), spec(READING).size))
        for i, r in enumerate(readings):
            ok = r.status == "ok" and r.range is not None and math.isfinite(r.range)
            if ok and not math.isfinite(r.face[0] + r.face[1] + r.axis[0] + r.axis[1] + r.t):
                raise ParameterError(
                    "reading", r, "an echo's face, axis and time must be finite (a fault of the array)"
                )
            rows[i, READING.taken], rows[i, READING.delivered], rows[i, READING.sensor] = r.t, t, r.sensor
            rows[i, READING.face_x : READING.face_x + 2] = r.face
            rows[i, READING.axis_x : READING.axis_x + 2] = r.axis
            rows[i, READING.range] = r.range if r.range is not None else math.inf
            rows[i, READING.status] = STATUS_CODES[r.status]
        self._room(len(readings))
        w = self.window
        self._kernels()[0](
            self.X, self.cfg, w.faces, w.axes, w.ranges, w.times, w.points, w.flagged, rows, 0, len(readings),
            float(t),
        )  # fmt: skip

    def _kernels(self) -> tuple[Any, Any]:
        """Return the update and the query: compiled (their first-class entries, the ones the
        compiled loop is handed) or the interpreter's (a numba failure to compile them as
        :class:`~polishbot.kernels.CompileError`)."""
        if not self.compiled:
            return Bound(est_update, False), Bound(est_query, False)
        return first_class(UPDATE, est_update), first_class(QUERY, est_query)

    def _room(self, n: int) -> None:
        """Grow the buffers where the window and ``n`` new readings would not fit."""
        size = int(self.X[EST.hi]) - int(self.X[EST.lo])
        if size + n <= self.window.capacity:
            return
        bigger = Window.empty(2 * (size + n) + 64)
        lo, hi = int(self.X[EST.lo]), int(self.X[EST.hi])
        for old, fresh in zip(self.window.arrays(), bigger.arrays(), strict=True):
            fresh[:size] = old[lo:hi]
        self.window = bigger
        self.X[EST.lo], self.X[EST.hi] = 0.0, float(size)

    def estimate(self, origin: Any, direction: Any) -> WallEstimate:
        """Return the wall estimate where the ray origin + t·direction meets the wall."""
        ox, oy = float(origin[0]), float(origin[1])
        dx, dy = float(direction[0]), float(direction[1])
        norm = math.sqrt(dx * dx + dy * dy)  # not hypot: CPython's own, which a kernel cannot repeat
        if not (math.isfinite(ox + oy) and 0.0 < norm < math.inf):
            bad = ("origin", origin) if not math.isfinite(ox + oy) else ("direction", direction)
            raise ParameterError(bad[0], bad[1], "must be finite, and the direction not zero")
        w = self.window
        self._kernels()[1](
            self.X, self.cfg, w.faces, w.axes, w.ranges, w.points, w.flagged, self.fit_held, self.fit_cand,
            self.last_held, ox, oy, dx, dy, self.out,
        )  # fmt: skip
        a = unpack(ANSWER, self.out)
        sig_g = a["sigma_gamma"]
        return WallEstimate(
            a["valid"], (a["x"], a["y"]), a["distance"], a["gamma"], a["curvature"], sig_g,
            a["sigma_distance"],
            1.0 / (1.0 + (sig_g / self.config.gamma_ref) ** 2) if self.X[EST.model] != 0.0 else 0.0,
            a["stale"], a["n"], self.faults, a["extrapolation"],
        )  # fmt: skip
