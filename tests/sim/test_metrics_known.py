"""Every summary key of a job computed on a hand-built log with known answers: contact spells, a
known wall-mode ringing after a junction, a known removal profile, known fault episodes, known
actuator use and tool-angle errors. Each expected value comes from a formula written here, not
from the code under test, so that a metric that silently becomes a constant (contact counted at
zero force, a vibration window of nothing, a removal shifted by a bin, uniformity as max/max)
fails."""

from __future__ import annotations

import math

import numpy as np
import pytest

from polishbot.environment import Surface
from polishbot.geometry import Line, Path
from polishbot.planning import PathLimits, plan_path
from polishbot.sim.closed_loop import LoopLog
from polishbot.sim.job import JobResult, _metrics
from polishbot.sim.scenario import Scenario, default_scenario_text

SC = Scenario.from_toml_text(default_scenario_text())
FD = SC.control.desired_force_N
DT = 1e-3
WALL = Surface.from_path(Path((Line((0.6, 0.313), (1.2, 0.313)),)))  # straight, γ = 0
PLAN = plan_path(Path((Line((0.7, 0.313), (0.8, 0.313)),)), [0.05], PathLimits(amax=1.0, jmax=20.0))
TRAJ = PLAN.sample(DT)
N = len(TRAJ.t)
#: Rows of the hand-built log: 100 of approach (phase 0), then the feed, one row per planned sample.
PRE = 100


def build(force: np.ndarray, wall_mode: np.ndarray | None = None, **extra: object) -> JobResult:
    """Return a JobResult whose log has ``force`` over the feed's rows (after PRE approach rows of
    zero force), the tool exactly on the planned points, γ commanded = the wall's."""
    n = PRE + N
    fn = np.concatenate([np.zeros(PRE), force])
    plan_index = np.concatenate([np.zeros(PRE, dtype=np.int64), np.arange(N)])
    phase = np.concatenate([np.zeros(PRE, dtype=np.int8), np.full(N, 2, dtype=np.int8)])
    touch = TRAJ.point[plan_index].copy()
    kw: dict[str, object] = {
        "t": np.arange(n) * DT,
        "q": np.zeros((n, 3)),
        "q_ref": np.zeros((n, 3)),
        "u": np.zeros((n, 3)),
        "normal_force": fn,
        "bite": np.zeros(n),
        "path_error": np.zeros(n),
        "wall_mode": np.zeros(n) if wall_mode is None else wall_mode,
        "saturated": np.zeros(n, dtype=bool),
        "sensed": np.zeros(n, dtype=bool),
        "gamma_cmd": np.zeros(n),
        "correction": np.zeros(n),
        "touch": touch,
        "phase": phase,
        "plan_index": plan_index,
        "tool_centre": touch.copy(),
        "force_peak": float(fn.max()),
    }
    kw.update(extra)
    log = LoopLog(**kw)  # type: ignore[arg-type]
    junctions = (float(TRAJ.t[N // 2]),)  # a junction in the middle of the feed
    res = JobResult(SC, TRAJ, log, junctions, real_wall=WALL)
    object.__setattr__(res, "metrics", _metrics(res, PLAN.cycle_time))
    return res


def test_contact_fraction_counts_positive_forces_of_the_feed_only() -> None:
    force = np.full(N, FD)
    force[10:30] = 0.0  # a 20-sample loss of contact
    force[200:205] = 0.0  # and a 5-sample one
    m = build(force).metrics
    assert m["contact_fraction"] == pytest.approx((N - 25) / N)
    assert m["faults"]["contact_lost"] == 2


def test_force_errors_and_peaks_against_their_formulas() -> None:
    rng = np.random.default_rng(4)
    force = FD + rng.normal(0.0, 0.3, N)
    force[50] = FD + 7.0
    m = build(force).metrics
    err = force - FD
    assert m["force_error_rms_N"] == pytest.approx(math.sqrt(float(np.mean(err**2))), rel=1e-12)
    assert m["force_error_max_N"] == pytest.approx(7.0, rel=1e-12)
    assert m["force_peak_N"] == pytest.approx(FD + 7.0)
    # The first touch: the peak from the approach through the feed's first 0.2 s.
    assert m["first_touch_peak_N"] == pytest.approx(float(np.max(force[: round(0.2 / DT)])))


def test_residual_vibration_is_the_ringing_after_the_junction_beyond_the_quasi_static_part() -> None:
    """The wall mode = −F/k_s (quasi-static) + a ringing of amplitude 3 µm starting at the
    junction and decaying; before the junction only the quasi-static part: the metric is the
    ringing's largest amplitude within 0.2 s of the junction, 3 µm, in mm."""
    force = np.full(N, FD)
    ks = SC.wall_mode.stiffness
    w = np.concatenate([np.zeros(PRE), -force / ks])
    j0 = PRE + N // 2
    t = np.arange(len(w) - j0) * DT
    w[j0:] += 3e-6 * np.exp(-t / 0.05) * np.cos(2 * np.pi * 120 * t)
    m = build(force, wall_mode=w).metrics
    assert m["residual_vibration_mm"][0] == pytest.approx(3e-3, rel=1e-9)
    flat = build(force, wall_mode=np.concatenate([np.zeros(PRE), -force / ks])).metrics
    assert flat["residual_vibration_mm"][0] == pytest.approx(0.0, abs=1e-15)


def test_removal_profile_bins_and_uniformity() -> None:
    """Preston's Σ F·v·dt in 5 mm bins of the planned arc length: with the force doubled over the
    first 20 mm, the bins there hold twice what the same feed removes elsewhere."""
    force = np.full(N, FD)
    first = TRAJ.s < 0.02
    force[first] = 2 * FD
    res = build(force)
    centres, depth = res.removal
    edges = np.arange(0.0, TRAJ.s[-1] + 0.005, 0.005)
    expected = np.zeros(len(edges) - 1)
    for k in range(N):  # bin b holds edges[b] <= s < edges[b + 1] (the last one also its end)
        b = next((i for i in range(len(expected)) if edges[i] <= TRAJ.s[k] < edges[i + 1]), len(expected) - 1)
        expected[b] += force[k] * TRAJ.v[k] * DT
    np.testing.assert_allclose(depth, expected, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(centres, edges[:-1] + 0.0025)
    covered = expected[expected > 0]
    assert res.metrics["removal_uniformity"] == pytest.approx(covered.min() / covered.max(), rel=1e-12)
    assert 0.0 < res.metrics["removal_uniformity"] < 1.0


def test_fault_episodes_saturation_and_actuator_ratio() -> None:
    force = np.full(N, FD)
    force[0:5] = 5.0  # the landing's tail: not yet settled, no excursion
    force[300:310] = 2.0 * FD  # an excursion after settling (> F_d/2 off)
    force[600:605] = 0.2 * FD
    saturated = np.zeros(PRE + N, dtype=bool)
    saturated[PRE + 100 : PRE + 140] = True
    saturated[PRE + 500 : PRE + 510] = True
    u = np.zeros((PRE + N, 3))
    u[PRE + 400, 1] = 0.5 * SC.robot.tau2_max
    u[PRE + 401, 2] = -0.75 * SC.robot.tau3_max
    m = build(force, saturated=saturated, u=u).metrics
    assert m["faults"]["force_excursion"] == 2
    assert m["faults"]["saturation"] == 2
    assert m["saturation_time_s"] == pytest.approx(50 * DT)
    assert m["peak_actuator_ratio"] == pytest.approx(0.75)


def test_tool_angle_error_and_outcome_keys() -> None:
    """The commanded tool angle 0.5° off the straight wall's γ = 0 over the whole feed: its RMS is
    0.5°; a completed job's outcome keys, cycle and polished fraction."""
    gamma_cmd = np.full(PRE + N, math.radians(0.5))
    m = build(np.full(N, FD), gamma_cmd=gamma_cmd).metrics
    assert m["tool_angle_error_rms_deg"] == pytest.approx(0.5, rel=1e-9)
    assert m["status"] == "completed" and m["abort_reason"] is None
    assert m["polished_fraction"] == pytest.approx(1.0)
    assert m["cycle_time_s"] == pytest.approx((PRE + N) * DT)
    assert m["polish_time_s"] == pytest.approx(PLAN.cycle_time)
    assert m["scan_time_s"] is None and m["profile_error_rms_mm"] is None
    jerk = np.diff(TRAJ.a) / np.diff(TRAJ.t)
    assert m["jerk_peak_m_s3"] == pytest.approx(float(np.max(np.abs(jerk))))
    assert m["jerk_rms_m_s3"] == pytest.approx(math.sqrt(float(np.mean(jerk**2))))


def test_a_job_stopped_in_the_approach_reports_nothing_polished() -> None:
    """No feed rows at all: the polishing's metrics are null or zero, never NaN."""
    from polishbot.sim.blocks import AbortReason

    reason = AbortReason("no_contact", "no contact", 0.09, 0.7, 0.0, 0.0)
    n = PRE
    log = LoopLog(
        t=np.arange(n) * DT, q=np.zeros((n, 3)), q_ref=np.zeros((n, 3)), u=np.zeros((n, 3)),
        normal_force=np.zeros(n), bite=np.zeros(n), path_error=np.zeros(n), wall_mode=np.zeros(n),
        saturated=np.zeros(n, dtype=bool), sensed=np.zeros(n, dtype=bool), gamma_cmd=np.zeros(n),
        correction=np.zeros(n), touch=np.tile(TRAJ.point[0], (n, 1)), phase=np.zeros(n, dtype=np.int8),
        plan_index=np.zeros(n, dtype=np.int64), status="aborted", abort_reason=reason,
    )  # fmt: skip
    res = JobResult(SC, TRAJ, log, (), real_wall=WALL)
    m = _metrics(res, PLAN.cycle_time)
    assert m["status"] == "aborted" and m["abort_reason"]["what"] == "no_contact"
    assert m["polished_fraction"] == 0.0 and m["contact_fraction"] == 0.0
    assert m["force_error_rms_N"] is None and m["path_error_rms_mm"] is None
    assert m["tool_angle_error_rms_deg"] is None
