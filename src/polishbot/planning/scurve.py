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
from numba import njit
from numba.extending import register_jitable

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
def _cubic_root(p: float, q: float) -> float:
    """Return the real root of u³ + p u − q = 0 for p >= 0, q >= 0 (Cardano; one real root).

    Cardano's u = B − C, with B³ = q/2 + √(q²/4 + p³/27) and C = p/(3B), cancels where p
    dominates (it went negative for p = 1e-200, q = 1e-320); written as q / (B² + BC + C²),
    from B³ − C³ = q and BC = p/3, it has no difference to lose digits in.
    """
    if q <= 0.0:
        return 0.0
    if p == 0.0:
        return float(q ** (1.0 / 3.0))
    disc = math.sqrt(0.25 * q * q + p * p * p / 27.0)
    big: float = (0.5 * q + disc) ** (1.0 / 3.0)
    if big == 0.0:  # q and p so small that the sum underflows: the root is ~0
        return 0.0
    small = p / (3.0 * big)
    return q / (big * big + p / 3.0 + small * small)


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
def _solve_u(length: float, vh: float, vl: float, u_hi: float, amax: float, jmax: float) -> float:
    """Return u >= 0 with f(u) = D(vh + u²) − length = 0, the peak speed being vp = vh + u².

    D is the distance of the two ramps vh ↔ vp and vl ↔ vp (vh >= vl). With x = u², each ramp
    time is 2 sqrt(x/j) (triangular) or x/a + a/j (trapezoidal); the two pieces join with equal
    value and slope at x = a²/j, so f is C¹, increasing and convex in u on [0, ∞). Newton's
    method from any start where f >= 0 then falls monotonically onto the root.
    """
    knee = amax * amax / jmax
    delta = vh - vl
    u = min(u_hi, _peak_newton_start(length, vh, vl, amax, jmax))
    # With both ramps trapezoidal, f is a quadratic in vp. Its root is f's root if it lies in
    # that piece (x >= a²/j); otherwise f's root lies below the knee, since there the
    # trapezoidal form is an upper bound of f (x/a + a/j >= 2 sqrt(x/j)) that equals f above it.
    a_over_j = amax / jmax
    c = 0.5 * (vh + vl) * a_over_j - 0.5 * (vh * vh + vl * vl) / amax - length
    vp_trap = 0.5 * amax * (math.sqrt(a_over_j * a_over_j - 4.0 * c / amax) - a_over_j)
    if vp_trap - vh >= knee:
        return math.sqrt(vp_trap - vh)
    u = min(u, math.sqrt(knee))
    # From here on u² < a²/j and u only falls: the ramp between vh and vp stays triangular.
    rsj = 1.0 / math.sqrt(jmax)
    for _ in range(60):
        xh = u * u
        xl = xh + delta
        if xl < knee:
            sl = math.sqrt(xl)
            tl = 2.0 * sl * rsj
            dtl = 2.0 * rsj * (u / sl if sl > 0.0 else 1.0)
        else:
            tl, dtl = xl / amax + a_over_j, 2.0 * u / amax
        mean_l = 0.5 * (vh + vl + xh)
        f = (2.0 * vh + xh) * u * rsj + mean_l * tl - length
        df = (2.0 * vh + 3.0 * xh) * rsj + u * tl + mean_l * dtl
        if f <= 0.0 or df <= 0.0:
            break
        step = f / df
        u -= step
        if step <= 4e-16 * u:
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
    """Return (T_jerk, T_const, T_jerk) of the time-optimal ramp changing speed by dv >= 0."""
    if dv <= 0.0:
        return 0.0, 0.0, 0.0
    if math.isinf(jmax):
        return 0.0, dv / amax, 0.0
    if dv * jmax < amax * amax:
        t1 = math.sqrt(dv / jmax)
        return t1, 0.0, t1
    t1 = amax / jmax
    return t1, max(dv / amax - t1, 0.0), t1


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


@register_jitable
def _plan_terms(
    length: float, v0: float, vf: float, vmax: float, amax: float, jmax: float
) -> tuple[float, ...]:
    """Return the plan of one checked section as floats: a status (0: planned; 1: vf cannot be
    reached within the length), the peak speed vp and the speed changes vp − v0 and vp − vf
    [m/s], then :func:`_build_terms`'s 16 terms (zeros when not planned)."""
    vlow, vhigh = min(v0, vf), max(v0, vf)
    d_min = min_ramp_distance(vlow, vhigh, amax, jmax)
    status = 0.0
    if length < d_min * (1.0 - 1e-12):
        status, vp, dv_up, dv_dn = 1.0, 0.0, 0.0, 0.0
    elif length == 0.0:
        vp, dv_up, dv_dn = vhigh, vhigh - v0, vhigh - vf
    elif min_ramp_distance(v0, vmax, amax, jmax) + min_ramp_distance(vmax, vf, amax, jmax) <= length:
        vp, dv_up, dv_dn = vmax, vmax - v0, vmax - vf
    elif length <= d_min:
        vp, dv_up, dv_dn = vhigh, vhigh - v0, vhigh - vf
    else:
        u = _solve_u(length, vhigh, vlow, math.sqrt(vmax - vhigh), amax, jmax)
        rise = min(u * u, vmax - vhigh)
        vp, dv_up, dv_dn = vhigh + rise, rise + (vhigh - v0), rise + (vhigh - vf)
    terms = (0.0,) * 16 if status != 0.0 else _build_terms(length, v0, vf, vp, amax, jmax, dv_up, dv_dn)
    return (status, vp, dv_up, dv_dn) + terms  # noqa: RUF005 (numba builds no starred tuple)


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


def _build(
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


@njit(cache=True, error_model="numpy", nogil=True)
def _plan_batch_kernel(
    cols: Array, start: int, stop: int, speeds: Array, durations: Array, lengths: Array, peaks: Array
) -> int:
    """Plan rows ``start`` to ``stop`` of the sections ``cols`` (6, N: L, v0, vf, vmax, amax,
    jmax): ``speeds`` (2, N) the speeds v0, vf met (within vmax), ``durations`` and ``lengths``
    (N, 7), ``peaks`` (3, N) vp, vp − v0, vp − vf (:func:`_plan_terms`, row by row). Return the
    first row that is refused (the checks of :func:`_check_inputs`) or cannot be planned (−1:
    none), at which it stops. It releases the GIL, so that threads plan parts of one batch."""
    for i in range(start, stop):
        length, v0, vf = cols[0, i], cols[1, i], cols[2, i]
        vmax, amax, jmax = cols[3, i], cols[4, i], cols[5, i]
        vm_tol = vmax * (1.0 + 1e-12)
        if not (
            0.0 <= length <= _FMAX
            and 0.0 < vmax <= _FMAX
            and 0.0 < amax <= _FMAX
            and 0.0 < jmax <= _FMAX
            and 0.0 <= v0 <= vm_tol
            and 0.0 <= vf <= vm_tol
        ):
            return i
        v0, vf = min(v0, vmax), min(vf, vmax)
        terms = _plan_terms(length, v0, vf, vmax, amax, jmax)
        if terms[0] != 0.0:
            return i
        speeds[0, i], speeds[1, i] = v0, vf
        peaks[0, i], peaks[1, i], peaks[2, i] = terms[1], terms[2], terms[3]
        for k in range(7):
            durations[i, k] = terms[4 + k]
            lengths[i, k] = terms[11 + k]
    return -1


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
