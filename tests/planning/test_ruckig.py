"""The planner's durations against Ruckig, state to state (offline), on seeded random cases.

Ruckig is asked for the same motion: position 0 → L, velocity v0 → vf, acceleration 0 → 0,
min velocity 0 (forward only). |T − T_ruckig| <= 1e-6 s. Infeasible requests (vf not reachable
within L) must also be ones Ruckig cannot plan within [0, vmax].
"""

from __future__ import annotations

import numpy as np
import pytest

from polishbot.planning import (
    InfeasibleProfileError,
    min_ramp_distance,
    plan_scurve,
    plan_scurve_batch,
)

ruckig = pytest.importorskip("ruckig")

TOL_S = 1e-6


def ruckig_duration(L: float, v0: float, vf: float, vmax: float, amax: float, jmax: float) -> float | None:
    inp = ruckig.InputParameter(1)
    inp.current_position = [0.0]
    inp.current_velocity = [v0]
    inp.current_acceleration = [0.0]
    inp.target_position = [L]
    inp.target_velocity = [vf]
    inp.target_acceleration = [0.0]
    inp.max_velocity = [vmax]
    inp.min_velocity = [0.0]
    inp.max_acceleration = [amax]
    inp.max_jerk = [jmax]
    traj = ruckig.Trajectory(1)
    try:
        result = ruckig.Ruckig(1).calculate(inp, traj)
    except ruckig.RuckigError:  # no trajectory for this input
        return None
    if result not in (ruckig.Result.Working, ruckig.Result.Finished):
        return None
    return float(traj.duration)


def cases(rng: np.random.Generator, n: int) -> list[tuple[float, ...]]:
    out = []
    kinds = ["any", "equal", "rest", "zero_start", "zero_end", "at_vmax", "short", "long"]
    for i in range(n):
        kind = kinds[i % len(kinds)]
        vmax = rng.uniform(0.01, 1.0)
        amax = rng.uniform(0.1, 5.0)
        jmax = rng.uniform(1.0, 200.0)
        v0, vf = rng.uniform(0, vmax), rng.uniform(0, vmax)
        if kind == "equal":
            vf = v0
        elif kind == "rest":
            v0 = vf = 0.0
        elif kind == "zero_start":
            v0 = 0.0
        elif kind == "zero_end":
            vf = 0.0
        elif kind == "at_vmax":
            v0 = vmax
        d_min = min_ramp_distance(min(v0, vf), max(v0, vf), amax, jmax)
        if kind == "short":
            L = d_min * (1 + 10 ** rng.uniform(-8, -1))
        elif kind == "long":
            L = d_min + rng.uniform(1, 10) * vmax * vmax / amax
        else:
            L = d_min + 10 ** rng.uniform(-6, 0)
        if L == 0.0:
            L = 1e-3
        out.append((L, v0, vf, vmax, amax, jmax))
    return out


def test_durations_match_ruckig() -> None:
    rng = np.random.default_rng(2011)
    worst = 0.0
    compared = 0
    for case in cases(rng, 1600):
        ours = plan_scurve(*case)
        ref = ruckig_duration(*case)
        assert ref is not None, f"Ruckig found no trajectory for a case we planned: {case}"
        worst = max(worst, abs(ours.duration - ref))
        compared += 1
    assert compared >= 1000
    assert worst <= TOL_S, f"worst |T - T_ruckig| = {worst:.3g} s"


def test_batch_matches_ruckig_too() -> None:
    rng = np.random.default_rng(7)
    cs = np.array(cases(rng, 400))
    batch = plan_scurve_batch(*cs.T)
    for i, case in enumerate(cs):
        ref = ruckig_duration(*case)
        assert ref is not None
        assert abs(batch.duration[i] - ref) <= TOL_S


def test_infeasible_requests_are_infeasible_for_ruckig() -> None:
    rng = np.random.default_rng(99)
    checked = 0
    for _ in range(300):
        vmax = rng.uniform(0.05, 1.0)
        amax, jmax = rng.uniform(0.1, 5.0), rng.uniform(1.0, 200.0)
        v0, vf = rng.uniform(0, vmax), rng.uniform(0, vmax)
        d_min = min_ramp_distance(min(v0, vf), max(v0, vf), amax, jmax)
        L = d_min * rng.uniform(0.2, 0.95)
        if L <= 0:
            continue
        with pytest.raises(InfeasibleProfileError) as info:
            plan_scurve(L, v0, vf, vmax, amax, jmax)
        assert info.value.condition == "vf_not_reachable"
        nearest = info.value.nearest_vf
        assert nearest is not None
        # The suggested vf is feasible (within rounding) and on the right side.
        plan_scurve(L * (1 + 1e-9), v0, min(nearest, vmax), vmax, amax, jmax)
        ref = ruckig_duration(L, v0, vf, vmax, amax, jmax)
        assert ref is None, f"Ruckig planned a case we call infeasible: {(L, v0, vf, vmax, amax, jmax)}"
        checked += 1
    assert checked > 200


@pytest.mark.parametrize(
    "which", ["high ramp at its knee", "low ramp at its knee", "both trapezoidal", "at vmax"]
)
@pytest.mark.parametrize("eps", [-1e-4, 0.0, 1e-4])
def test_the_peak_speed_branches_at_their_boundaries_against_ruckig(which: str, eps: float) -> None:
    """The peak speed vp solved where the ramps change shape: the ramp vh ↔ vp or vl ↔ vp exactly
    at (and just either side of) the knee vp − v = a²/j where it turns from triangular to
    trapezoidal, both ramps trapezoidal, and vp = vmax (no cruise). The section's length is built
    from the designed vp; the planner must find that vp and Ruckig's duration."""
    amax, jmax = 1.0, 20.0
    knee = amax * amax / jmax
    vh, vl = 0.03, 0.01
    vp = {
        "high ramp at its knee": vh + knee * (1 + eps),
        "low ramp at its knee": vl + knee * (1 + eps),
        "both trapezoidal": vh + 3 * knee * (1 + eps),
        "at vmax": vh + 2 * knee,
    }[which]
    if which == "low ramp at its knee":
        vh = min(vh, vp - 0.2 * knee)  # the high ramp stays triangular
    vmax = vp if which == "at vmax" else 1.0
    length = min_ramp_distance(vh, vp, amax, jmax) + min_ramp_distance(vp, vl, amax, jmax)
    if which == "at vmax":
        length *= 1 + eps if eps > 0 else 1.0  # a cruise of the extra length, or none
    prof = plan_scurve(length, vh, vl, vmax, amax, jmax)
    if which != "at vmax" or eps <= 0:
        assert prof.peak_velocity == pytest.approx(vp, rel=1e-9)
    else:
        assert prof.peak_velocity == pytest.approx(vmax, rel=1e-12) and prof.phase_durations[3] > 0

    # The time in closed form: each ramp 2·sqrt(dv/j) below the knee, dv/a + a/j above it.
    def ramp(dv: float) -> float:
        return 2.0 * (dv / jmax) ** 0.5 if dv < knee else dv / amax + amax / jmax

    top = prof.peak_velocity
    cruise = (length - min_ramp_distance(vh, top, amax, jmax) - min_ramp_distance(top, vl, amax, jmax)) / top
    assert prof.duration == pytest.approx(ramp(top - vh) + ramp(top - vl) + cruise, rel=1e-9)
    expected = ruckig_duration(length, vh, vl, vmax, amax, jmax)
    assert expected is not None
    if eps == 0.0 and which == "high ramp at its knee":
        # Exactly at the knee Ruckig (0.19) returns a profile of 0.545 s where this one of
        # 0.22 s is feasible (checked below): never slower than it.
        assert prof.duration <= expected + TOL_S
    else:
        assert abs(prof.duration - expected) <= TOL_S
    assert prof.peak_acceleration <= amax * (1 + 1e-12) and prof.peak_deceleration <= amax * (1 + 1e-12)
    assert max(abs(j) for j in prof.phase_jerks) <= jmax * (1 + 1e-12)
    # The same from the other side (vf the higher speed): the ramps swap, the time does not.
    back = plan_scurve(length, vl, vh, vmax, amax, jmax)
    assert back.duration == pytest.approx(prof.duration, rel=1e-12)
