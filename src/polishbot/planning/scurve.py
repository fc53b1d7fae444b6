"""Time-optimal jerk-limited (S-curve) feed profiles for one motion section (Sec. 3, Fig. 5).

A section of length L is travelled from speed v0 to speed vf, starting and ending at zero
acceleration, forward only, under |v| <= vmax, |a| <= amax and |j| <= jmax. The profile has the
seven phases of Fig. 5::

    T1  jerk +j   acceleration rises        T5  jerk −j   deceleration builds
    T2  jerk 0    constant acceleration     T6  jerk 0    constant deceleration
    T3  jerk −j   acceleration falls        T7  jerk +j   deceleration falls
    T4  jerk 0    cruise at the peak speed vp

Why this is time-optimal: the peak speed vp >= max(v0, vf) is reached at zero acceleration, the
ramps v0 → vp and vp → vf are each time-optimal (a triangular acceleration pulse when the
speed change Δv < amax²/jmax, a trapezoidal one otherwise), and the total time
T(vp) = T_up + T_down + (L − D_up − D_down)/vp decreases with vp (see docs/planning.md). So the
optimum takes the largest vp with D_up(vp) + D_down(vp) <= L, capped at vmax. Each ramp's
acceleration pulse is symmetric, so its mean speed is the mean of its end speeds:
D = (v_start + v_end)/2 · T_ramp. D_up + D_down is continuous and increasing in vp; it is solved
for vp by a safeguarded Newton iteration on the piece where the ramp shapes are fixed (the
pieces are split at vp = v0 + amax²/jmax and vp = vf + amax²/jmax), to machine precision.

Tolerances: final position within 1e-12 m relative to L; limits hold to 1e-12 relative.
"""

from __future__ import annotations

import math
import sys
from dataclasses import FrozenInstanceError
from typing import Any

import numpy as np
import numpy.typing as npt
from numba import njit, types
from numba.extending import register_jitable

from polishbot._closed import closed
from polishbot._validate import finite_scalar
from polishbot.errors import ParameterError, PolishbotError

__all__ = [
    "InfeasibleProfileError",
    "SCurveProfile",
    "min_ramp_distance",
    "plan_scurve",
    "plan_trapezoid",
    "reachable_speed",
]

Array = npt.NDArray[np.float64]

#: Relative tolerance of the speed solve (and of the feasibility comparisons).
SOLVE_RTOL = 1e-14
#: Jerk signs of the seven phases, in units of jmax.
JERK_SIGNS = (1.0, 0.0, -1.0, 0.0, -1.0, 0.0, 1.0)


class InfeasibleProfileError(PolishbotError, ValueError):
    """A section request no profile can meet.

    Attributes
    ----------
    condition:
        The binding condition, e.g. ``"vf_not_reachable"``, ``"v0_above_vmax"``.
    values:
        The quantities involved, SI.
    nearest_vf:
        The nearest final speed that is feasible within the distance [m/s], where one exists.
    """

    def __init__(
        self,
        condition: str,
        message: str,
        values: dict[str, float],
        nearest_vf: float | None = None,
    ) -> None:
        self.condition = condition
        self.values = values
        self.nearest_vf = nearest_vf
        hint = f"; nearest feasible vf = {nearest_vf:.9g} m/s" if nearest_vf is not None else ""
        super().__init__(f"{condition}: {message}{hint}")


@register_jitable
def _ramp_time(dv: float, amax: float, jmax: float) -> float:
    """Return the shortest time to change speed by dv >= 0 from and to zero acceleration [s]."""
    if dv * jmax < amax * amax:
        return 2.0 * math.sqrt(dv / jmax)
    return dv / amax + amax / jmax


@register_jitable
def min_ramp_distance(v_start: float, v_end: float, amax: float, jmax: float) -> float:
    """Return the distance of the time-optimal ramp from v_start to v_end at a = 0 on both ends [m].

    It is the shortest distance in which the speed can change from ``v_start`` to ``v_end``
    (both >= 0, m/s) under ``amax`` [m/s²] and ``jmax`` [m/s³]: the ramp's acceleration pulse
    is symmetric, so its mean speed is (v_start + v_end)/2.
    """
    return 0.5 * (v_start + v_end) * _ramp_time(abs(v_end - v_start), amax, jmax)


@register_jitable
def _cbrt(y: float) -> float:
    """Return the cube root of y >= 0 (within 1 ulp; 0, inf and NaN as they are).

    Written with IEEE arithmetic alone, branches as conditional expressions, so that the compiler
    vectorizes it in the batch's loops (libm's ``cbrt`` is a call it cannot), and the interpreter
    and the compiled code agree bit for bit. y is scaled by 2^−3k into [1, 8) (exactly), its root
    started by a cubic fit (1.8 % off), refined by two Halley steps (each cubes the error) and
    rounded by a Newton step.
    """
    # Scaled by 2^-e for e = 768, 384, ..., 3 where that leaves z >= 1, then by 2^e where that
    # leaves z < 8 (the powers are constants to the compiler; the root scales by 2^±e/3, exactly).
    z, scale = y, 1.0
    z, scale = (z * 2.0**-768, scale * 2.0**256) if z >= 2.0**768 else (z, scale)
    z, scale = (z * 2.0**-384, scale * 2.0**128) if z >= 2.0**384 else (z, scale)
    z, scale = (z * 2.0**-192, scale * 2.0**64) if z >= 2.0**192 else (z, scale)
    z, scale = (z * 2.0**-96, scale * 2.0**32) if z >= 2.0**96 else (z, scale)
    z, scale = (z * 2.0**-48, scale * 2.0**16) if z >= 2.0**48 else (z, scale)
    z, scale = (z * 2.0**-24, scale * 2.0**8) if z >= 2.0**24 else (z, scale)
    z, scale = (z * 2.0**-12, scale * 2.0**4) if z >= 2.0**12 else (z, scale)
    z, scale = (z * 2.0**-6, scale * 2.0**2) if z >= 2.0**6 else (z, scale)
    z, scale = (z * 2.0**-3, scale * 2.0**1) if z >= 2.0**3 else (z, scale)
    z, scale = (z * 2.0**768, scale * 2.0**-256) if z < 2.0**-765 else (z, scale)
    z, scale = (z * 2.0**384, scale * 2.0**-128) if z < 2.0**-381 else (z, scale)
    z, scale = (z * 2.0**192, scale * 2.0**-64) if z < 2.0**-189 else (z, scale)
    z, scale = (z * 2.0**96, scale * 2.0**-32) if z < 2.0**-93 else (z, scale)
    z, scale = (z * 2.0**48, scale * 2.0**-16) if z < 2.0**-45 else (z, scale)
    z, scale = (z * 2.0**24, scale * 2.0**-8) if z < 2.0**-21 else (z, scale)
    z, scale = (z * 2.0**12, scale * 2.0**-4) if z < 2.0**-9 else (z, scale)
    z, scale = (z * 2.0**6, scale * 2.0**-2) if z < 2.0**-3 else (z, scale)
    z, scale = (z * 2.0**3, scale * 2.0**-1) if z < 2.0**0 else (z, scale)
    r = 0.72148223 + z * (0.32888628 + z * (-0.03472374 + z * 0.00171362))
    r3 = r * r * r
    r = r * (r3 + 2.0 * z) / (2.0 * r3 + z)
    r3 = r * r * r
    r = r * (r3 + 2.0 * z) / (2.0 * r3 + z)
    r = r - (r * r * r - z) / (3.0 * r * r)  # a Newton step as a correction: rounds to 1 ulp
    return r * scale if 0.0 < y < math.inf else y


@register_jitable
def _cubic_root(p: float, q: float) -> float:
    """Return the real root of u³ + p u − q = 0 for p >= 0, q >= 0 (Cardano; one real root).

    Cardano's u = B − C, with B³ = q/2 + √(q²/4 + p³/27) and C = p/(3B), cancels where p
    dominates (it went negative for p = 1e-200, q = 1e-320); written as q / (B² + BC + C²),
    from B³ − C³ = q and BC = p/3, it has no difference to lose digits in.
    """
    # One return, the cases chosen by conditional expressions, as the batch's vector loop needs.
    disc = math.sqrt(0.25 * q * q + p * p * p / 27.0)
    big = _cbrt(q if p == 0.0 else 0.5 * q + disc)
    small = p / (3.0 * big) if big > 0.0 else 0.0
    den = big * big + p / 3.0 + small * small
    root = q / den if den > 0.0 else 0.0
    if p == 0.0:
        root = big
    elif big == 0.0:  # q and p so small that the sum underflows: the root is ~0
        root = 0.0
    return 0.0 if q <= 0.0 else root


@register_jitable
def _peak_newton_start(length: float, vh: float, vl: float, amax: float, jmax: float) -> float:
    """Return a start u0 >= the root of f(u) = 0 (see :func:`_solve_u`), from two lower bounds of f.

    The ramp time T(x) >= 2 sqrt(x/j) and T(x) >= x/a, so replacing T by either bound gives a
    function below f whose root (a cubic's or a quadratic's, in closed form) lies right of f's.
    """
    u_cubic = (
        _cubic_root(0.5 * (3.0 * vh + vl), 0.5 * length * math.sqrt(jmax))
        if not math.isinf(jmax)
        else math.inf
    )
    den = vh + math.sqrt(0.5 * (vh * vh + vl * vl) + amax * length)
    # den is 0 only at rest with a length whose product with amax underflows (5e-324 m)
    w = (amax * length - 0.5 * (vh * vh - vl * vl)) / den if den > 0.0 else 0.0
    return min(u_cubic, math.sqrt(max(w, 0.0)) * (1.0 + 1e-12))


@register_jitable
def _trapezoid_peak(length: float, vh: float, vl: float, amax: float, jmax: float) -> float:
    """Return the peak speed vp at which two trapezoidal ramps (vh ↔ vp, vl ↔ vp) cover the length.

    With both ramps trapezoidal, D(vp) is a quadratic in vp. Its root is the peak speed if it
    lies in that piece (vp − vh >= a²/j); otherwise the peak lies below the knee, since there the
    trapezoidal form is an upper bound of D (x/a + a/j >= 2 sqrt(x/j)) that equals D above it.
    """
    a_over_j = amax / jmax
    c = 0.5 * (vh + vl) * a_over_j - 0.5 * (vh * vh + vl * vl) / amax - length
    # The root's discriminant is >= (a/j − (vh + vl)/a)² + 4 L/a >= 0 but for rounding.
    return 0.5 * amax * (math.sqrt(max(a_over_j * a_over_j - 4.0 * c / amax, 0.0)) - a_over_j)


@register_jitable
def _newton_from(length: float, vh: float, vl: float, u_hi: float, amax: float, jmax: float) -> float:
    """Return the start of :func:`_solve_u`'s Newton iteration, where the peak lies below the
    knee of the ramp vh ↔ vp (see :func:`_trapezoid_peak`): u0 >= the root, u0² <= a²/j."""
    u = min(u_hi, _peak_newton_start(length, vh, vl, amax, jmax))
    return min(u, math.sqrt(amax * amax / jmax))


@register_jitable
def _newton_terms(amax: float, jmax: float) -> tuple[float, float, float]:
    """Return a²/j, a/j and 1/√j, the terms of :func:`_newton_step` fixed for a section."""
    return amax * amax / jmax, amax / jmax, 1.0 / math.sqrt(jmax)


@register_jitable
def _newton_step(
    u: float, length: float, vh: float, vl: float, amax: float, knee: float, a_over_j: float, rsj: float
) -> tuple[float, bool]:
    """Return one step of :func:`_solve_u`'s Newton iteration from u, and whether to go on
    (``knee`` = a²/j, ``a_over_j`` = a/j and ``rsj`` = 1/√j, of :func:`_newton_terms`).

    Below the knee (u² < a²/j, which the iteration keeps, u only falling) the ramp between vh
    and vp is triangular; the one between vl and vp is triangular or trapezoidal. The step is
    written without branches that a vector loop cannot predicate, so that the batch advances
    many rows' iterations at once (:func:`_plan_batch_kernel`) with the same operations as here.
    """
    xh = u * u
    xl = xh + (vh - vl)
    sl = math.sqrt(xl)
    triangular = xl < knee
    tl = 2.0 * sl * rsj if triangular else xl / amax + a_over_j
    dtl = 2.0 * rsj * (u / sl if sl > 0.0 else 1.0) if triangular else 2.0 * u / amax
    mean_l = 0.5 * (vh + vl + xh)
    f = (2.0 * vh + xh) * u * rsj + mean_l * tl - length
    df = (2.0 * vh + 3.0 * xh) * rsj + u * tl + mean_l * dtl
    if f <= 0.0 or df <= 0.0:
        return u, False
    step = f / df
    u_next = u - step
    return u_next, not (step <= 4e-16 * u_next)


@register_jitable
def _solve_u(length: float, vh: float, vl: float, u_hi: float, amax: float, jmax: float) -> float:
    """Return u >= 0 with f(u) = D(vh + u²) − length = 0, the peak speed being vp = vh + u².

    D is the distance of the two ramps vh ↔ vp and vl ↔ vp (vh >= vl). With x = u², each ramp
    time is 2 sqrt(x/j) (triangular) or x/a + a/j (trapezoidal); the two pieces join with equal
    value and slope at x = a²/j, so f is C¹, increasing and convex in u on [0, ∞). Newton's
    method from any start where f >= 0 then falls monotonically onto the root. For a peak below
    the knee of the ramp vh ↔ vp (where :func:`_peak_closed` finds none in closed form).
    """
    u = _newton_from(length, vh, vl, u_hi, amax, jmax)
    knee, a_over_j, rsj = _newton_terms(amax, jmax)
    for _ in range(60):
        u, more = _newton_step(u, length, vh, vl, amax, knee, a_over_j, rsj)
        if not more:
            break
    return max(u, 0.0)


def reachable_speed(v_start: float, length: float, amax: float, jmax: float, accelerate: bool) -> float:
    """Return the speed reachable from ``v_start`` within ``length`` by one time-optimal ramp.

    With ``accelerate`` the largest end speed, otherwise the lowest (>= 0). Speeds in m/s,
    length in m, with no speed limit (callers cap the result). Ramps are reversible, so the
    highest speed from which a section of this length can still slow to ``v_start`` is the
    accelerating answer too.
    """
    if length <= 0.0:
        return v_start
    if accelerate:
        # One ramp only: f(u) = (2 v_start + u²)/2 · T(u²) − length; convex in u, as in _solve_u.
        return v_start + _solve_u_single(length, v_start, amax, jmax) ** 2
    if min_ramp_distance(v_start, 0.0, amax, jmax) <= length:
        return 0.0
    lo, hi = 0.0, v_start
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if min_ramp_distance(v_start, mid, amax, jmax) > length:
            lo = mid
        else:
            hi = mid
        if hi - lo <= SOLVE_RTOL * v_start:
            break
    return hi


def _solve_u_single(length: float, v: float, amax: float, jmax: float) -> float:
    knee = amax * amax / jmax
    u_cubic = _cubic_root(2.0 * v, length * math.sqrt(jmax)) if not math.isinf(jmax) else math.inf
    den = v + math.sqrt(v * v + 2.0 * amax * length)
    w = 2.0 * amax * length / den if den > 0.0 else 0.0  # 0: at rest, amax·length underflowing
    u = min(u_cubic, math.sqrt(w) * (1.0 + 1e-12))
    rsj = 1.0 / math.sqrt(jmax)
    for _ in range(60):
        x = u * u
        if x < knee:
            t, dt = 2.0 * u * rsj, 2.0 * rsj
        else:
            t, dt = x / amax + amax / jmax, 2.0 * u / amax
        f = 0.5 * (2.0 * v + x) * t - length
        df = u * t + 0.5 * (2.0 * v + x) * dt
        if f <= 0.0 or df <= 0.0:
            break
        step = f / df
        u -= step
        if step <= 4e-16 * u:
            break
    return max(u, 0.0)


_new = object.__new__
_set = object.__setattr__


class SCurveProfile:
    """A planned section: seven phases of constant jerk (immutable; SI units).

    A frozen record, as a frozen dataclass of these fields would be (the constructor takes them
    in this order, equality and the hash are those of the fields, and the repr lists them), its
    fields kept in one tuple: :func:`plan_scurve` hands over the tuple its compiled kernel
    returns as it is (filling eleven attributes took a third of a call's time).

    Attributes
    ----------
    distance : float
        Section length L [m].
    v0, vf : float
        Speeds at the start and the end [m/s].
    vmax, amax, jmax : float
        The limits it was planned under [m/s, m/s², m/s³] (jmax is inf for a trapezoid).
    phase_durations : tuple of 7 floats
        T1..T7 [s] as in Fig. 5.
    phase_lengths : tuple of 7 floats
        l1..l7 [m], the distance travelled in each phase.
    peak_velocity : float
        vp, the cruise speed of phase 4 [m/s].
    peak_acceleration, peak_deceleration : float
        The largest acceleration of phases 1-3 and deceleration of phases 5-7 [m/s²], >= 0.
    """

    __slots__ = ("_knots", "_values")
    #: The fields, in the order of the constructor (and of ``_values``).
    __match_args__ = (
        "distance", "v0", "vf", "vmax", "amax", "jmax", "phase_durations", "phase_lengths",
        "peak_velocity", "peak_acceleration", "peak_deceleration",
    )  # fmt: skip
    _values: tuple[Any, ...]  # the fields
    _knots: Array  # the phase table, once asked for

    def __init__(
        self,
        distance: float,
        v0: float,
        vf: float,
        vmax: float,
        amax: float,
        jmax: float,
        phase_durations: tuple[float, float, float, float, float, float, float],
        phase_lengths: tuple[float, float, float, float, float, float, float],
        peak_velocity: float,
        peak_acceleration: float,
        peak_deceleration: float,
    ) -> None:
        values = (distance, v0, vf, vmax, amax, jmax, tuple(phase_durations), tuple(phase_lengths))
        _set(self, "_values", (*values, peak_velocity, peak_acceleration, peak_deceleration))

    @property
    def distance(self) -> float:
        """Section length L [m]."""
        return self._values[0]  # type: ignore[no-any-return]

    @property
    def v0(self) -> float:
        """The speed at the start [m/s]."""
        return self._values[1]  # type: ignore[no-any-return]

    @property
    def vf(self) -> float:
        """The speed at the end [m/s]."""
        return self._values[2]  # type: ignore[no-any-return]

    @property
    def vmax(self) -> float:
        """The speed limit it was planned under [m/s]."""
        return self._values[3]  # type: ignore[no-any-return]

    @property
    def amax(self) -> float:
        """The acceleration limit it was planned under [m/s²]."""
        return self._values[4]  # type: ignore[no-any-return]

    @property
    def jmax(self) -> float:
        """The jerk limit it was planned under [m/s³] (inf for a trapezoid)."""
        return self._values[5]  # type: ignore[no-any-return]

    @property
    def phase_durations(self) -> tuple[float, float, float, float, float, float, float]:
        """T1..T7 [s] as in Fig. 5."""
        return self._values[6]  # type: ignore[no-any-return]

    @property
    def phase_lengths(self) -> tuple[float, float, float, float, float, float, float]:
        """l1..l7 [m], the distance travelled in each phase."""
        return self._values[7]  # type: ignore[no-any-return]

    @property
    def peak_velocity(self) -> float:
        """vp, the cruise speed of phase 4 [m/s]."""
        return self._values[8]  # type: ignore[no-any-return]

    @property
    def peak_acceleration(self) -> float:
        """The largest acceleration of phases 1-3 [m/s²], >= 0."""
        return self._values[9]  # type: ignore[no-any-return]

    @property
    def peak_deceleration(self) -> float:
        """The largest deceleration of phases 5-7 [m/s²], >= 0."""
        return self._values[10]  # type: ignore[no-any-return]

    def __eq__(self, other: object) -> bool:
        if other.__class__ is not self.__class__:
            return NotImplemented
        return self._values == other._values

    def __hash__(self) -> int:
        return hash(self._values)

    def __repr__(self) -> str:
        fields = ", ".join(
            f"{name}={value!r}" for name, value in zip(self.__match_args__, self._values, strict=True)
        )
        return f"{type(self).__name__}({fields})"

    def __setattr__(self, name: str, value: object) -> None:
        raise FrozenInstanceError(f"cannot assign to field {name!r}")

    def __delattr__(self, name: str) -> None:
        raise FrozenInstanceError(f"cannot delete field {name!r}")

    def __reduce__(self) -> tuple[Any, ...]:
        return (type(self), self._values)

    @property
    def duration(self) -> float:
        """Return the total time T1 + ... + T7 [s] (summed in order, as the phase table is)."""
        t = 0.0
        for dt in self.phase_durations:
            t += dt
        return t

    def knots(self) -> Array:
        """Return the phase table, shape (8, 5): t_start [s], s [m], v [m/s], a [m/s²], jerk [m/s³].

        Row k < 7 is the state at the start of phase k+1 and its jerk; row 7 is the end state.
        For a trapezoid (jmax = inf) the acceleration steps at the start of phases 2 and 6.
        """
        try:
            return self._knots
        except AttributeError:
            pass
        table = np.zeros((8, 5))
        trapezoid = math.isinf(self.jmax)
        a_up, a_dn = self.peak_acceleration, self.peak_deceleration
        if trapezoid:
            acc = (0.0, a_up, 0.0, 0.0, 0.0, -a_dn, 0.0)
            jerk = (0.0,) * 7
        else:
            acc = (0.0, a_up, a_up, 0.0, 0.0, -a_dn, -a_dn)
            j = self.jmax
            jerk = (j, 0.0, -j, 0.0, -j, 0.0, j)
        t = pos = 0.0
        v = self.v0
        for k in range(7):
            dt = self.phase_durations[k]
            table[k] = (t, pos, v, acc[k], jerk[k])
            v += dt * (acc[k] + 0.5 * jerk[k] * dt)
            pos += self.phase_lengths[k]
            t += dt
        table[7] = (t, self.distance, self.vf, 0.0, 0.0)
        _set(self, "_knots", table)
        return table

    @property
    def phase_jerks(self) -> tuple[float, ...]:
        """Return the jerk of each phase [m/s³] (0 for the trapezoid's ramps, whose jerk is a pulse)."""
        if math.isinf(self.jmax):
            return (0.0,) * 7
        return tuple(s * self.jmax for s in JERK_SIGNS)

    def sample(self, t: Any) -> tuple[Array, Array, Array, Array]:
        """Return position [m], velocity [m/s], acceleration [m/s²] and jerk [m/s³] at times t [s].

        ``t`` may be a float or an array; from t = duration on, the end state is returned
        (position extrapolated at vf, zero acceleration and jerk), and before 0 the start.
        """
        tt = np.asarray(t, dtype=np.float64)
        k = self.knots()
        idx = np.clip(np.searchsorted(k[:, 0], tt, side="right") - 1, 0, 6)
        # Time within the phase, kept inside it: at large t the rounding of t − t_start would
        # otherwise carry the polynomial a few ulps past the phase's end (and past a limit).
        tau = np.clip(tt - k[idx, 0], 0.0, np.asarray(self.phase_durations)[idx])
        s0, v0, a0, jj = k[idx, 1], k[idx, 2], k[idx, 3], k[idx, 4]
        before = tt < 0.0
        after = tt >= k[-1, 0]
        inside = ~(before | after)
        tau = np.where(inside, tau, 0.0)
        pos = s0 + v0 * tau + 0.5 * a0 * tau**2 + jj * tau**3 / 6.0
        vel = v0 + a0 * tau + 0.5 * jj * tau**2
        acc = a0 + jj * tau
        jerk = np.where(inside, jj, 0.0)
        pos = np.where(before, tt * self.v0, pos)
        pos = np.where(after, self.distance + (tt - k[-1, 0]) * self.vf, pos)
        # The speed is >= 0 by construction; clip the last-bit rounding at the ends.
        vel = np.maximum(np.where(before, self.v0, np.where(after, self.vf, vel)), 0.0)
        acc = np.where(inside, acc, 0.0)
        return pos, vel, acc, jerk


def _check_inputs(
    distance: Any, v0: Any, vf: Any, vmax: Any, amax: Any, jmax: Any, trapezoid: bool
) -> tuple[float, ...]:
    vals = []
    for name, value in (
        ("distance", distance),
        ("v0", v0),
        ("vf", vf),
        ("vmax", vmax),
        ("amax", amax),
        ("jmax", jmax),
    ):
        if trapezoid and name == "jmax":
            vals.append(math.inf)
            continue
        vals.append(finite_scalar(name, value))
    length, s0, sf, vm, am, jm = vals
    if length < 0.0:
        raise ParameterError("distance", distance, "must be >= 0 (motion is forward only)")
    for name, x in (("vmax", vm), ("amax", am), ("jmax", jm)):
        if x <= 0.0:
            raise InfeasibleProfileError(f"{name}_not_positive", f"{name} = {x!r} must be > 0", {name: x})
    for name, x in (("v0", s0), ("vf", sf)):
        if x < 0.0:
            raise ParameterError(name, x, "must be >= 0 (motion is forward only)")
        if x > vm * (1.0 + 1e-12):
            raise InfeasibleProfileError(
                f"{name}_above_vmax",
                f"{name} = {x!r} m/s exceeds vmax = {vm!r} m/s",
                {name: x, "vmax": vm},
            )
    return length, min(s0, vm), min(sf, vm), vm, am, jm


@register_jitable
def _ramp_phases(dv: float, amax: float, jmax: float) -> tuple[float, float, float]:
    """Return (T_jerk, T_const, T_jerk) of the time-optimal ramp changing speed by dv >= 0.

    One return, its terms chosen by conditional expressions: the form a vector loop predicates.
    """
    triangular = dv * jmax < amax * amax
    t1 = math.sqrt(dv / jmax) if triangular else amax / jmax
    t2 = 0.0 if triangular else max(dv / amax - t1, 0.0)
    if math.isinf(jmax):
        t1, t2 = 0.0, dv / amax
    if dv <= 0.0:
        t1, t2 = 0.0, 0.0
    return t1, t2, t1


@register_jitable
def _build_terms(
    length: float, v0: float, vf: float, vp: float, amax: float, jmax: float, dv_up: float, dv_dn: float
) -> tuple[float, ...]:
    """Return the profile's terms: T1..T7 [s], l1..l7 [m], the peak acceleration and deceleration
    [m/s²]. The speed changes ``dv_up`` = vp − v0 and ``dv_dn`` = vp − vf are passed in exactly
    where they are known (vp − v0 may round away a change below one ulp of vp, as in very short
    sections at speed)."""
    t1, t2, t3 = _ramp_phases(dv_up, amax, jmax)
    t5, t6, t7 = _ramp_phases(dv_dn, amax, jmax)
    d_ramps = 0.5 * (v0 + vp) * (t1 + t2 + t3) + 0.5 * (vp + vf) * (t5 + t6 + t7)
    t4 = max(length - d_ramps, 0.0) / vp if vp > 0.0 else 0.0
    if math.isinf(jmax):
        a_up = amax if t2 > 0.0 else 0.0
        a_dn = amax if t6 > 0.0 else 0.0
    else:
        a_up, a_dn = jmax * t1, jmax * t5
    # Phase lengths in closed form (ramps are symmetric: each half covers its mean speed).
    if math.isinf(jmax):
        l1 = l3 = l5 = l7 = 0.0
        l2 = 0.5 * (v0 + vp) * t2
        l6 = 0.5 * (vp + vf) * t6
    else:
        j6 = jmax / 6.0
        va = v0 + 0.5 * jmax * t1 * t1  # speed at the end of phase 1
        vb = va + a_up * t2  # ... of phase 2
        l1 = t1 * (v0 + j6 * t1 * t1)
        l2 = t2 * (va + 0.5 * a_up * t2)
        l3 = t3 * (vb + t3 * (0.5 * a_up - j6 * t3))
        vc = vp - 0.5 * jmax * t5 * t5
        vd = vc - a_dn * t6
        l5 = t5 * (vp - j6 * t5 * t5)
        l6 = t6 * (vc - 0.5 * a_dn * t6)
        l7 = t7 * (vd + t7 * (-0.5 * a_dn + j6 * t7))
    l4 = vp * t4
    total = l1 + l2 + l3 + l4 + l5 + l6 + l7
    # Close the position exactly on the requested length (the sums' rounding is ~1e-16 L).
    scale = length / total if total > 0.0 else 1.0
    return (
        t1, t2, t3, t4, t5, t6, t7,
        l1 * scale, l2 * scale, l3 * scale, l4 * scale, l5 * scale, l6 * scale, l7 * scale,
        a_up, a_dn,
    )  # fmt: skip


#: What :func:`_peak_closed` finds: the peak speed in closed form, no profile (vf cannot be
#: reached within the length), or a peak to be solved for by :func:`_solve_u`.
_PLANNED, _UNREACHABLE, _TO_SOLVE = 0, 1, 2


@register_jitable
def _peak_of(u: float, v0: float, vf: float, vmax: float, vhigh: float) -> tuple[float, float, float]:
    """Return the peak speed vp = vhigh + u² (within vmax) and the speed changes vp − v0 and
    vp − vf, formed from the rise u² so as not to round it away [m/s]."""
    rise = min(u * u, vmax - vhigh)
    return vhigh + rise, rise + (vhigh - v0), rise + (vhigh - vf)


@register_jitable
def _peak_closed(
    length: float, v0: float, vf: float, vmax: float, amax: float, jmax: float
) -> tuple[int, float, float, float]:
    """Return (kind, vp, vp − v0, vp − vf) of a checked section [m/s]: the peak speed where it
    has a closed form (no length, the cruise at vmax, a length just enough to change speed, two
    trapezoidal ramps; kind ``_PLANNED``), else ``_UNREACHABLE`` or ``_TO_SOLVE`` (speeds 0).

    It has no loop and one return, so that the batch runs it in a vector loop over many rows at
    once (each case's terms are computed in every lane, and the lane's own case chosen).
    """
    vlow, vhigh = min(v0, vf), max(v0, vf)
    d_min = min_ramp_distance(vlow, vhigh, amax, jmax)
    vp_trap = _trapezoid_peak(length, vhigh, vlow, amax, jmax)
    if length < d_min * (1.0 - 1e-12):
        kind, vp, dv_up, dv_dn = _UNREACHABLE, 0.0, 0.0, 0.0
    elif length == 0.0:
        kind, vp, dv_up, dv_dn = _PLANNED, vhigh, vhigh - v0, vhigh - vf
    elif min_ramp_distance(v0, vmax, amax, jmax) + min_ramp_distance(vmax, vf, amax, jmax) <= length:
        kind, vp, dv_up, dv_dn = _PLANNED, vmax, vmax - v0, vmax - vf
    elif length <= d_min:
        kind, vp, dv_up, dv_dn = _PLANNED, vhigh, vhigh - v0, vhigh - vf
    elif vp_trap - vhigh >= amax * amax / jmax:
        vp, dv_up, dv_dn = _peak_of(math.sqrt(max(vp_trap - vhigh, 0.0)), v0, vf, vmax, vhigh)
        kind = _PLANNED
    else:
        kind, vp, dv_up, dv_dn = _TO_SOLVE, 0.0, 0.0, 0.0
    return kind, vp, dv_up, dv_dn


@register_jitable
def _plan_terms(
    length: float, v0: float, vf: float, vmax: float, amax: float, jmax: float
) -> tuple[float, ...]:
    """Return the plan of one checked section as floats: a status (0: planned; 1: vf cannot be
    reached within the length), the peak speed vp and the speed changes vp − v0 and vp − vf
    [m/s], then :func:`_build_terms`'s 16 terms (zeros when not planned)."""
    kind, vp, dv_up, dv_dn = _peak_closed(length, v0, vf, vmax, amax, jmax)
    if kind == _TO_SOLVE:
        vlow, vhigh = min(v0, vf), max(v0, vf)
        u = _solve_u(length, vhigh, vlow, math.sqrt(vmax - vhigh), amax, jmax)
        vp, dv_up, dv_dn = _peak_of(u, v0, vf, vmax, vhigh)
    if kind == _UNREACHABLE:
        return (1.0, vp, dv_up, dv_dn) + (0.0,) * 16
    terms = _build_terms(length, v0, vf, vp, amax, jmax, dv_up, dv_dn)
    return (0.0, vp, dv_up, dv_dn) + terms  # noqa: RUF005 (numba builds no starred tuple)


def _fields(
    length: float,
    v0: float,
    vf: float,
    vmax: float,
    amax: float,
    jmax: float,
    vp: float,
    terms: tuple[float, ...],
) -> tuple[Any, ...]:
    """Return the fields of the profile of :func:`_build_terms`'s ``terms``, in the order of
    the constructor of :class:`SCurveProfile`."""
    return (length, v0, vf, vmax, amax, jmax, terms[0:7], terms[7:14], vp, terms[14], terms[15])


_fields_jit = register_jitable(_fields)


def _profile(values: tuple[Any, ...]) -> SCurveProfile:
    """Return the profile of these fields (:func:`_fields`), without the constructor's copies."""
    prof = _new(SCurveProfile)
    _set(prof, "_values", values)
    return prof


def build_profile(
    length: float,
    v0: float,
    vf: float,
    vp: float,
    vmax: float,
    amax: float,
    jmax: float,
    dv_up: float | None = None,
    dv_dn: float | None = None,
) -> SCurveProfile:
    """Return the profile of peak speed vp (the speed changes as in :func:`_build_terms`)."""
    dv_up = vp - v0 if dv_up is None else dv_up
    dv_dn = vp - vf if dv_dn is None else dv_dn
    return _profile(
        _fields(
            length, v0, vf, vmax, amax, jmax, vp, _build_terms(length, v0, vf, vp, amax, jmax, dv_up, dv_dn)
        )
    )


def _plan(length: float, v0: float, vf: float, vmax: float, amax: float, jmax: float) -> SCurveProfile:
    """Return the profile of one checked section, planned by the interpreter: the reference of
    the compiled :func:`_plan_kernel` (the same source), and the one that raises."""
    out = _plan_terms(length, v0, vf, vmax, amax, jmax)
    if out[0] != 0.0:
        _raise_unreachable(length, v0, vf, vmax, amax, jmax)
    return _profile(_fields(length, v0, vf, vmax, amax, jmax, out[1], out[4:]))


def _raise_unreachable(length: float, v0: float, vf: float, vmax: float, amax: float, jmax: float) -> None:
    """Raise the error of a section too short to change speed from v0 to vf."""
    d_min = min_ramp_distance(min(v0, vf), max(v0, vf), amax, jmax)
    values = {"distance": length, "v0": v0, "vf": vf, "min_distance": d_min}
    if vf > v0:
        nearest = min(reachable_speed(v0, length, amax, jmax, accelerate=True), vmax)
        raise InfeasibleProfileError(
            "vf_not_reachable",
            f"accelerating from v0 = {v0:.9g} to vf = {vf:.9g} m/s needs {d_min:.9g} m, "
            f"the section is {length:.9g} m",
            values,
            nearest,
        )
    nearest_dn = reachable_speed(v0, length, amax, jmax, accelerate=False)
    raise InfeasibleProfileError(
        "vf_not_reachable",
        f"decelerating from v0 = {v0:.9g} to vf = {vf:.9g} m/s needs {d_min:.9g} m, "
        f"the section is {length:.9g} m",
        values,
        nearest_dn,
    )


@njit(cache=True, error_model="numpy")
def _plan_kernel(
    length: float, v0: float, vf: float, vmax: float, amax: float, jmax: float
) -> tuple[float, tuple[Any, ...]]:
    """Return :func:`_plan_terms`'s status and the profile's fields (:func:`_fields`), compiled
    (numba; the interpreter's run of the same source is the reference the tests hold it
    against)."""
    out = _plan_terms(length, v0, vf, vmax, amax, jmax)
    terms = (
        out[4], out[5], out[6], out[7], out[8], out[9], out[10], out[11], out[12], out[13],
        out[14], out[15], out[16], out[17], out[18], out[19],
    )  # fmt: skip
    return out[0], _fields_jit(length, v0, vf, vmax, amax, jmax, out[1], terms)


#: The rows :func:`_plan_batch_kernel` takes through its passes at a time.
BATCH_BLOCK = 256


@njit(cache=True, error_model="numpy", nogil=True, forceinline=True)
def _plan_batch_kernel(
    length: Array,
    v0: Array,
    vf: Array,
    vmax: Array,
    amax: Array,
    jmax: Array,
    start: int,
    stop: int,
    sections: Array,
    durations: Array,
    lengths: Array,
    peaks: Array,
) -> int:
    """Plan rows ``start`` to ``stop`` of the sections (L, v0, vf, vmax, amax, jmax; six columns
    of N, any strides): ``sections`` (6, N) the sections met (v0, vf within vmax), ``durations``
    and ``lengths`` (7, N) T1..T7 and l1..l7, ``peaks`` (3, N) vp, vp − v0, vp − vf
    (:func:`_plan_terms`, row by row). Return the first row that is refused (the checks of
    :func:`_check_inputs`) or cannot be planned (−1: none). It releases the GIL, so that threads
    plan parts of one batch.

    :func:`_plan_terms`'s steps, taken a block of rows at a time so that the compiler turns each
    pass over the block into a vector loop (a row a lane, the branches predicated): the checks
    and the closed forms (:func:`_peak_closed`); the Newton iterations of the rows that need
    them, each row's last step kept once it stops (:func:`_newton_step`); the profile's terms
    (:func:`_build_terms`). Each row sees the same operations as in a call of its own, so the
    results are the same bits. The passes work on the block's own arrays, copied in and out
    (on the callers' arrays, which might overlap, the compiler does not vectorize them), and
    the functions they call are compiled inline (``forceinline``, which they inherit).
    """
    block = BATCH_BLOCK
    x = np.empty((6, block))  # the block's sections: L, v0, vf (within vmax), vmax, amax, jmax
    pk = np.empty((3, block))  # vp, vp − v0, vp − vf
    kind = np.empty(block, np.int64)
    terms = np.empty((14, block))  # T1..T7, l1..l7
    rows = np.empty(block, np.int64)  # the block's rows to solve for, and their ...
    sol = np.empty((7, block))  # ... L, vhigh, vlow, amax, jmax, vmax (then a²/j, a/j, 1/√j),
    u = np.empty(block)  # ... Newton iterates
    going = np.empty(block, np.bool_)  # ... and whether each goes on
    for b0 in range(start, stop, block):
        nb = min(block, stop - b0)
        for j in range(nb):
            i = b0 + j
            x[0, j], x[1, j], x[2, j] = length[i], v0[i], vf[i]
            x[3, j], x[4, j], x[5, j] = vmax[i], amax[i], jmax[i]
        refused = 0
        for j in range(nb):
            L, s0, sf, vm, am, jm = x[0, j], x[1, j], x[2, j], x[3, j], x[4, j], x[5, j]
            vm_tol = vm * (1.0 + 1e-12)
            ok = (
                (L >= 0.0) & (L <= _FMAX) & (vm > 0.0) & (vm <= _FMAX)
                & (am > 0.0) & (am <= _FMAX) & (jm > 0.0) & (jm <= _FMAX)
                & (s0 >= 0.0) & (s0 <= vm_tol) & (sf >= 0.0) & (sf <= vm_tol)
            )  # fmt: skip
            s0, sf = min(s0, vm), min(sf, vm)
            x[1, j], x[2, j] = s0, sf
            k, pk[0, j], pk[1, j], pk[2, j] = _peak_closed(L, s0, sf, vm, am, jm)
            kind[j] = k if ok else _UNREACHABLE  # a refused row stops the batch as an unplannable one
            refused += 1 if kind[j] == _UNREACHABLE else 0
        if refused:
            for j in range(nb):
                if kind[j] == _UNREACHABLE:
                    return b0 + j
        m = 0
        for j in range(nb):  # the rows to solve for, listed without a branch to mispredict
            rows[m] = j
            m += 1 if kind[j] == _TO_SOLVE else 0
        for k in range(m):  # gathered apart from the arithmetic, which then vectorizes
            j = rows[k]
            s0, sf = x[1, j], x[2, j]
            sol[0, k], sol[1, k], sol[2, k] = x[0, j], max(s0, sf), min(s0, sf)
            sol[3, k], sol[4, k], sol[5, k] = x[4, j], x[5, j], x[3, j]
        for k in range(m):
            vhigh, am, jm = sol[1, k], sol[3, k], sol[4, k]
            u[k] = _newton_from(sol[0, k], vhigh, sol[2, k], math.sqrt(sol[5, k] - vhigh), am, jm)
            sol[4, k], sol[5, k], sol[6, k] = _newton_terms(am, jm)
            going[k] = True
        for _ in range(60):
            moving = 0
            for k in range(m):
                step_u, more = _newton_step(
                    u[k], sol[0, k], sol[1, k], sol[2, k], sol[3, k], sol[4, k], sol[5, k], sol[6, k]
                )
                go = going[k]
                u[k] = step_u if go else u[k]
                going[k] = go and more
                moving += 1 if go and more else 0
            if moving == 0:
                break
        for k in range(m):
            j = rows[k]
            s0, sf = x[1, j], x[2, j]
            pk[0, j], pk[1, j], pk[2, j] = _peak_of(max(u[k], 0.0), s0, sf, x[3, j], max(s0, sf))
        for j in range(nb):
            t = _build_terms(x[0, j], x[1, j], x[2, j], pk[0, j], x[4, j], x[5, j], pk[1, j], pk[2, j])
            for r in range(14):
                terms[r, j] = t[r]
        for r in range(6):
            for j in range(nb):
                sections[r, b0 + j] = x[r, j]
        for r in range(3):
            for j in range(nb):
                peaks[r, b0 + j] = pk[r, j]
        for r in range(7):
            for j in range(nb):
                durations[r, b0 + j] = terms[r, j]
                lengths[r, b0 + j] = terms[7 + r, j]
    return -1


_COLUMN = types.Array(types.float64, 1, "A", readonly=True)
_TABLE = types.Array(types.float64, 2, "C")
#: The one type the batch kernel takes: six read-only float64 columns of any strides (a
#: broadcast scalar's stride is 0), the rows' span, and four C-contiguous tables for the results.
BATCH_SIGNATURE = types.int64(*(_COLUMN,) * 6, types.int64, types.int64, *(_TABLE,) * 4)


def batch_kernel() -> Any:
    """Return :func:`_plan_batch_kernel` compiled, or loaded from the cache, for
    :data:`BATCH_SIGNATURE`, and closed to further compilation (one machine code for any
    strides and any writeability of the inputs; :func:`polishbot._closed.closed`)."""
    return closed(_plan_batch_kernel, BATCH_SIGNATURE)


#: The largest finite float.
_FMAX = sys.float_info.max


def plan_scurve(
    distance: float, v0: float, vf: float, vmax: float, amax: float, jmax: float
) -> SCurveProfile:
    """Return the time-optimal 7-phase jerk-limited profile of one section.

    Parameters
    ----------
    distance : float
        Section length L >= 0 [m].
    v0, vf : float
        Speeds at the start and the end, 0 <= v0, vf <= vmax [m/s]; the acceleration is zero at
        both ends.
    vmax, amax, jmax : float
        Speed [m/s], acceleration [m/s²] and jerk [m/s³] limits, > 0.

    Raises
    ------
    InfeasibleProfileError
        If a limit is not positive, v0 or vf exceeds vmax, or vf cannot be reached within the
        distance (the error gives the nearest feasible vf).
    ParameterError
        If an input is NaN or infinite, or the distance or a speed is negative.

    Examples
    --------
    Section 1 of the paper's Table 2 (0 → 50 mm/s, a = 1 m/s², j = 20 m/s³, 379 mm):

    >>> p = plan_scurve(0.379, 0.0, 0.05, 0.05, 1.0, 20.0)
    >>> [round(t * 1e3, 1) for t in p.phase_durations]
    [50.0, 0.0, 50.0, 7530.0, 0.0, 0.0, 0.0]
    """
    if (
        type(distance) is float
        and type(v0) is float
        and type(vf) is float
        and type(vmax) is float
        and type(amax) is float
        and type(jmax) is float
        and 0.0 <= distance <= _FMAX
        and 0.0 < vmax <= _FMAX
        and 0.0 <= v0 <= vmax
        and 0.0 <= vf <= vmax
        and 0.0 < amax <= _FMAX
        and 0.0 < jmax <= _FMAX
    ):
        # Checked floats (NaN fails every comparison): the checks below would pass them as they are.
        length, s0, sf, vm, am, jm = distance, v0, vf, vmax, amax, jmax
    else:
        length, s0, sf, vm, am, jm = _check_inputs(distance, v0, vf, vmax, amax, jmax, trapezoid=False)
    status, values = _plan_kernel(length, s0, sf, vm, am, jm)
    if status != 0.0:
        _raise_unreachable(length, s0, sf, vm, am, jm)
    return _profile(values)


def plan_trapezoid(distance: float, v0: float, vf: float, vmax: float, amax: float) -> SCurveProfile:
    """Return the time-optimal trapezoidal profile (unlimited jerk), for comparison [SI].

    The jerk phases T1, T3, T5, T7 have zero length and the acceleration steps between 0 and
    ±amax; ``jmax`` of the result is inf.
    """
    length, s0, sf, vm, am, jm = _check_inputs(distance, v0, vf, vmax, amax, None, trapezoid=True)
    status, values = _plan_kernel(length, s0, sf, vm, am, jm)
    if status != 0.0:
        _raise_unreachable(length, s0, sf, vm, am, jm)
    return _profile(values)
