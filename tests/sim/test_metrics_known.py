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
from polishbot.sim.job import JobResult
from polishbot.sim.job.metrics import job_metrics
from polishbot.sim.job.scenario import Scenario, default_scenario_text
from polishbot.sim.loop import LoopLog

SC = Scenario.from_toml_text(default_scenario_text("ideal"))
FD = SC.control.desired_force_N
DT = 1e-3
WALL = Surface.from_path(Path((Line((0.6, 0.313), (1.2, 0.313)),)))  # straight, γ = 0
PLAN = plan_path(Path((Line((0.7, 0.313), (0.8, 0.313)),)), [0.05], PathLimits(amax=1.0, jmax=20.0))
TRAJ = PLAN.sample(DT)
N = len(TRAJ.t)
#: Rows of the hand-built log: 100 of approach (phase 0), then the feed, one row per planned sample.
PRE = 100


def build(
    force: np.ndarray,
    wall_mode: np.ndarray | None = None,
    junctions: tuple[float, ...] | None = None,
    scenario: Scenario = SC,
    extra_result: dict[str, object] | None = None,
    **extra: object,
) -> JobResult:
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
    if junctions is None:
        junctions = (float(TRAJ.t[N // 2]),)  # a junction in the middle of the feed
    parts: dict[str, object] = {"real_wall": WALL, **(extra_result or {})}
    return JobResult.measured(scenario, TRAJ, log, junctions, PLAN.cycle_time, **parts)


def _metrics(res: JobResult, polish_time: float) -> dict[str, object]:
    """The metrics alone (:func:`job_metrics` returns them with the removal)."""
    return job_metrics(res, polish_time)[0]


def _binned(s: np.ndarray, removal: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Return the 5 mm bins' edges along the plan and each bin's summed ``removal`` (one value
    per planned sample at arc length ``s``): bin b holds edges[b] <= s < edges[b + 1], the last
    one also the plan's end."""
    edges = np.arange(0.0, s[-1] + 0.005, 0.005)
    out = np.zeros(len(edges) - 1)
    for k in range(len(s)):
        b = next((i for i in range(len(out)) if edges[i] <= s[k] < edges[i + 1]), len(out) - 1)
        out[b] += removal[k]
    return edges, out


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
    edges, expected = _binned(TRAJ.s, force * TRAJ.v * DT)
    np.testing.assert_allclose(depth, expected, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(centres, edges[:-1] + 0.0025)
    # The plan ends exactly on a bin's edge: its last sample, at rest but for round-off, falls
    # alone into a last bin and is not counted as polished.
    assert 0.0 < expected[-1] < 1e-12 * expected.max()
    covered = expected[:-1]
    assert res.metrics["removal_uniformity"] == pytest.approx(covered.min() / covered.max(), rel=1e-12, abs=0)
    assert res.metrics["removal_uniformity"] == pytest.approx(0.5, rel=0.05)  # doubled over 20 mm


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
    from polishbot.sim.loop.blocks.supervisor import AbortReason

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


#: Every key of the summary (docs/simulation.md), and no other.
KEYS = {
    "status", "abort_reason", "cycle_time_s", "scan_time_s", "profile_error_rms_mm", "profile_error_max_mm",
    "polish_time_s", "polished_fraction", "force_peak_N", "first_touch_peak_N", "path_error_rms_mm",
    "path_error_max_mm", "force_error_rms_N", "force_error_max_N", "contact_fraction",
    "gamma_estimation_rms_deg", "tool_angle_error_rms_deg", "jerk_rms_m_s3", "jerk_peak_m_s3",
    "residual_vibration_mm", "peak_actuator_ratio", "saturation_time_s", "substeps_used", "feeds_used_m_s",
    "removal_uniformity", "contact_radius_mm", "peak_pressure_MPa", "shell_modes_hz", "shell_modes_waves",
    "faults", "seed", "version",
}  # fmt: skip


def test_the_summary_holds_exactly_its_keys_and_the_runs_identity() -> None:
    from types import SimpleNamespace

    from polishbot import __version__

    steps = SimpleNamespace(substeps=3)
    m = build(np.full(N, FD), extra_result={"steps": steps, "plan": PLAN}).metrics
    assert set(m) == KEYS
    assert m["seed"] == SC.seed and m["version"] == __version__
    assert m["substeps_used"] == 3
    assert m["feeds_used_m_s"] == [pytest.approx(0.05)]
    bare = build(np.full(N, FD)).metrics
    assert bare["substeps_used"] is None and bare["feeds_used_m_s"] is None
    other = build(np.full(N, FD), scenario=SC.model_copy(update={"seed": 77})).metrics
    assert other["seed"] == 77


def test_small_forces_count_as_contact_and_the_path_error_is_the_logs() -> None:
    """A force of 0.5 N is contact; zero is not. The path error's RMS and max over the feed only
    (the approach's rows, 9 mm off, are not counted)."""
    force = np.full(N, FD)
    force[:100] = 0.5
    force[100:150] = 0.0
    path_error = np.concatenate([np.full(PRE, 9e-3), np.linspace(0.0, 2e-4, N)])
    m = build(force, path_error=path_error).metrics
    assert m["contact_fraction"] == pytest.approx((N - 50) / N)
    feed = path_error[PRE:]
    assert m["path_error_rms_mm"] == pytest.approx(1e3 * math.sqrt(float(np.mean(feed**2))), rel=1e-12)
    assert m["path_error_max_mm"] == pytest.approx(0.2, rel=1e-12)


def test_the_force_error_is_taken_against_the_set_point_of_each_row() -> None:
    """With a dwell plan's set point per row (force_ref), the error is F_n − F_ref, not F_n − F_d."""
    ref = np.concatenate([np.full(PRE, FD), FD + np.linspace(-5.0, 15.0, N)])
    force = ref[PRE:] + 0.25
    m = build(force, force_ref=ref).metrics
    assert m["force_error_rms_N"] == pytest.approx(0.25, rel=1e-9)
    assert m["force_error_max_N"] == pytest.approx(0.25, rel=1e-9)
    # Excursions count against the row's set point too: none here.
    assert m["faults"]["force_excursion"] == 0


def test_the_vibration_window_is_the_two_tenths_after_the_junction_only() -> None:
    """A larger wiggle 0.3 s after the junction is outside its window; a junction after the feed
    (no rows in its window) reports 0."""
    force = np.full(N, FD)
    ks = SC.wall_mode.stiffness
    w = np.concatenate([np.zeros(PRE), -force / ks])
    j0 = PRE + N // 2
    w[j0 + 50] += 2e-6  # within 0.2 s: counted
    w[j0 + 300] += 9e-6  # 0.3 s after: not
    w[j0 - 30] += 9e-6  # before the junction: not
    late = float(TRAJ.t[-1]) + 1.0
    m = build(force, wall_mode=w, junctions=(float(TRAJ.t[N // 2]), late)).metrics
    assert m["residual_vibration_mm"][0] == pytest.approx(2e-3, rel=1e-9)
    assert m["residual_vibration_mm"][1] == 0.0


def test_uniformity_counts_the_covered_bins_only_and_is_zero_without_any() -> None:
    """A 30 mm stretch without contact leaves bins with no removal: the uniformity is taken over
    the bins that were polished (those within the stretch would make it 0). No contact at all: 0."""
    force = np.full(N, FD)
    gap = (TRAJ.s > 0.04) & (TRAJ.s < 0.07)
    force[gap] = 0.0
    force[TRAJ.s < 0.02] = 1.5 * FD
    res = build(force)
    depth = res.removal[1]
    assert (depth == 0).any()
    covered = depth[depth > 1e-6 * depth.max()]
    assert len(covered) < len(depth) - 5
    assert res.metrics["removal_uniformity"] == pytest.approx(covered.min() / covered.max(), rel=1e-12, abs=0)
    assert res.metrics["removal_uniformity"] > 0.3
    assert build(np.zeros(N)).metrics["removal_uniformity"] == 0.0


def test_the_first_touch_window_and_a_touch_without_force() -> None:
    """The first-touch peak spans the approach and the feed's first 0.2 s: a spike at 0.15 s
    counts, one at 0.5 s does not; without any force it is 0."""
    force = np.full(N, FD)
    force[150] = 31.0
    force[round(0.2 / DT)] = 38.0  # the first row past the window
    force[500] = 45.0
    m = build(force).metrics
    assert m["first_touch_peak_N"] == pytest.approx(31.0)
    assert m["force_peak_N"] == pytest.approx(45.0)
    assert build(np.zeros(N)).metrics["first_touch_peak_N"] == 0.0


def test_fault_episodes_at_their_exact_thresholds() -> None:
    """Settled means within 10 % of F_d, an excursion beyond 50 % (strictly), counted after the
    first touch: a force exactly F_d ± F_d/2 is no excursion; a loss before the first touch is no
    contact loss; a spell that starts on the first row counts."""
    force = np.full(N, FD)
    force[:40] = 0.0  # the feed starts before the touch: not a loss
    force[40:60] = 0.5 * FD  # touched, not settled yet
    force[100:110] = 1.5 * FD  # exactly F_d/2 off: not an excursion
    force[200:210] = 1.5 * FD + 1e-9  # beyond: one
    force[300:305] = 0.0  # a loss after the touch: one, and an excursion too (F_d off)
    saturated = np.zeros(PRE + N, dtype=bool)
    saturated[0] = True  # a one-row saturation spell on the very first row
    m = build(force, saturated=saturated).metrics
    assert m["faults"]["force_excursion"] == 2
    assert m["faults"]["contact_lost"] == 1
    assert m["faults"]["saturation"] == 1
    # Settling starts only within 10 % of F_d: a first touch at 1.09 F_d settles at once, so an
    # excursion right after counts; at 1.1 F_d exactly it has not settled.
    f2 = np.full(N, 1.1 * FD)
    f2[10:20] = 2.0 * FD
    assert build(f2).metrics["faults"]["force_excursion"] == 0
    f3 = np.full(N, 1.09 * FD)
    f3[10:20] = 2.0 * FD
    assert build(f3).metrics["faults"]["force_excursion"] == 1


def test_the_estimators_gamma_error_over_the_estimates_used_in_the_feed() -> None:
    """γ RMS over the valid estimates of the feed's rows against the real wall's γ (0 here) at the
    plan's point: an estimate off by 1° where valid; invalid ones and those of the approach, off by
    30°, are not counted."""
    rows = np.arange(0, PRE + N, 10)
    valid = np.ones(len(rows), dtype=bool)
    gamma = np.full(len(rows), math.radians(1.0))
    gamma[rows < PRE] = math.radians(30.0)
    valid[5 + PRE // 10 :: 7] = False
    gamma[5 + PRE // 10 :: 7] = math.radians(30.0)
    m = build(
        np.full(N, FD), est_index=rows, est_valid=valid, est_gamma=gamma, est_point=np.zeros((len(rows), 2))
    ).metrics
    assert m["gamma_estimation_rms_deg"] == pytest.approx(1.0, rel=1e-9)
    none_valid = build(
        np.full(N, FD), est_index=rows, est_valid=np.zeros(len(rows), dtype=bool), est_gamma=gamma
    )
    assert none_valid.metrics["gamma_estimation_rms_deg"] is None
    assert build(np.full(N, FD)).metrics["gamma_estimation_rms_deg"] is None


def test_a_scanned_jobs_scan_time_and_profile_error() -> None:
    """After a scan: its time is the record's duration plus the probes' time, added to the cycle;
    the profile error is the scanned profile's distance to the real wall (points 0.1 and 0.3 mm off
    the straight wall: RMS √((0.1² + 0.3²)/2), max 0.3 mm)."""
    from types import SimpleNamespace

    pts = np.array([[0.8, 0.313 - 1e-4], [0.9, 0.313 + 3e-4]])
    scan = SimpleNamespace(
        record=SimpleNamespace(duration=12.5), probes=2, profile=SimpleNamespace(points=pts)
    )
    m = build(np.full(N, FD), extra_result={"scan": scan}).metrics
    probe = SC.scan.probe_time_s
    assert m["scan_time_s"] == pytest.approx(12.5 + 2 * probe)
    assert m["cycle_time_s"] == pytest.approx((PRE + N) * DT + 12.5 + 2 * probe)
    assert m["profile_error_rms_mm"] == pytest.approx(math.sqrt((0.1**2 + 0.3**2) / 2), rel=1e-6)
    assert m["profile_error_max_mm"] == pytest.approx(0.3, rel=1e-6)


def test_a_spindle_adds_its_surface_speed_to_the_removal() -> None:
    """With the tool tilted by φ from the normal and a spindle of ω_s, the sliding speed is
    √(v² + (ω_s·r·sin φ)²): each bin's removal grows by that factor."""
    phi, rpm = math.radians(12.0), 600.0
    spun = SC.model_copy(update={"tool": SC.tool.replace(spindle_rpm=rpm)})
    gamma_cmd = np.full(PRE + N, phi)
    base = build(np.full(N, FD), gamma_cmd=gamma_cmd).removal[1]
    res = build(np.full(N, FD), gamma_cmd=gamma_cmd, scenario=spun)
    ws = rpm * 2 * math.pi / 60
    v = TRAJ.v
    factor = np.sqrt(v**2 + (ws * SC.robot.r * math.sin(phi)) ** 2) / np.where(v > 0, v, np.inf)
    _, expected = _binned(TRAJ.s, FD * np.sqrt(v**2 + (ws * SC.robot.r * math.sin(phi)) ** 2) * DT)
    np.testing.assert_allclose(res.removal[1], expected, rtol=1e-12)
    assert (res.removal[1] > base).all() and factor.max() > 1.0


@pytest.mark.parametrize(
    ("angle", "wrapped"), [(0.5, 0.5), (3 * math.pi / 2, -math.pi / 2), (-3.5, 2 * math.pi - 3.5)]
)
def test_angles_wrap_to_minus_pi_pi(angle: float, wrapped: float) -> None:
    from polishbot.sim.job.metrics import _wrap

    assert float(_wrap(np.array(angle))) == pytest.approx(wrapped, abs=1e-12)


def test_the_touch_and_settling_start_at_their_first_rows() -> None:
    """The first touch may be a fraction of a newton: a loss right after it counts. A loss one row
    after the first touch counts; an excursion one row after settling counts; a dip to 0.5 N is
    no loss of contact."""
    f = np.full(N, FD)
    f[:10], f[10:20] = 0.5, 0.0  # touched at 0.5 N, then lost
    assert build(f).metrics["faults"]["contact_lost"] == 1
    f = np.full(N, FD)
    f[1:5] = 0.0  # touched on row 0 only, then lost
    assert build(f).metrics["faults"]["contact_lost"] == 1
    f = np.full(N, FD)
    f[1:3] = 2.0 * FD  # settled on row 0, off by F_d on rows 1-2
    assert build(f).metrics["faults"]["force_excursion"] == 1
    f = np.full(N, FD)
    f[100:120] = 0.5  # a light touch, never lost
    assert build(f).metrics["faults"]["contact_lost"] == 0


#: A wall tilted by 0.2 rad, and the same plan along it.
TILT = 0.2
_T0, _T1 = np.array([0.7, 0.3]), np.array([0.7, 0.3]) + 0.1 * np.array([math.cos(TILT), math.sin(TILT)])
TILTED_WALL = Surface.from_path(Path((Line(tuple(_T0 - 0.1 * (_T1 - _T0) / 0.1), tuple(_T1 + (_T1 - _T0))),)))
TILTED_TRAJ = plan_path(
    Path((Line(tuple(_T0), tuple(_T1)),)), [0.05], PathLimits(amax=1.0, jmax=20.0)
).sample(DT)


def test_angle_errors_are_taken_against_a_tilted_walls_gamma() -> None:
    """On a wall at γ = 0.2 rad: a tool commanded at γ + 0.5° has an error of 0.5°, an estimate of
    γ + 1° an error of 1°; a spindle's tilt is the commanded angle less the wall's."""
    assert len(TILTED_TRAJ.t) == N
    n = PRE + N
    plan_index = np.concatenate([np.zeros(PRE, dtype=np.int64), np.arange(N)])
    touch = TILTED_TRAJ.point[plan_index].copy()
    rows = np.arange(PRE, n, 10)
    log = LoopLog(
        t=np.arange(n) * DT, q=np.zeros((n, 3)), q_ref=np.zeros((n, 3)), u=np.zeros((n, 3)),
        normal_force=np.concatenate([np.zeros(PRE), np.full(N, FD)]), bite=np.zeros(n),
        path_error=np.zeros(n), wall_mode=np.zeros(n), saturated=np.zeros(n, dtype=bool),
        sensed=np.zeros(n, dtype=bool), gamma_cmd=np.full(n, TILT + math.radians(0.5)),
        correction=np.zeros(n), touch=touch, est_index=rows, est_valid=np.ones(len(rows), dtype=bool),
        est_gamma=np.full(len(rows), TILT + math.radians(1.0)), est_point=np.zeros((len(rows), 2)),
        phase=np.concatenate([np.zeros(PRE, dtype=np.int8), np.full(N, 2, dtype=np.int8)]),
        plan_index=plan_index, tool_centre=touch.copy(), force_peak=FD,
    )  # fmt: skip
    spun = SC.model_copy(update={"tool": SC.tool.replace(spindle_rpm=5.0)})
    res = JobResult.measured(spun, TILTED_TRAJ, log, (), 1.0, real_wall=TILTED_WALL)
    m = _metrics(res, 1.0)
    assert m["tool_angle_error_rms_deg"] == pytest.approx(0.5, rel=1e-6)
    assert m["gamma_estimation_rms_deg"] == pytest.approx(1.0, rel=1e-6)
    # The spindle (5 rpm, below 1 rad/s) at the 0.5° tilt: v_rel = √(v² + (ω_s r sin 0.5°)²).
    ws = 5.0 * 2 * math.pi / 60
    v = TILTED_TRAJ.v
    _, expected = _binned(TILTED_TRAJ.s, FD * np.hypot(v, ws * SC.robot.r * math.sin(math.radians(0.5))) * DT)
    np.testing.assert_allclose(res.removal[1], expected, rtol=1e-9)


@pytest.mark.parametrize("scale", [1e-8, 1e3])
def test_uniformity_does_not_depend_on_the_scale_of_the_removal(scale: float) -> None:
    """Min/max is a ratio: the same force profile scaled by any factor gives the same uniformity
    (the threshold of a polished bin is relative to the most removed, not absolute)."""
    force = np.full(N, FD)
    force[TRAJ.s < 0.02] = 2 * FD
    base = build(force).metrics["removal_uniformity"]
    assert build(scale * force).metrics["removal_uniformity"] == pytest.approx(base, rel=1e-9)


def test_the_logged_arc_lengths_are_those_of_the_touch_and_the_wanted_point() -> None:
    """The log keeps the arc lengths on the real wall of the touch and of the planned point
    carried onto it; the γ metrics read them, and give what searching the wall again gives."""
    import dataclasses

    from polishbot.sim.job import run_job

    res = run_job(Scenario.from_toml_text("seed = 3\n[planning]\nfeeds_m_s = [0.4, 0.6, 0.4]\n"))
    log, real = res.log, res.real_wall
    assert log.touch_s is not None and log.wanted_s is not None and real is not None
    np.testing.assert_allclose(real.point(log.touch_s), log.touch, atol=1e-12)
    wanted, _, _ = real.closest(res.trajectory.point[log.plan_index])
    np.testing.assert_array_equal(log.wanted_s, wanted)
    again = dataclasses.replace(res, log=dataclasses.replace(log, touch_s=None, wanted_s=None))
    m, m_again = _metrics(res, res.metrics["polish_time_s"]), _metrics(again, res.metrics["polish_time_s"])
    for key in ("gamma_estimation_rms_deg", "tool_angle_error_rms_deg"):
        assert m[key] == pytest.approx(m_again[key], rel=1e-9, abs=1e-12), key


def test_a_negative_excursion_of_the_wall_is_residual_vibration_too() -> None:
    """The wall mode swinging 5 µm below its quasi-static part and 2 µm above within the window:
    the residual vibration is the larger amplitude, 5 µm, whichever its sign."""
    force = np.full(N, FD)
    ks = SC.wall_mode.stiffness
    w = np.concatenate([np.zeros(PRE), -force / ks])
    j0 = PRE + N // 2
    w[j0 + 20] -= 5e-6
    w[j0 + 40] += 2e-6
    assert build(force, wall_mode=w).metrics["residual_vibration_mm"][0] == pytest.approx(5e-3, rel=1e-9)


@pytest.mark.parametrize("missing", ["est_index", "est_valid", "est_gamma"])
def test_each_estimator_series_missing_on_its_own_gives_no_gamma_error(missing: str) -> None:
    """The γ error needs the estimates' rows, their validity and their γ: without any one of them
    (the other two logged) there is no γ error, and the tool's angle error is still reported."""
    rows = np.arange(0, PRE + N, 10)
    series = {
        "est_index": rows,
        "est_valid": np.ones(len(rows), dtype=bool),
        "est_gamma": np.full(len(rows), math.radians(1.0)),
    }
    full = build(np.full(N, FD), est_point=np.zeros((len(rows), 2)), **series).metrics
    assert full["gamma_estimation_rms_deg"] == pytest.approx(1.0, rel=1e-9)
    series[missing] = None  # type: ignore[assignment]
    m = build(np.full(N, FD), est_point=np.zeros((len(rows), 2)), **series).metrics
    assert m["gamma_estimation_rms_deg"] is None
    assert m["tool_angle_error_rms_deg"] == pytest.approx(0.0, abs=1e-12)


@pytest.mark.parametrize("missing", ["touch", "gamma_cmd"])
def test_each_tool_series_missing_on_its_own_gives_no_angle_errors(missing: str) -> None:
    """The tool angle's error needs where the tool touched and the angle commanded: without
    either neither angle error is reported (the plan's rows every log has)."""
    rows = np.arange(0, PRE + N, 10)
    series: dict[str, object] = {
        "est_index": rows,
        "est_valid": np.ones(len(rows), dtype=bool),
        "est_gamma": np.full(len(rows), math.radians(1.0)),
        "est_point": np.zeros((len(rows), 2)),
    }
    assert build(np.full(N, FD), **series).metrics["tool_angle_error_rms_deg"] == pytest.approx(
        0.0, abs=1e-12
    )
    series[missing] = None
    m = build(np.full(N, FD), **series).metrics
    assert m["gamma_estimation_rms_deg"] is None and m["tool_angle_error_rms_deg"] is None


def test_a_bin_is_polished_above_a_millionth_of_the_most() -> None:
    """removal_uniformity: a bin holding 1.5 millionths of the most counts (it is the minimum),
    one holding half a millionth does not; nothing polished is 0."""
    from polishbot.sim.job.metrics import removal_uniformity

    assert removal_uniformity(np.array([1.0, 1.5e-6, 0.5])) == pytest.approx(1.5e-6)
    assert removal_uniformity(np.array([1.0, 0.5e-6, 0.5])) == pytest.approx(0.5)
    assert removal_uniformity(np.array([1.0, 1e-6, 0.5])) == pytest.approx(0.5)  # exactly: not
    assert removal_uniformity(np.zeros(4)) == 0.0 and removal_uniformity(np.zeros(0)) == 0.0
