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
(``polishbot.sim.scenario.LOOP_ESTIMATOR``; docs/sensing.md).

Why this method: ultrasonic sensors have wide beams, so *which* part of the beam answered is
not known from the range alone — on a wall curving tighter than the sensor's distance (the
shell's heads near the cylinder, radius of curvature 78 mm) the echo comes from a cone edge,
not along the axis. Modelling the beam in the fit keeps the wall points and the wall model
consistent. Pooling a window of readings from all three sensors and from successive poses (the
part does not move during a pass) averages the noise; the local kernel keeps the bias small
on curved walls. A Kalman filter on (distance, γ, κ) would need a model of how the wall
changes along the path, which is exactly what is unknown here.

Speed: the refit runs compiled (:mod:`polishbot.sensing._fit_kernel`, numba) unless
``WallEstimator(compiled=False)``; :meth:`_LocalFit.fit_ranges` and :meth:`WallEstimator._focus`
here are its reference, the same fit to round-off (``tests/sensing/test_fit_kernel.py``).

Faults: readings without an echo count as ``dropout``; readings outside the sensor's range as
``out_of_range``; readings rejected by the gate as ``outlier``; when no reading has been
accepted for ``stale_after`` seconds the estimate is ``stale``: the last estimate is held and
its uncertainty grows linearly with time, until echoes return.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np
import numpy.typing as npt
from numba.extending import register_jitable
from pydantic import Field, model_validator

from polishbot._jitmath import remainder
from polishbot._model import FrozenModel
from polishbot.errors import ParameterError
from polishbot.sensing.array import Reading

__all__ = ["ContactTarget", "EstimatorConfig", "WallEstimate", "WallEstimator"]

Array = npt.NDArray[np.float64]
FAULT_KINDS = ("dropout", "out_of_range", "outlier", "stale", "restart")
#: Consecutive failed or too uncertain refits after which the fit restarts from the raw echoes.
RESTART_AFTER = 3
#: Gauss-Newton iterations added to a fit without a previous one to start from.
COLD_START_EXTRA = 3
# A tiny ridge on the normal equations of the terms fitted.
_RIDGE = {k: 1e-12 * np.eye(k + 1) for k in (1, 2, 3)}  # by the polynomial's order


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


class WallEstimator:
    """The online estimator; feed it readings with :meth:`update`, ask with :meth:`estimate`.

    It keeps the raw readings (face, axis, range, time) of the window; each query fits the wall
    around the query's neighbourhood, computing every echo's wall point from the fitted wall
    itself (two passes), so that the points and the wall model stay consistent.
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
        #: Refit with the compiled kernel (:meth:`_LocalFit.fit_ranges_compiled`), or with
        #: ``compiled=False`` with its numpy reference (:meth:`_LocalFit.fit_ranges`).
        self.compiled = compiled
        self.reset()

    def reset(self) -> None:
        """Forget every reading, fault count and fit."""
        self._buf = _Readings(self.config.max_points + 64)
        self.faults = dict.fromkeys(FAULT_KINDS, 0)
        self.last_accept = -math.inf
        self.now = 0.0
        self._was_stale = False
        self.model: _LocalFit | None = None
        self.gamma_hint = self.initial_gamma
        self._dirty = False
        self._new = 0
        self._bad = 0
        self.last: WallEstimate | None = None
        self._last_trim = -math.inf

    # The readings of the window, oldest first (views; the echo points and flags are updated
    # in place by the fits).
    @property
    def faces(self) -> Array:
        """Each reading's sensor face [m], (n, 2)."""
        return self._buf.view(self._buf.faces)

    @property
    def axes(self) -> Array:
        """Each reading's beam axis (unit), (n, 2)."""
        return self._buf.view(self._buf.axes)

    @property
    def ranges(self) -> Array:
        """Each reading's range [m], (n,)."""
        return self._buf.view(self._buf.ranges)

    @property
    def times(self) -> Array:
        """When each reading was taken [s], (n,)."""
        return self._buf.view(self._buf.times)

    @property
    def points(self) -> Array:
        """Each reading's latest wall point (its echo on the fitted wall) [m], (n, 2)."""
        return self._buf.view(self._buf.points)

    @property
    def flagged(self) -> npt.NDArray[np.bool_]:
        """Readings rejected as outliers, (n,)."""
        return self._buf.view(self._buf.flagged)

    def update(self, readings: list[Reading], t: float, half_angle: float | None = None) -> None:
        """Take the readings delivered at time t [s]; ``half_angle`` is the beams' α [rad]."""
        if half_angle is not None:
            if not 0.0 < half_angle < 0.5 * math.pi:
                raise ParameterError("half_angle", half_angle, "must be in (0, π/2) rad")
            self.half_angle = half_angle
        if not math.isfinite(t):
            raise ParameterError("t", t, "must be finite")
        self.now = t
        new = []
        for r in readings:
            if r.status == "ok" and r.range is not None and math.isfinite(r.range):
                if not math.isfinite(r.face[0] + r.face[1] + r.axis[0] + r.axis[1] + r.t):
                    raise ParameterError(
                        "reading", r, "an echo's face, axis and time must be finite (a fault of the array)"
                    )
                new.append(r)
            else:
                self.faults["dropout" if r.status == "dropout" else "out_of_range"] += 1
        if new:
            self._buf.append(new)
            self.last_accept = t
            self._new += len(new)
            # Refit after refit_every new readings, or sooner while they are a large part of
            # what the window holds (a quarter: the warm-up, after a blackout).
            if self._new >= min(self.config.refit_every, max(1, len(self._buf) // 4)) or self.model is None:
                self._dirty = True
        if new or t - self._last_trim >= 0.01:
            self._trim(t)
        stale = t - self.last_accept > self.config.stale_after
        if stale and not self._was_stale:
            self.faults["stale"] += 1
        self._was_stale = stale

    def _trim(self, t: float) -> None:
        """Drop the readings older than the window, or beyond the most kept."""
        self._last_trim = t
        self._buf.trim(t - self.config.window_time, self.config.max_points)

    # -- the fit ---------------------------------------------------------------------------
    def _fit(self, focus: Array) -> _LocalFit | None:
        cfg = self.config
        if self.model is not None:
            angle = self.model.gamma_at_s(float(focus[0]), float(focus[1]), cfg.bandwidth)
        elif self.gamma_hint is not None:
            angle = self.gamma_hint
        else:
            angle = None
        if self.compiled:
            fit, outliers = _LocalFit.refit_window_compiled(
                self.faces, self.axes, self.ranges, self.points, self.flagged, focus, cfg, angle,
                self.half_angle, self.model,
            )  # fmt: skip
            self.faults["outlier"] += outliers
            return fit
        # The fit sees the readings whose echoes lie within 2h of the focus (it weighs those
        # within 1.5h) and returns the echoes of all of them from the fitted wall: only these
        # readings' echo points are updated (the others keep theirs).
        around = np.flatnonzero(np.hypot(*(self.points - focus).T) < 2.0 * cfg.bandwidth)
        fit_ranges = _LocalFit.fit_ranges_compiled if self.compiled else _LocalFit.fit_ranges
        fit = fit_ranges(
            self.faces[around], self.axes[around], self.ranges[around], self.points[around], focus,
            cfg, angle, self.half_angle, self.model,
        )  # fmt: skip
        if fit is None:
            return None
        pred, pts = fit.echoes
        ok = np.isfinite(pred)
        idx = around[ok]
        self.points[idx] = pts[ok]
        res = np.abs(self.ranges[idx] - pred[ok])
        near = np.hypot(*(self.points[idx] - focus).T) < cfg.bandwidth
        gate = max(cfg.gate, 5.0 * fit.sigma)
        out = idx[near & (res > gate) & ~self.flagged[idx]]
        self.faults["outlier"] += len(out)
        self.flagged[out] = True
        return fit

    def _focus(self, origin: Array, direction: Array) -> Array | None:
        """Return the wall points' own guess of where the query ray meets the wall: the mean of
        the points nearest to the ray (not the last fit's hit, which may be far off)."""
        if self.compiled:
            from polishbot.sensing._fit_kernel import focus_kernel

            k = max(3, self.config.min_points)
            ox, oy, dx, dy = float(origin[0]), float(origin[1]), float(direction[0]), float(direction[1])
            ahead, fx, fy = focus_kernel(self.points, self.flagged, ox, oy, dx, dy, k)
            return np.array((fx, fy)) if ahead else None
        p = self.points[~self.flagged] if (~self.flagged).any() else self.points
        if len(p) == 0:
            return None
        w = p - origin
        along = w @ direction
        perp = np.abs(w[:, 0] * direction[1] - w[:, 1] * direction[0])
        ok = along > 0
        if not ok.any():
            return None
        score = np.where(ok, perp, np.inf)
        near = np.argsort(score, kind="stable")[: max(3, self.config.min_points)]
        return p[near].mean(axis=0)  # type: ignore[no-any-return]

    # -- queries ---------------------------------------------------------------------------
    def estimate(self, origin: Any, direction: Any) -> WallEstimate:
        """Return the wall estimate where the ray origin + t·direction meets the wall."""
        ox, oy = float(origin[0]), float(origin[1])
        dx, dy = float(direction[0]), float(direction[1])
        norm = math.sqrt(dx * dx + dy * dy)  # not hypot: CPython's own, which a kernel cannot repeat
        if not (math.isfinite(ox + oy) and 0.0 < norm < math.inf):
            bad = ("origin", origin) if not math.isfinite(ox + oy) else ("direction", direction)
            raise ParameterError(bad[0], bad[1], "must be finite, and the direction not zero")
        dx, dy = dx / norm, dy / norm
        ray = (ox, oy, dx, dy)
        stale = self.now - self.last_accept > self.config.stale_after
        refit = False
        if len(self._buf) >= self.config.min_points and (self._dirty or self.model is None):
            refit = True
            o, d = np.array((ox, oy)), np.array((dx, dy))
            focus = self._focus(o, d)
            fit = self._fit(focus) if focus is not None else None
            if fit is None and self.model is not None:
                self._failed()
            if focus is not None and fit is not None:
                # Refit once around the fit's own hit, which is closer to the query's.
                hit = fit.hit(ray)
                if hit is not None:
                    # Not math.dist: CPython's own, which the compiled estimator cannot repeat.
                    ex, ey = float(hit[0]) - float(focus[0]), float(hit[1]) - float(focus[1])
                    if math.sqrt(ex * ex + ey * ey) > 0.25 * self.config.bandwidth:
                        self.model = fit
                        fit = self._fit(hit) or fit
                self.model = fit
                self.gamma_hint = fit.gamma_at_s(float(fit.origin[0]), float(fit.origin[1]))
                self._dirty = False
                self._new = 0
        faults = dict(self.faults)
        if self.model is None:
            return WallEstimate(
                False,
                (math.nan, math.nan),
                math.nan,
                math.nan,
                0.0,
                math.inf,
                math.inf,
                0.0,
                stale,
                len(self._buf),
                faults,
            )
        if stale and self.last is not None:
            # Hold the last estimate; its uncertainty grows with the time without echoes.
            age = self.now - self.last_accept - self.config.stale_after
            held = self.last
            sig_g = held.sigma_gamma + self.config.gamma_growth * age
            sig_d = held.sigma_distance + self.config.distance_growth * age
            return WallEstimate(
                True, held.point, held.distance, held.gamma, held.curvature, sig_g, sig_d,
                1.0 / (1.0 + (sig_g / self.config.gamma_ref) ** 2), True, len(self._buf), faults,
            )  # fmt: skip
        est = self.model.estimate(ray, self, stale, faults)
        usable = (
            est.sigma_gamma <= self.config.max_sigma_gamma  # False for NaN too
            and math.isfinite(est.gamma + est.point[0] + est.point[1])
            and not math.isnan(est.sigma_distance)
        )
        if not usable:
            # Too uncertain (e.g. while warming up) or numerically broken: reported, not valid.
            est = replace(est, valid=False)
        if est.valid:  # usable and not an extrapolation: the one a stale spell may hold
            self._bad = 0
            self.last = est
        elif refit:
            # A refit that leaves the query unanswered — too uncertain, or beyond the echoes it
            # rests on (a fit left behind while the query moved on) — counts as failed.
            self._failed()
        return est

    def _failed(self) -> None:
        """Count a failed or too uncertain refit; after a few in a row, forget the fit (a fit
        locked onto a wrong wall would otherwise place every echo wrong and never recover) and
        start again from the echoes straight along the beams' axes."""
        self._bad += 1
        if self._bad >= RESTART_AFTER:
            self._bad = 0
            self.model = None
            self.gamma_hint = None
            self.points[:] = self.faces + self.ranges[:, None] * self.axes
            self.flagged[:] = False
            self._dirty = True
            self.faults["restart"] += 1


class _Readings:
    """The estimator's window of readings in preallocated arrays: rows lo..hi are live; new
    readings go in at hi, old ones leave at lo (or, if they were not taken in delivery order,
    by compaction)."""

    def __init__(self, capacity: int) -> None:
        self.faces = np.empty((capacity, 2))
        self.axes = np.empty((capacity, 2))
        self.ranges = np.empty(capacity)
        self.times = np.empty(capacity)
        self.points = np.empty((capacity, 2))
        self.flagged = np.zeros(capacity, dtype=bool)
        self.lo = self.hi = 0
        self.in_order = True  # times non-decreasing over lo..hi

    def __len__(self) -> int:
        return self.hi - self.lo

    def view(self, a: npt.NDArray[Any]) -> npt.NDArray[Any]:
        return a[self.lo : self.hi]

    _NAMES = ("faces", "axes", "ranges", "times", "points", "flagged")

    def _columns(self) -> tuple[npt.NDArray[Any], ...]:
        return tuple(getattr(self, name) for name in self._NAMES)

    def append(self, new: list[Reading]) -> None:
        k = len(new)
        if self.hi + k > len(self.ranges):
            n = self.hi - self.lo
            size = max(len(self.ranges), 2 * (n + k))
            for name, col in zip(self._NAMES, self._columns(), strict=True):
                fresh = np.zeros((size, *col.shape[1:]), dtype=col.dtype)
                fresh[:n] = col[self.lo : self.hi]
                setattr(self, name, fresh)
            self.lo, self.hi = 0, n
        i, j = self.hi, self.hi + k
        last = self.times[i - 1] if i > self.lo else -math.inf
        for m, r in enumerate(new):
            assert r.range is not None
            self.faces[i + m] = r.face
            self.axes[i + m] = r.axis
            self.ranges[i + m] = r.range
            self.times[i + m] = r.t
            if r.t < last:
                self.in_order = False
            last = r.t
        self.points[i:j] = self.faces[i:j] + self.ranges[i:j, None] * self.axes[i:j]
        self.flagged[i:j] = False
        self.hi = j

    def trim(self, cutoff: float, most: int) -> None:
        """Keep the readings taken at or after ``cutoff`` [s], at most the newest ``most``."""
        n = self.hi - self.lo
        if self.in_order:
            old = int(np.searchsorted(self.times[self.lo : self.hi], cutoff, side="left"))
            self.lo += max(old, n - most, 0)
            return
        keep = self.times[self.lo : self.hi] >= cutoff
        if keep.sum() > most:
            keep &= np.arange(n) >= n - most
        if not keep.all():
            m = int(keep.sum())
            for col in self._columns():
                col[self.lo : self.lo + m] = col[self.lo : self.hi][keep]
            self.hi = self.lo + m
            t = self.times[self.lo : self.hi]
            self.in_order = bool(np.all(t[1:] >= t[:-1]))


class _LocalFit:
    """v = c0 + c1 u + c2 u² + c3 u³ in a frame at ``origin`` turned by ``angle``, with the
    coefficients' covariance; the terms the data do not support are held at 0."""

    def __init__(self, origin: Array, angle: float, coef: Array, cov: Array, sigma: float, n: int) -> None:
        self.origin = origin
        self.angle = angle
        self.coef = coef
        self.cov = cov
        self.sigma = sigma
        self.n = n
        #: The span of the echoes that carry weight in the fit, along its frame's u [m].
        self.u_lo, self.u_hi = -math.inf, math.inf
        #: (predicted range, echo point) of each reading the fit was given (set by the fit).
        self.echoes: tuple[Array, Array] = (np.empty(0), np.empty((0, 2)))
        self.freeze()

    def _turn(self) -> Array:
        """Return R with (u, v) = (p − origin) @ R: the frame's axes as columns."""
        c, s = math.cos(self.angle), math.sin(self.angle)
        return np.array([[c, -s], [s, c]])

    def local(self, p: Array) -> Array:
        """Return world points (..., 2) [m] in the fit's frame (u along, v across)."""
        return (p - self.origin) @ self._turn()

    def world(self, uv: Array) -> Array:
        """Return points of the fit's frame (..., 2) in the world [m]."""
        return self.origin + uv @ self._turn().T

    def _rot(self, d: Array) -> Array:
        """Return world directions (..., 2) in the fit's frame."""
        return d @ self._turn()

    def height(self, u: Array) -> Array:
        """Return v(u) [m]."""
        c0, c1, c2, c3 = self.coef.tolist()
        return c0 + u * (c1 + u * (c2 + u * c3))  # type: ignore[no-any-return]

    def gamma_at_s(self, x: float, y: float, reach: float = math.inf) -> float:
        """Return :meth:`gamma_at` of the point (x, y) in plain floats (numpy's 2×2 product and
        ``arctan`` differ from them in the last bit; a compiled kernel repeats these)."""
        _, c1, c2, c3 = self.coef.tolist()
        return gamma_at_point(
            float(self.origin[0]), float(self.origin[1]), self.angle, c1, c2, c3, x, y, reach
        )

    def gamma_at(self, p: Array, reach: float = math.inf) -> Array:
        """Return γ of the fit at the u of p, with u clipped to ±reach (no wild extrapolation)."""
        _, c1, c2, c3 = self.coef.tolist()
        u = np.clip(self.local(p)[..., 0], -reach, reach)
        return self.angle + np.arctan(c1 + u * (2.0 * c2 + 3.0 * c3 * u))  # type: ignore[no-any-return]

    def _predict_local(
        self, f: Array, a: Array, half_angle: float, jacobian: bool = True
    ) -> tuple[Array, Array, Array]:
        """Return (range, u of the echo, Jacobian (n, 4) of the range in the coefficients; empty
        unless ``jacobian``) for faces f and beam axes a in the fit's frame.

        The echo is the wall point nearest to the face inside the beam: the foot of a
        perpendicular if it lies in the cone, else the nearer hit of the cone's two edge rays;
        NaN where the beam misses the wall. Each reading's Jacobian row is [1, u, u², u³] times a
        factor: the foot's (v − fv)/h, or 1/(e_v − v'(u) e_u) for an edge hit.
        """
        c0, c1, c2, c3 = self.coef.tolist()
        fu, fv = f[:, 0], f[:, 1]
        cos_a = math.cos(half_angle)
        # Perpendicular foot: minimize (u − fu)² + (v(u) − fv)²; on a line in closed form, else
        # by Newton from the foot on the tangent at u = fu, until no foot moves by more than
        # 1e-13 m (two or three steps).
        curved = c2 != 0.0 or c3 != 0.0
        u = (fu + c1 * (fv - c0)) / (1.0 + c1 * c1) if not curved else fu.copy()
        for _ in range(6 if curved else 0):
            dv = c0 + u * (c1 + u * (c2 + u * c3)) - fv
            sl = c1 + u * (2.0 * c2 + 3.0 * c3 * u)
            dg = 1.0 + sl * sl + dv * (2.0 * c2 + 6.0 * c3 * u)
            step = ((u - fu) + dv * sl) / np.where(np.abs(dg) > 1e-9, dg, 1e-9)
            u -= step
            if not np.fmax.reduce(np.abs(step), initial=0.0) > 1e-13:  # NaN feet are left behind
                break
        wu, wv = u - fu, c0 + u * (c1 + u * (c2 + u * c3)) - fv
        h_foot = np.hypot(wu, wv)
        in_cone = (wu * a[:, 0] + wv * a[:, 1]) >= cos_a * h_foot
        best = np.where(in_cone, h_foot, np.inf)
        best_u = np.where(in_cone, u, np.nan)
        if jacobian:
            mult = np.where(in_cone, wv / np.maximum(h_foot, 1e-12), 0.0)
            div = np.ones_like(u)
        s = math.sin(half_angle)
        # The cone's two edge rays: fv + t ev = v(fu + t eu), a cubic in t whose coefficients
        # are v's Taylor terms at fu: (v(fu) − fv) + (v'(fu) eu − ev) t + v''(fu)/2 eu² t² +
        # c3 eu³ t³. Its smallest positive root: the quadratic's, then Newton on the cubic.
        qc = c0 + fu * (c1 + fu * (c2 + fu * c3)) - fv
        d1 = c1 + fu * (2.0 * c2 + 3.0 * c3 * fu)
        d2 = c2 + 3.0 * c3 * fu
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            for sgn in (1.0, -1.0):
                eu = cos_a * a[:, 0] - sgn * s * a[:, 1]
                ev = sgn * s * a[:, 0] + cos_a * a[:, 1]
                qb = d1 * eu - ev
                t = _smallest_positive_root(d2 * eu * eu, qb, qc) if curved else _positive_root(qb, qc)
                if c3 != 0.0:
                    qa, q3 = d2 * eu * eu, c3 * eu * eu * eu
                    for _ in range(3):
                        t = t - (qc + t * (qb + t * (qa + t * q3))) / (qb + t * (2.0 * qa + 3.0 * q3 * t))
                    t[~(t > 1e-9)] = np.inf  # also NaN: no root found
                better = t < best  # False where t is inf (no hit)
                if not better.any():
                    continue
                uh = fu + t * eu
                best = np.where(better, t, best)
                best_u = np.where(better, uh, best_u)
                if jacobian:
                    den = ev - (c1 + uh * (2.0 * c2 + 3.0 * c3 * uh)) * eu
                    mult = np.where(better, 1.0, mult)
                    div = np.where(better, np.where(np.abs(den) > 1e-9, den, 1e-9), div)
        best = np.where(np.isfinite(best), best, np.nan)
        if not jacobian:
            return best, best_u, np.empty((0, 4))
        uj = np.where(np.isfinite(best_u), best_u, 0.0)
        jac = np.empty((len(uj), 4))
        jac[:, 0] = mult / div
        jac[:, 1] = uj * jac[:, 0]
        jac[:, 2] = uj * jac[:, 1]
        jac[:, 3] = uj * jac[:, 2]
        if not np.isfinite(jac).all():  # a wall far out of reach: no gradient there
            jac = np.nan_to_num(jac, nan=0.0, posinf=0.0, neginf=0.0)
        return best, best_u, jac

    @classmethod
    def fit_ranges(
        cls,
        faces: Array,
        axes: Array,
        ranges: Array,
        points: Array,
        focus: Array,
        cfg: EstimatorConfig,
        angle: float | None,
        half_angle: float,
        init: _LocalFit | None = None,
    ) -> _LocalFit | None:
        """Fit the wall to the ranges of the readings whose echoes fall near ``focus``, by
        Gauss-Newton on the predicted ranges, with tricube weights of the echo's distance to
        the focus and Huber weights of the range residuals; started from ``init`` (the last
        fit) where given. The polynomial's order is as high as the echoes allow (a cubic where
        they reach h/2 to both sides of the focus, a parabola where they spread over 20 mm) and
        then lowered while its top term is not significant. The fit's ``echoes`` are (range,
        point) of every reading passed, predicted from the fitted wall (NaN where its beam
        misses it)."""
        h = cfg.bandwidth
        near = np.hypot(points[:, 0] - focus[0], points[:, 1] - focus[1]) < 1.5 * h
        if near.sum() < cfg.min_points:
            return None
        r_w = ranges[near]
        if angle is None and (angle := _principal_angle(points, focus, cfg)) is None:
            return None  # (counted by a square root there, by hypot here: a point may sit on the edge)
        model = cls(focus.copy(), float(angle), np.zeros(4), np.zeros((4, 4)), cfg.noise_std, int(near.sum()))
        all_f, all_a = model.local(faces), model._rot(axes)
        # Start: the line through the focus along the frame (c = 0); orient the frame so that the
        # sensors are on the right of the tangent (at −v): turning it by π negates both axes.
        if np.mean(all_f[near, 1]) > 0.0:
            model.angle += math.pi
            all_f, all_a = -all_f, -all_a
        loc_f, loc_a = all_f[near], all_a[near]
        top = _top_order(cfg)
        if init is not None:
            model.coef = init.coefficients_in(model, h)
            model.coef[top + 1 :] = 0.0
        sigma = cfg.noise_std
        w = np.ones(len(r_w))
        order = 1
        for _ in range(cfg.iterations + (0 if init is not None else COLD_START_EXTRA)):
            pred, u, jac = model._predict_local(loc_f, loc_a, half_angle)
            ok = np.isfinite(pred)
            if ok.sum() < cfg.min_points:
                return None
            p_u = np.where(ok, u, 0.0)
            kern_d = np.abs(p_u) / h
            kern = np.where(ok & (kern_d < 1.0), (1.0 - kern_d**3) ** 3, 0.0)
            res = np.where(ok, r_w - pred, 0.0)
            core = kern > 0.3
            if core.sum() >= 3:
                sigma = max(cfg.noise_std, _median(np.abs(res[core])) * 1.4826)
            k = cfg.huber * sigma
            ar = np.abs(res)
            w = kern * np.where(ar <= k, 1.0, k / np.maximum(ar, 1e-300))
            w = np.where(ar > max(cfg.gate, 5.0 * sigma), 0.0, w)
            n_w = np.count_nonzero(w)
            if n_w < cfg.min_points:
                return None
            held = p_u[w > 0]
            # A cubic only where the echoes reach h/2 to both sides of the focus (at the edge of
            # its data a cubic's slope is far noisier than a parabola's); a parabola where they
            # spread over 20 mm.
            if top >= 3 and n_w >= 12 and min(-float(held.min()), float(held.max())) > cfg.cubic_reach * h:
                order = 3
            elif top >= 2 and n_w >= 8 and float(np.ptp(held)) > 0.02:
                order = 2
            else:
                order = 1
            model.coef[order + 1 :] = 0.0
            jw = jac[:, : order + 1] * w[:, None]
            step = np.linalg.solve(jw.T @ jac[:, : order + 1] + _RIDGE[order], jw.T @ res)
            model.coef[: order + 1] += step
            if abs(step[0]) < 1e-7 and abs(step[1]) < 1e-6 and (order < 2 or abs(step[2]) < 1e-4):
                break
        # One evaluation at the final coefficients over every reading passed: the covariance
        # (from the weighed ones) and the echoes that the caller places from this wall.
        pred_all, u_all, jac_all = model._predict_local(all_f, all_a, half_angle)
        pred, jac = pred_all[near], jac_all[near]
        ok = np.isfinite(pred)
        w_ok = np.where(ok, w, 0.0)
        normal = (jac * w_ok[:, None]).T @ jac
        model.sigma = sigma
        model.n = int(np.count_nonzero(w))
        support = p_u[w > 0]
        model.u_lo, model.u_hi = float(support.min()), float(support.max())
        # Lower the order while the top term is not significant (its σ from the model of that
        # order); then one Gauss-Newton step of the lower model from the higher one.
        kept = order
        sub = normal[: kept + 1, : kept + 1] + _RIDGE[kept]
        cov_sub = sigma * sigma * np.linalg.inv(sub)
        while kept >= 2:
            z = cfg.curvature_significance if kept == 2 else cfg.cubic_significance
            if abs(model.coef[kept]) >= z * math.sqrt(max(cov_sub[kept, kept], 0.0)):
                break
            kept -= 1
            sub = normal[: kept + 1, : kept + 1] + _RIDGE[kept]
            cov_sub = sigma * sigma * np.linalg.inv(sub)
        if kept < order:
            res = np.where(ok, r_w - pred, 0.0)
            # Remove the dropped terms: their effect on the ranges is jac[:, dropped]·c[dropped].
            res = res + jac[:, kept + 1 : order + 1] @ model.coef[kept + 1 : order + 1]
            step = np.linalg.solve(sub, (jac[:, : kept + 1] * w_ok[:, None]).T @ res)
            model.coef[kept + 1 :] = 0.0
            model.coef[: kept + 1] += step
            pred_all, u_all, _ = model._predict_local(all_f, all_a, half_angle, jacobian=False)
        cov = np.zeros((4, 4))
        cov[: kept + 1, : kept + 1] = cov_sub
        model.cov = cov
        model.echoes = (pred_all, model.world(np.stack([u_all, model.height(u_all)], axis=-1)))
        model.freeze()
        return model

    @classmethod
    def fit_ranges_compiled(
        cls,
        faces: Array,
        axes: Array,
        ranges: Array,
        points: Array,
        focus: Array,
        cfg: EstimatorConfig,
        angle: float | None,
        half_angle: float,
        init: _LocalFit | None = None,
    ) -> _LocalFit | None:
        """:meth:`fit_ranges` compiled (:mod:`polishbot.sensing._fit_kernel`): the same fit to
        round-off, several times faster; that method is its reference."""
        from polishbot.sensing._fit_kernel import fit_ranges_kernel

        if angle is None and (angle := _principal_angle(points, focus, cfg)) is None:
            return None
        n = len(ranges)
        coef, cov, pred, echoes = np.empty(4), np.empty((4, 4)), np.empty(n), np.empty((n, 2))
        fitted, angle, sigma, n_w, u_lo, u_hi = fit_ranges_kernel(
            faces, axes, ranges, points, float(focus[0]), float(focus[1]), angle, float(half_angle),
            *_kernel_settings(cfg, init), coef, cov, pred, echoes,
        )  # fmt: skip
        if not fitted:
            return None
        model = cls(focus.copy(), angle, coef, cov, sigma, n_w)
        model.u_lo, model.u_hi = u_lo, u_hi
        model.echoes = (pred, echoes)
        return model

    @classmethod
    def refit_window_compiled(
        cls,
        faces: Array,
        axes: Array,
        ranges: Array,
        points: Array,
        flagged: npt.NDArray[np.bool_],
        focus: Array,
        cfg: EstimatorConfig,
        angle: float | None,
        half_angle: float,
        init: _LocalFit | None = None,
    ) -> tuple[_LocalFit | None, int]:
        """Return (the fit, the readings newly flagged) of :meth:`WallEstimator._fit` over the
        whole window, compiled: the echo points of the readings near the focus are moved onto
        the fitted wall and the outliers among them flagged, in place. (The fit's ``echoes``
        are not kept: the window's points hold them.)"""
        from polishbot.sensing._fit_kernel import refit_window_kernel

        if angle is None and (angle := _principal_angle(points, focus, cfg)) is None:
            return None, 0
        coef, cov = np.empty(4), np.empty((4, 4))
        fitted, angle, sigma, n_w, u_lo, u_hi, outliers = refit_window_kernel(
            faces, axes, ranges, points, flagged, float(focus[0]), float(focus[1]), angle,
            float(half_angle), *_kernel_settings(cfg, init), coef, cov,
        )  # fmt: skip
        if not fitted:
            return None, 0
        model = cls(focus.copy(), angle, coef, cov, sigma, n_w)
        model.u_lo, model.u_hi = u_lo, u_hi
        return model, outliers

    def coefficients_in(self, other: _LocalFit, reach: float) -> Array:
        """Return this wall's coefficients in ``other``'s frame, through four of its points
        near ``other``'s origin (exact when the frames differ by a shift and a small turn and the
        wall is at most a parabola)."""
        # Plain floats: the points at u0 + (−1/2, −1/6, 1/6, 1/2)·reach, u0 the other origin's u
        # here, taken into the other frame; then the cubic through them (divided differences).
        ca, sa = math.cos(self.angle), math.sin(self.angle)
        cb, sb = math.cos(other.angle), math.sin(other.angle)
        ox, oy = self.origin.tolist()
        px, py = other.origin.tolist()
        u0 = ca * (px - ox) + sa * (py - oy)
        c0, c1, c2, c3 = self.coef.tolist()
        us, vs = [], []
        for frac in (-0.5, -1.0 / 6.0, 1.0 / 6.0, 0.5):
            u = u0 + frac * reach
            v = c0 + u * (c1 + u * (c2 + u * c3))
            wx, wy = ox + ca * u - sa * v - px, oy + sa * u + ca * v - py
            us.append(cb * wx + sb * wy)
            vs.append(-sb * wx + cb * wy)
        try:
            d = list(vs)
            for level in range(1, 4):  # Newton's divided differences, in place
                for i in range(3, level - 1, -1):
                    d[i] = (d[i] - d[i - 1]) / (us[i] - us[i - level])
        except ZeroDivisionError:
            return np.zeros(4)
        # v = d0 + d1 (u − u0') + d2 (u − u0')(u − u1') + d3 (u − u0')(u − u1')(u − u2'): to monomials.
        poly = [d[3]]
        for i in (2, 1, 0):  # Horner on the Newton form: poly ← poly·(u − us[i]) + d[i]
            shifted = [0.0, *poly]
            for j in range(len(poly)):
                shifted[j] -= us[i] * poly[j]
            shifted[0] += d[i]
            poly = shifted
        return np.array(poly)

    def freeze(self) -> None:
        """Cache the fit as plain floats for the queries at the control rate (call once the
        coefficients and covariance are final)."""
        c0, c1, c2, c3 = self.coef.tolist()
        self._c: tuple[float, float, float, float] = (c0, c1, c2, c3)
        cv = self.cov.tolist()
        #: The covariance's upper triangle: C00, C01, C02, C03, C11, C12, C13, C22, C23, C33.
        self._cov: tuple[float, ...] = tuple(cv[i][j] for i in range(4) for j in range(i, 4))
        x0, y0 = self.origin.tolist()
        self._frame: tuple[float, float, float, float] = (x0, y0, math.cos(self.angle), math.sin(self.angle))

    def _ray(self, ray: tuple[float, float, float, float]) -> tuple[float, float]:
        """Return (u of the ray's first hit on the wall, ray parameter t; NaN if none) for the
        ray (origin x, y, unit direction x, y)."""
        return ray_hit(*self._frame, *self._c, *ray)

    def _world_point(self, u: float) -> tuple[float, float]:
        return world_point(*self._frame, *self._c, u)

    def hit(self, ray: tuple[float, float, float, float]) -> Array | None:
        u, t_hit = self._ray(ray)
        if math.isnan(t_hit):
            return None
        return np.array(self._world_point(u))

    def estimate(
        self, ray: tuple[float, float, float, float], est: WallEstimator, stale: bool, faults: dict[str, int]
    ) -> WallEstimate:
        # Plain floats: this runs at the control rate.
        cfg = est.config
        u, t_hit = self._ray(ray)
        _, c1, c2, c3 = self._c
        px, py = self._world_point(u)
        c00, c01, c02, c03, c11, c12, c13, c22, c23, c33 = self._cov
        gamma, k, sig_g, sig_d = answer_at(
            self.angle, c1, c2, c3, c00, c01, c02, c03, c11, c12, c13, c22, c23, c33, u
        )
        curvature = (2.0 * c2 + 6.0 * c3 * u) / k**1.5
        if stale:
            age = est.now - est.last_accept - cfg.stale_after
            sig_g += cfg.gamma_growth * age
            sig_d += cfg.distance_growth * age
        dist = math.hypot(px - ray[0], py - ray[1]) if math.isnan(t_hit) else t_hit
        conf = 1.0 / (1.0 + (sig_g / cfg.gamma_ref) ** 2)
        # How far the query lies beyond the echoes the fit rests on: a polynomial extrapolated
        # past its data is not evidence of the wall there.
        extrap = max(self.u_lo - u, u - self.u_hi, 0.0)
        return WallEstimate(
            extrap <= cfg.max_extrapolation, (px, py), dist, gamma, curvature, sig_g, sig_d, conf, stale,
            len(est._buf), faults, extrap,
        )  # fmt: skip


def _principal_angle(points: Array, focus: Array, cfg: EstimatorConfig) -> float | None:
    """Return the direction of the echoes within 1.5h of the focus (their principal axis) [rad],
    the fit's frame without a previous fit or a hint; None if they are too few to fit."""
    pts = np.ascontiguousarray(points, dtype=np.float64)
    angle = principal_angle(pts, float(focus[0]), float(focus[1]), 1.5 * cfg.bandwidth, cfg.min_points)
    return None if math.isnan(angle) else angle


@register_jitable
def principal_angle(points: Array, fx: float, fy: float, reach: float, min_points: int) -> float:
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


def _kernel_settings(
    cfg: EstimatorConfig, init: _LocalFit | None
) -> tuple[bool, Array, Array, Array, int, int, int]:
    """Return the compiled fit's arguments from the settings and the previous fit: (has_init,
    its frame (x, y, angle), its coefficients, the float settings, min_points, the iterations,
    the highest order)."""
    if init is not None:
        frame, init_coef = np.array((*init.origin.tolist(), init.angle)), init.coef
    else:
        frame, init_coef = np.zeros(3), np.zeros(4)
    settings = np.array(
        (cfg.noise_std, cfg.bandwidth, cfg.huber, cfg.gate, cfg.curvature_significance,
         cfg.cubic_significance, cfg.cubic_reach)
    )  # fmt: skip
    iterations = cfg.iterations + (0 if init is not None else COLD_START_EXTRA)
    return init is not None, frame, init_coef, settings, cfg.min_points, iterations, _top_order(cfg)


def _top_order(cfg: EstimatorConfig) -> int:
    """Return the highest order of the wall's polynomial the settings allow."""
    return 3 if cfg.cubic and cfg.quadratic else (2 if cfg.quadratic else 1)


def _smallest_positive_root(a: Array, b: Array, c: Array) -> Array:
    """Return, per entry, the smallest t > 1e-9 with a t² + b t + c = 0 (inf if none); call it
    under ``np.errstate(divide="ignore", invalid="ignore")``.

    The roots are q/a and c/q with q = −(b + sign(b)·√disc)/2, the stable pair: as a → 0 the
    second tends to the line's root −c/b and the first runs off to infinity, so roots beyond
    1 km (no sensor reaches that far) are dropped rather than the case treated apart.
    """
    q = -0.5 * (b + np.copysign(np.sqrt(b * b - 4.0 * a * c), b))  # NaN: no real root
    r1 = q / a
    r2 = c / q
    r1[~((r1 > 1e-9) & (r1 < 1e3))] = np.inf
    r2[~(r2 > 1e-9)] = np.inf
    return np.minimum(r1, r2)


def _median(x: Array) -> float:
    """Return the median of a non-empty 1-D array (as numpy's, without its overhead)."""
    n = len(x)
    k = n // 2
    if n % 2:
        return float(np.partition(x, k)[k])
    part = np.partition(x, (k - 1, k))
    return 0.5 * (float(part[k - 1]) + float(part[k]))


def _positive_root(b: Array, c: Array) -> Array:
    """Return, per entry, t = −c/b where it exceeds 1e-9 (inf elsewhere): the line's case; call
    it under ``np.errstate(divide="ignore", invalid="ignore")``."""
    t = -c / b
    t[~(t > 1e-9)] = np.inf
    return t


def _quadratic_roots(a: float, b: float, c: float) -> list[float]:
    n, r0, r1 = quadratic_roots(a, b, c)
    return [r0, r1][:n]


# The fit's queries on plain floats, one source: the interpreter runs them for the class (the
# reference), numba compiles them into the loop's estimator (polishbot.sensing._estimator_kernel).


@register_jitable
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


@register_jitable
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


@register_jitable
def ray_hit(
    x0: float, y0: float, ca: float, sa: float, c0: float, c1: float, c2: float, c3: float,
    ox: float, oy: float, dx: float, dy: float,
) -> tuple[float, float]:  # fmt: skip
    """Return (u of the first hit on the wall v = c0 + c1 u + c2 u² + c3 u³, in the frame at
    (x0, y0) turned by (cos, sin) = (ca, sa), of the ray (ox, oy) + t·(dx, dy), and its t; NaN if
    none): _LocalFit._ray."""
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


@register_jitable
def world_point(
    x0: float, y0: float, ca: float, sa: float, c0: float, c1: float, c2: float, c3: float, u: float
) -> tuple[float, float]:
    """Return the wall's point at u of the fit's frame, in the world [m]."""
    v = c0 + u * (c1 + u * (c2 + u * c3))
    return x0 + ca * u - sa * v, y0 + sa * u + ca * v


@register_jitable
def gamma_at_point(
    x0: float, y0: float, angle: float, c1: float, c2: float, c3: float, x: float, y: float, reach: float
) -> float:
    """Return the fit's γ at the u of (x, y), u clipped to ±reach: _LocalFit.gamma_at_s."""
    c, s = math.cos(angle), math.sin(angle)
    u = (x - x0) * c + (y - y0) * s
    u = min(max(u, -reach), reach)
    return angle + math.atan(c1 + u * (2.0 * c2 + 3.0 * c3 * u))


@register_jitable
def answer_at(
    angle: float, c1: float, c2: float, c3: float, c00: float, c01: float, c02: float, c03: float,
    c11: float, c12: float, c13: float, c22: float, c23: float, c33: float, u: float,
) -> tuple[float, float, float, float]:  # fmt: skip
    """Return the fit's γ at u, 1 + slope², and the σ of γ and of the wall's height there, from
    the coefficients' covariance (its upper triangle): _LocalFit.estimate's arithmetic."""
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
