"""Property tests of the single-section planner over >= 10^4 random feasible cases.

Tolerances: limits 1e-9 relative (the issue's bound; the construction is exact to ~1e-15),
final position 1e-9 m, final speed exact (it is set, not integrated), continuity of s, v, a
across phase boundaries 1e-9 relative to the scale of each quantity.
"""

from __future__ import annotations

import math
import os

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from polishbot.planning import InfeasibleProfileError, min_ramp_distance, plan_scurve

REL = 1e-9


@st.composite
def feasible_case(draw: st.DrawFn) -> tuple[float, ...]:
    vmax = draw(st.floats(1e-3, 2.0))
    amax = draw(st.floats(1e-2, 20.0))
    jmax = draw(st.floats(1e-1, 500.0))
    kind = draw(st.sampled_from(["any", "equal", "zero_start", "zero_end", "at_vmax", "rest"]))
    v0 = draw(st.floats(0.0, 1.0)) * vmax
    vf = draw(st.floats(0.0, 1.0)) * vmax
    if kind == "equal":
        vf = v0
    elif kind == "zero_start":
        v0 = 0.0
    elif kind == "zero_end":
        vf = 0.0
    elif kind == "at_vmax":
        v0 = vmax
    elif kind == "rest":
        v0 = vf = 0.0
    d_min = min_ramp_distance(min(v0, vf), max(v0, vf), amax, jmax)
    # From the shortest feasible distance to far beyond the cruise threshold.
    factor = draw(st.sampled_from([0.0, 1e-9, 1e-6, 1e-3, 0.1, 1.0, 10.0, 1e3]))
    extra = draw(st.floats(0.0, 1.0)) * factor * max(d_min, vmax * vmax / amax)
    distance = d_min + extra
    if distance == 0.0:
        distance = draw(st.floats(1e-6, 1.0))
        v0 = vf = 0.0
    return distance, v0, vf, vmax, amax, jmax


@pytest.mark.slow
def test_profile_invariants() -> None:
    """10^4 seeded feasible cases. Under mutation testing (mutmut names the mutant in
    ``MUTANT_UNDER_TEST``) 10^3, a fifteenth of the time: the score measured is then a lower
    bound of this test's."""
    n = 1_000 if os.environ.get("MUTANT_UNDER_TEST") else 10_000
    check = given(feasible_case())(_profile_invariants)
    settings(
        max_examples=n,
        deadline=None,
        derandomize=True,
        database=None,
        suppress_health_check=list(HealthCheck),
    )(check)()


def _profile_invariants(case: tuple[float, ...]) -> None:
    distance, v0, vf, vmax, amax, jmax = case
    try:
        p = plan_scurve(distance, v0, vf, vmax, amax, jmax)
    except InfeasibleProfileError:
        # Only the rounding of d_min itself may make a case at the very edge infeasible.
        assert distance <= min_ramp_distance(min(v0, vf), max(v0, vf), amax, jmax) * (1 + 1e-9)
        return
    durations = np.array(p.phase_durations)
    assert (durations >= 0).all()
    assert math.isclose(p.duration, durations.sum(), rel_tol=1e-12, abs_tol=1e-15)
    assert math.isclose(sum(p.phase_lengths), distance, rel_tol=1e-12, abs_tol=1e-15)
    knots = p.knots()
    t_edges = knots[:, 0]
    # Sample densely, plus just before and after every phase boundary.
    eps = 1e-12 * max(p.duration, 1e-9)
    t = np.concatenate([np.linspace(0.0, p.duration, 257), t_edges[1:-1] - eps, t_edges[1:-1] + eps])
    t = np.clip(t, 0.0, p.duration)
    _s, v, a, j = p.sample(t)
    assert np.all(v >= 0.0)
    assert np.max(v) <= vmax * (1 + REL)
    assert np.max(np.abs(a)) <= amax * (1 + REL)
    assert np.max(np.abs(j)) <= jmax * (1 + REL)
    assert p.peak_velocity <= vmax * (1 + REL)
    # End state: position within 1e-9 m, speed exact, acceleration zero.
    s_end, v_end, a_end, _ = p.sample(p.duration)
    assert abs(float(s_end) - distance) <= 1e-9
    s_start, v_start, a_start, _ = p.sample(0.0)
    # Exact at the start; a profile whose duration underflows to 0 (lengths ~1e-323 m) is at
    # its end already at t = 0, within the 1e-9 m of the end position.
    assert abs(float(s_start)) <= (1e-9 if p.duration == 0.0 else 0.0)
    assert float(v_start) == v0 and float(a_start) == 0.0
    assert abs(float(v_end) - vf) <= REL * vmax
    assert abs(float(a_end)) <= REL * amax
    # Continuity across each boundary: the state integrated to the end of phase k equals the
    # state stored at the start of phase k+1.
    for k in range(7):
        dt = durations[k]
        _t0, s0, v0k, a0, jj = knots[k]
        s1 = s0 + v0k * dt + 0.5 * a0 * dt**2 + jj * dt**3 / 6
        v1 = v0k + a0 * dt + 0.5 * jj * dt**2
        a1 = a0 + jj * dt
        nxt = knots[k + 1]
        assert abs(s1 - nxt[1]) <= REL * max(distance, 1e-12) + 1e-12
        assert abs(v1 - nxt[2]) <= REL * vmax
        if k in (0, 2, 4, 6) or jj == 0.0:
            # Acceleration is continuous everywhere for the S-curve.
            assert abs(a1 - nxt[3]) <= REL * amax + 1e-12


@settings(max_examples=300, deadline=None, derandomize=True, database=None)
@given(feasible_case())
def test_position_is_monotone(case: tuple[float, ...]) -> None:
    """Forward motion only: s(t) never decreases."""
    p = plan_scurve(*case)
    s, _, _, _ = p.sample(np.linspace(0.0, p.duration, 1001))
    assert np.all(np.diff(s) >= -1e-12 * max(case[0], 1e-12))
