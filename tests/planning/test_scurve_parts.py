"""The S-curve planner's parts against independent answers: Cardano's root against numpy's, the
Newton starts above the roots they start from, the reachable speed against the ramp distance it
must cover, the trapezoid's samples against its closed form, the samples at and beyond the
ends, and the refusals' names, values and messages."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import brentq

from polishbot.errors import ParameterError
from polishbot.planning import (
    InfeasibleProfileError,
    min_ramp_distance,
    plan_scurve,
    plan_trapezoid,
    reachable_speed,
)
from polishbot.planning.scurve import _cubic_root, _peak_newton_start

#: A feasible section's arguments, for the refusals to spoil one at a time.
SECTION = {"distance": 0.3, "v0": 0.0, "vf": 0.0, "vmax": 0.05, "amax": 1.0, "jmax": 20.0}


@pytest.mark.parametrize(
    ("p", "q"),
    [
        (0.0, 0.0),
        (0.0, 8.0),
        (0.0, 1e-9),
        (1.0, 0.0),
        (1.0, 2.0),
        (3.0, 2.0),
        (0.01, 5.0),
        (50.0, 0.3),
        (1e-3, 1e-6),
        (1.5, 0.875),  # the last: Cardano's B = 1 exactly, the root 1/2
    ],
)
def test_cardanos_root_is_the_cubics_real_root(p: float, q: float) -> None:
    """u³ + p u − q = 0 with p, q >= 0 has one real root, >= 0: numpy's, to 1e-12."""
    real = [r.real for r in np.roots([1.0, 0.0, p, -q]) if abs(r.imag) < 1e-9 * max(1.0, abs(r))]
    assert len(real) >= 1
    expected = max(real)
    assert _cubic_root(p, q) == pytest.approx(expected, rel=1e-12, abs=1e-15)


def test_cardanos_root_where_p_dominates_stays_positive() -> None:
    """u ≈ q/p where p ≫ q^(2/3): Cardano's difference B − p/(3B) cancelled and went negative
    (−1.9e-94 for p = 1e-200, q = 1e-320); the root is in (0, q/p]."""
    for p, q in ((1e-200, 1e-320), (1e6, 1e-9), (1e3, 1e-12)):
        u = _cubic_root(p, q)
        assert 0.0 < u <= q / p * (1 + 1e-12)
    assert _cubic_root(1e6, 1e-9) == pytest.approx(1e-15, rel=1e-12)
    assert _cubic_root(2.0, -1.0) == 0.0  # q <= 0: no positive root
    assert _cubic_root(1e-300, 1e-320) >= 0.0
    assert 0.0 <= _cubic_root(1e-300, 5e-324) <= 1e-20  # q/2 + √(…) underflows to 0


def _two_ramps(vh: float, vl: float, amax: float, jmax: float, u: float) -> float:
    vp = vh + u * u
    return min_ramp_distance(vh, vp, amax, jmax) + min_ramp_distance(vl, vp, amax, jmax)


@pytest.mark.parametrize("jmax", [20.0, 1e4, math.inf])
@pytest.mark.parametrize(
    ("length", "vh", "vl"), [(0.3, 0.05, 0.0), (2.0, 0.1, 0.1), (0.01, 0.02, 0.01), (5.0, 0.0, 0.0)]
)
def test_the_peak_speeds_newton_start_lies_above_its_root(
    length: float, vh: float, vl: float, jmax: float
) -> None:
    """The start u0 of the peak speed's Newton iteration is >= the root of D(vh + u²) = L (the two
    ramps' distance), found here by bracketing; from there Newton falls monotonically onto it."""
    amax = 1.0
    root = brentq(lambda u: _two_ramps(vh, vl, amax, jmax, u) - length, 0.0, 100.0, xtol=1e-15, rtol=1e-15)
    u0 = _peak_newton_start(length, vh, vl, amax, jmax)
    assert u0 >= root * (1.0 - 1e-15)
    assert u0 <= 3.0 * root  # and a close one (a tight bound where one of the ramp shapes binds)


@pytest.mark.parametrize(
    ("amax", "jmax"), [(1.0, 20.0), (0.5, 0.2), (3.0, 1e5), (1.0, math.inf), (0.5, math.inf)]
)
@pytest.mark.parametrize(("v_start", "length"), [(0.0, 1e-4), (0.02, 0.003), (0.05, 0.4), (0.01, 5.0)])
def test_the_reachable_speed_is_the_one_the_ramp_reaches_in_the_length(
    v_start: float, length: float, amax: float, jmax: float
) -> None:
    """Accelerating: the end speed v whose time-optimal ramp from v_start covers exactly the
    length; decelerating: the one whose ramp down covers it, or 0 if the length is enough to
    stop. With jmax = inf, v² = v_start² ± 2 a L in closed form."""
    up = reachable_speed(v_start, length, amax, jmax, accelerate=True)
    assert up > v_start
    assert min_ramp_distance(v_start, up, amax, jmax) == pytest.approx(length, rel=1e-12)
    if math.isinf(jmax):
        assert up == pytest.approx(math.sqrt(v_start**2 + 2.0 * amax * length), rel=1e-13)
    down = reachable_speed(v_start, length, amax, jmax, accelerate=False)
    if min_ramp_distance(v_start, 0.0, amax, jmax) <= length:
        assert down == 0.0
    else:
        assert 0.0 < down < v_start
        assert min_ramp_distance(down, v_start, amax, jmax) == pytest.approx(length, rel=1e-12)
        if math.isinf(jmax):
            assert down == pytest.approx(math.sqrt(v_start**2 - 2.0 * amax * length), rel=1e-11)
    assert reachable_speed(v_start, 0.0, amax, jmax, accelerate=True) == v_start
    assert reachable_speed(v_start, 0.0, amax, jmax, accelerate=False) == v_start


def test_a_slow_deceleration_is_bracketed_to_the_speeds_precision() -> None:
    """A speed of 1 mm/s lowered within 0.2 µm: the bisection stops on the speed's own relative
    tolerance, not on an absolute one."""
    v, length = 0.001, 2e-7
    down = reachable_speed(v, length, 1.0, 20.0, accelerate=False)
    assert min_ramp_distance(down, v, 1.0, 20.0) == pytest.approx(length, rel=1e-11)


@pytest.mark.parametrize(("length", "v0", "vf"), [(0.5, 0.0, 0.0), (0.05, 0.02, 0.06), (0.004, 0.06, 0.03)])
def test_the_trapezoids_samples_are_its_closed_form(length: float, v0: float, vf: float) -> None:
    """Unlimited jerk: the acceleration is +a for T2, 0 at the cruise, −a for T6 (steps, no jerk);
    the speed and position are its integrals; the knots say the same."""
    vmax, amax = 0.08, 0.5
    p = plan_trapezoid(length, v0, vf, vmax, amax)
    t2, t4, t6 = p.phase_durations[1], p.phase_durations[3], p.phase_durations[5]
    vp = p.peak_velocity
    assert p.vmax == vmax and p.amax == amax and math.isinf(p.jmax)
    t = np.linspace(0.0, p.duration, 2001)[1:-1]
    s, v, a, j = p.sample(t)
    up, cruise = t < t2, (t >= t2) & (t < t2 + t4)
    down = t >= t2 + t4
    a_up = amax if t2 > 0 else 0.0
    a_dn = amax if t6 > 0 else 0.0
    assert (p.peak_acceleration, p.peak_deceleration) == (a_up, a_dn)
    np.testing.assert_array_equal(a, np.where(up, a_up, np.where(cruise, 0.0, -a_dn)))
    np.testing.assert_array_equal(j, np.zeros_like(t))
    td = t - t2 - t4
    v_ref = np.where(up, v0 + a_up * t, np.where(cruise, vp, vp - a_dn * td))
    s_up = v0 * t2 + 0.5 * a_up * t2**2
    s_ref = np.where(
        up,
        v0 * t + 0.5 * a_up * t**2,
        np.where(cruise, s_up + vp * (t - t2), s_up + vp * t4 + vp * td - 0.5 * a_dn * td**2),
    )
    np.testing.assert_allclose(v, v_ref, rtol=0, atol=1e-12)
    np.testing.assert_allclose(s, s_ref, rtol=0, atol=1e-12)
    assert down.any() or t6 == 0.0
    k = p.knots()
    np.testing.assert_array_equal(k[:7, 3], [0.0, a_up, 0.0, 0.0, 0.0, -a_dn, 0.0])
    np.testing.assert_array_equal(k[:, 4], np.zeros(8))
    np.testing.assert_array_equal(k[7], [p.duration, length, vf, 0.0, 0.0])


def test_samples_at_and_beyond_the_ends() -> None:
    """Before t = 0 the start state carried back at v0; at t = 0 phase 1 with its jerk; at and
    after the end the end state, the position carried on at vf, no acceleration or jerk."""
    p = plan_scurve(0.2, 0.02, 0.03, 0.06, 0.8, 12.0)
    assert p.phase_durations[0] > 0.0
    s, v, a, j = p.sample(np.array([-0.5, 0.0, p.duration, p.duration + 2.0]))
    for x in (s, v, a, j):
        assert x.dtype == np.float64
    np.testing.assert_array_equal(s, [-0.5 * 0.02, 0.0, 0.2, 0.2 + 2.0 * 0.03])
    np.testing.assert_array_equal(v, [0.02, 0.02, 0.03, 0.03])
    np.testing.assert_array_equal(a, [0.0, 0.0, 0.0, 0.0])
    np.testing.assert_array_equal(j, [0.0, 12.0, 0.0, 0.0])
    s1, v1, a1, j1 = p.sample(0.01)  # a float gives 0-d arrays
    assert np.ndim(s1) == 0 and float(j1) == 12.0 and float(a1) == pytest.approx(0.12, rel=1e-12)
    assert float(v1) == pytest.approx(0.02 + 0.5 * 12.0 * 0.01**2, rel=1e-12)
    assert float(s1) == pytest.approx(0.02 * 0.01 + 12.0 * 0.01**3 / 6.0, rel=1e-12)


@pytest.mark.parametrize("accelerate", [True, False])
def test_a_denormal_section_at_rest_is_planned_not_divided_by_zero(accelerate: bool) -> None:
    """5e-324 m from rest: amax·L/2 underflows to 0 under the Newton start's square root (a
    ZeroDivisionError before); the profile takes no time and ends within the length."""
    p = plan_scurve(5e-324, 0.0, 0.0, 0.5, 0.25, 1.0)
    assert p.duration == 0.0 and abs(float(p.sample(0.0)[0]) - 5e-324) <= 1e-9
    assert reachable_speed(0.0, 5e-324, 0.25, 1.0, accelerate=accelerate) >= 0.0


def test_a_section_of_no_length_at_rest_takes_no_time() -> None:
    p = plan_scurve(0.0, 0.0, 0.0, 0.05, 1.0, 20.0)
    assert p.duration == 0.0 and p.phase_durations == (0.0,) * 7
    assert p.sample(1.0)[0] == 0.0


@pytest.mark.parametrize("name", ["distance", "v0", "vf", "vmax", "amax", "jmax"])
@pytest.mark.parametrize("bad", [math.nan, math.inf, "x"])
def test_a_non_finite_input_is_refused_by_its_name(name: str, bad: object) -> None:
    args = dict(SECTION)
    args[name] = bad  # type: ignore[assignment]
    with pytest.raises(ParameterError) as info:
        plan_scurve(**args)
    assert info.value.field == name
    assert name in str(info.value)


@pytest.mark.parametrize("name", ["distance", "v0", "vf"])
def test_a_negative_distance_or_speed_is_refused(name: str) -> None:
    args = dict(SECTION)
    args[name] = -0.01
    with pytest.raises(ParameterError) as info:
        plan_scurve(**args)
    err = info.value
    assert (err.field, err.value) == (name, -0.01)
    assert str(err).endswith("must be >= 0 (motion is forward only)")


@pytest.mark.parametrize("name", ["vmax", "amax", "jmax"])
def test_a_limit_not_positive_is_infeasible_by_its_name(name: str) -> None:
    args = dict(SECTION)
    args[name] = 0.0
    with pytest.raises(InfeasibleProfileError) as info:
        plan_scurve(**args)
    err = info.value
    assert err.condition == f"{name}_not_positive"
    assert err.values == {name: 0.0} and err.nearest_vf is None
    assert str(err) == f"{name}_not_positive: {name} = 0.0 must be > 0"


@pytest.mark.parametrize("name", ["v0", "vf"])
def test_a_speed_above_vmax_is_infeasible_and_one_within_its_tolerance_is_taken(name: str) -> None:
    args = dict(SECTION)
    args[name] = 0.06
    with pytest.raises(InfeasibleProfileError) as info:
        plan_scurve(**args)
    err = info.value
    assert err.condition == f"{name}_above_vmax"
    assert err.values == {name: 0.06, "vmax": 0.05}
    assert str(err) == f"{name}_above_vmax: {name} = 0.06 m/s exceeds vmax = 0.05 m/s"
    args[name] = 0.05 * (1.0 + 1e-12)  # within the stated tolerance: taken as vmax
    p = plan_scurve(**args)
    assert getattr(p, name) == 0.05


@pytest.mark.parametrize(("v0", "vf", "accelerate"), [(0.0, 0.05, True), (0.05, 0.0, False)])
def test_an_unreachable_end_speed_names_the_nearest_reachable_one(
    v0: float, vf: float, accelerate: bool
) -> None:
    length, amax, jmax = 1e-4, 1.0, 20.0
    d_min = min_ramp_distance(min(v0, vf), max(v0, vf), amax, jmax)
    with pytest.raises(InfeasibleProfileError) as info:
        plan_scurve(length, v0, vf, 0.05, amax, jmax)
    err = info.value
    assert err.condition == "vf_not_reachable"
    assert err.values == {"distance": length, "v0": v0, "vf": vf, "min_distance": d_min}
    assert err.nearest_vf is not None
    lo, hi = sorted((v0, err.nearest_vf))
    assert min_ramp_distance(lo, hi, amax, jmax) == pytest.approx(length, rel=1e-9)
    word = "accelerating" if accelerate else "decelerating"
    assert str(err) == (
        f"vf_not_reachable: {word} from v0 = {v0:.9g} to vf = {vf:.9g} m/s needs {d_min:.9g} m, "
        f"the section is {length:.9g} m; nearest feasible vf = {err.nearest_vf:.9g} m/s"
    )


@pytest.mark.parametrize(("v0", "vf"), [(0.08, 0.0), (0.0, 0.08), (0.08, 0.08)])
def test_a_trapezoid_without_a_ramp_has_no_acceleration_there(v0: float, vf: float) -> None:
    """Starting or ending at vmax: no ramp up (or down), so no peak acceleration (deceleration)."""
    p = plan_trapezoid(0.5, v0, vf, 0.08, 0.5)
    assert p.peak_acceleration == (0.0 if v0 == 0.08 else 0.5)
    assert p.peak_deceleration == (0.0 if vf == 0.08 else 0.5)


def test_the_jerk_at_a_phase_boundary_is_the_next_phases() -> None:
    p = plan_scurve(0.3, 0.0, 0.0, 0.05, 1.0, 20.0)
    k = p.knots()
    starts = [k[i, 0] for i in range(7) if p.phase_durations[i] > 0.0]
    _, _, _, j = p.sample(np.array(starts))
    expected = [k[i, 4] for i in range(7) if p.phase_durations[i] > 0.0]
    np.testing.assert_array_equal(j, expected)


@pytest.mark.parametrize("length", [0.0, 1.0, 0.0025])
def test_every_branch_keeps_the_limits_it_was_planned_under(length: float) -> None:
    """No length, exactly 1 m (a cruise at vmax), and the ramp's own length (v0 → vf, no
    cruise): the profile records its limits and ends on the length at vf."""
    v0, vf = (0.0, 0.0) if length != 0.0025 else (0.0, 0.05)
    if length == 0.0025:
        length = min_ramp_distance(v0, vf, 1.0, 20.0)
    p = plan_scurve(length, v0, vf, 0.05, 1.0, 20.0)
    assert (p.vmax, p.amax, p.jmax) == (0.05, 1.0, 20.0)
    assert sum(p.phase_lengths) == pytest.approx(length, rel=1e-12, abs=1e-15)
    if length == 1.0:
        assert p.peak_velocity == 0.05 and p.phase_durations[3] > 0.0
        assert p.duration == pytest.approx(1.0 / 0.05 + 0.05 / 1.0 + 1.0 / 20.0, rel=1e-12)


@pytest.mark.parametrize(("amax", "jmax"), [(1.0, 20.0), (0.5, 0.2), (3.0, 1e4), (0.5, math.inf)])
@pytest.mark.parametrize(
    ("length", "v0", "vf"), [(0.002, 0.0, 0.0), (0.02, 0.01, 0.03), (0.3, 0.2, 0.0), (1e-5, 0.05, 0.05)]
)
def test_the_peak_speed_below_vmax_spends_the_length_on_the_two_ramps(
    length: float, v0: float, vf: float, amax: float, jmax: float
) -> None:
    """Too short to cruise at vmax: no cruise, and the ramps v0 → vp → vf cover the length
    exactly (the peak speed's Newton solve, against the ramp distance of its definition)."""
    vmax = 10.0
    p = (
        plan_scurve(length, v0, vf, vmax, amax, jmax)
        if not math.isinf(jmax)
        else plan_trapezoid(length, v0, vf, vmax, amax)
    )
    vp = p.peak_velocity
    assert max(v0, vf) < vp < vmax
    ramps = min_ramp_distance(v0, vp, amax, jmax) + min_ramp_distance(vf, vp, amax, jmax)
    assert ramps == pytest.approx(length, rel=1e-12)
    assert p.phase_durations[3] == pytest.approx(0.0, abs=1e-12 * p.duration)


def test_a_section_as_long_as_its_ramp_keeps_its_limits() -> None:
    """v0 → vf over exactly the ramp's distance, below vmax (no rise, no cruise): the branch that
    builds the bare ramp records the limits too."""
    length = min_ramp_distance(0.0, 0.03, 1.0, 20.0)
    p = plan_scurve(length, 0.0, 0.03, 0.05, 1.0, 20.0)
    assert (p.vmax, p.amax, p.jmax) == (0.05, 1.0, 20.0)
    assert p.peak_velocity == 0.03 and p.phase_durations[3] == 0.0
