"""The summary of a job (``summary.json``): each metric computed from the log, the plan and the
scenario alone (docs/simulation.md lists them; tests/sim/test_metrics_known.py holds each one
against an independent formula on hand-built logs)."""

from __future__ import annotations

from typing import Any, Protocol

import numpy as np

from polishbot import __version__, units
from polishbot.environment import Surface
from polishbot.planning import PathPlan, PathTrajectory
from polishbot.sim.job.scenario import Scenario
from polishbot.sim.loop.log import LoopLog

__all__ = ["Measured", "contact_footprint", "job_metrics", "polishing_contact", "removal_uniformity"]


class Measured(Protocol):
    """What the metrics are taken from: a job's scenario, plan, log and walls
    (:class:`~polishbot.sim.job.result.JobResult`'s fields, read only)."""

    @property
    def scenario(self) -> Scenario: ...
    @property
    def trajectory(self) -> PathTrajectory: ...
    @property
    def log(self) -> LoopLog: ...
    @property
    def junction_times(self) -> tuple[float, ...]: ...
    @property
    def real_wall(self) -> Surface | None: ...
    @property
    def drawing(self) -> Surface | None: ...
    @property
    def scan(self) -> Any: ...
    @property
    def steps(self) -> Any: ...
    @property
    def plan(self) -> PathPlan | None: ...
    @property
    def shell(self) -> Any: ...
    @property
    def footprint(self) -> Any: ...


def _rms(x: np.ndarray) -> float | None:
    return float(np.sqrt(np.mean(x**2))) if x.size else None


def _max(x: np.ndarray) -> float | None:
    return float(np.max(x)) if x.size else None


def contact_footprint(res: Measured) -> tuple[np.ndarray, np.ndarray] | None:
    """Return the Hertz contact's radius [m] and peak pressure [Pa] at every row of the log
    (0 off the wall), at the real wall's curvatures where the tool touches; None unless the
    contact law is ``hertz``."""
    from polishbot.sim.job.wall import contact_on_wall
    from polishbot.sim.plant.arm import wall_curvatures
    from polishbot.sim.plant.contact import hertz_footprints

    sc, log, real = res.scenario, res.log, res.real_wall
    if sc.contact.law != "hertz" or real is None or log.touch is None:
        return None
    s = log.touch_s if log.touch_s is not None else real.closest(log.touch)[0]
    km, kh = wall_curvatures(real)
    inv_r = 1.0 / sc.robot.r
    a_rel, b_rel = inv_r - np.interp(s, real.s, km), inv_r - np.interp(s, real.s, kh)
    return hertz_footprints(contact_on_wall(sc), np.maximum(log.normal_force, 0.0), a_rel, b_rel)


def polishing_contact(res: Measured) -> tuple[float, float] | None:
    """Return the Hertz contact's median radius [m] and highest peak pressure [Pa] while the
    pass polished and touched (:func:`contact_footprint`); None with another law or no touch.
    The summary reports them and the full coverage's removal sweeps that radius."""
    fp = res.footprint
    if fp is None:
        return None
    pol = res.log.polishing
    radius, peak = fp[0][pol], fp[1][pol]
    touching = radius > 0.0
    if not touching.any():
        return None
    return float(np.median(radius[touching])), float(peak.max())


def _footprint(res: Measured) -> dict[str, Any]:
    got = polishing_contact(res)
    if got is None:
        return {"contact_radius_mm": None, "peak_pressure_MPa": None}
    return {"contact_radius_mm": units.m_to_mm(got[0]), "peak_pressure_MPa": units.pa_to_mpa(got[1])}


def job_metrics(res: Measured, polish_time: float) -> tuple[dict[str, Any], tuple[Any, Any]]:
    """Return the summary: the job's outcome, then what the polishing did (the rows of the
    feed; the approach, the landing and the retract are counted in the cycle time and the
    peaks only); and the removal along the path, (bin centres s [m], Σ F_n·v·dt per 5 mm bin)."""
    log, traj, sc = res.log, res.trajectory, res.scenario
    fd = sc.control.desired_force_N
    dt = float(traj.t[1] - traj.t[0])
    pol = log.polishing
    assert log.plan_index is not None  # run_closed_loop logs the plan's sample of every row
    idx = log.plan_index[pol]
    fn = log.normal_force[pol]
    f_err = fn - (log.force_ref[pol] if log.force_ref is not None else fd)
    jerk = traj.sampled_jerk
    limits = np.array([sc.robot.f1_max, sc.robot.tau2_max, sc.robot.tau3_max])
    ratio = np.abs(log.u) / limits
    # Residual vibration: the wall mode's largest dynamic amplitude (its deflection beyond the
    # quasi-static −F_n/k_s under the force of the moment) in the 0.2 s of the feed after each
    # junction and after the stop.
    compliance = log.wall_compliance if log.wall_compliance is not None else 1.0 / sc.wall_mode.stiffness
    dynamic = (log.wall_mode + log.normal_force * compliance)[pol]
    t_plan = traj.t[idx]
    residual = []
    for tj in res.junction_times:
        win = (t_plan >= tj) & (t_plan < tj + 0.2)
        residual.append(units.m_to_mm(float(np.max(np.abs(dynamic[win])))) if win.any() else 0.0)
    # Material removal by Preston's law, depth ∝ k·p·|v_rel|·t, accumulated along the path in 5 mm
    # bins; |v_rel| the feed with a spindle's surface speed ω_s·r·sin φ (φ the tool's tilt from the
    # wall's normal where it touches) added in quadrature.
    bins = np.arange(0.0, traj.s[-1] + 0.005, 0.005)
    depth = np.zeros(len(bins) - 1)
    if idx.size:
        v_rel = traj.v[idx]
        spindle = sc.tool.spindle_rpm * 2.0 * np.pi / 60.0
        if (
            spindle > 0.0
            and res.real_wall is not None
            and log.touch is not None
            and log.gamma_cmd is not None
        ):
            tilt = _wrap(log.gamma_cmd[pol] - res.real_wall.gamma(res.real_wall.closest(log.touch[pol])[0]))
            v_rel = np.hypot(v_rel, spindle * sc.robot.r * np.abs(np.sin(tilt)))
        cell = np.clip(np.searchsorted(bins, traj.s[idx], side="right") - 1, 0, len(depth) - 1)
        np.add.at(depth, cell, fn * v_rel * dt)
    uniformity = removal_uniformity(depth)
    gamma_rms, tool_rms = _gamma_errors(res)
    # The first touch: from the approach through the landing and the feed's first 0.2 s.
    first = np.flatnonzero(pol)
    end_first = (first[0] + round(0.2 / dt)) if first.size else len(log.t)
    touch_peak = float(np.max(log.normal_force[:end_first], initial=0.0))
    reason = log.abort_reason
    path_err = log.path_error[pol]
    scan_time, prof_rms, prof_max = None, None, None
    if res.scan is not None:
        assert res.real_wall is not None
        scan_time = float(res.scan.record.duration) + res.scan.probes * res.scenario.scan.probe_time_s
        _, _, dist = res.real_wall.closest(res.scan.profile.points)
        prof_rms = units.m_to_mm(float(np.sqrt(np.mean(dist**2))))
        prof_max = units.m_to_mm(float(np.max(dist)))
    metrics = {
        "status": log.status,
        "abort_reason": None if reason is None else {**reason.as_dict(), **_wall_at_stop(res, reason.s)},
        "cycle_time_s": float(len(log.t) * dt) + (scan_time or 0.0),
        "scan_time_s": scan_time,
        "profile_error_rms_mm": prof_rms,
        "profile_error_max_mm": prof_max,
        "polish_time_s": polish_time,
        "polished_fraction": float(idx.size / len(traj.t)),
        "force_peak_N": float(log.force_peak),
        "first_touch_peak_N": touch_peak,
        "path_error_rms_mm": None if path_err.size == 0 else units.m_to_mm(float(_rms(path_err))),  # type: ignore[arg-type]
        "path_error_max_mm": None if path_err.size == 0 else units.m_to_mm(float(np.max(path_err))),
        "force_error_rms_N": _rms(f_err),
        "force_error_max_N": _max(np.abs(f_err)),
        "contact_fraction": float(np.mean(fn > 0.0)) if fn.size else 0.0,
        "gamma_estimation_rms_deg": gamma_rms,
        "tool_angle_error_rms_deg": tool_rms,
        "jerk_rms_m_s3": float(np.sqrt(np.mean(jerk**2))),
        "jerk_peak_m_s3": float(np.max(np.abs(jerk))),
        "residual_vibration_mm": residual,
        "peak_actuator_ratio": float(np.max(ratio)),
        "saturation_time_s": float(np.sum(log.saturated) * dt),
        "substeps_used": res.steps.substeps if res.steps is not None else None,
        "feeds_used_m_s": [float(p.vmax) for p in res.plan.profiles] if res.plan is not None else None,
        "removal_uniformity": uniformity,
        # the Hertz contact's footprint while polishing (None: another contact law)
        **_footprint(res),
        # the thin shell's lowest modes (None: the wall was the one [wall_mode])
        "shell_modes_hz": None if res.shell is None else [float(f) for f in res.shell.frequencies[:6]],
        "shell_modes_waves": None if res.shell is None else [int(n) for n in res.shell.harmonic[:6]],
        "faults": _faults(res),
        "seed": sc.seed,
        "version": __version__,
    }
    return metrics, (bins[:-1] + 0.0025, depth)


def removal_uniformity(depth: np.ndarray) -> float:
    """Return min / max of the removal over the bins polished (0 if none): a bin is polished if
    it holds more than a millionth of the most (the path's last sample, at rest but for
    round-off, v ~ 1e-19 m/s, can fall alone into a bin of its own)."""
    covered = depth > 1e-6 * depth.max(initial=0.0)
    return float(depth[covered].min() / depth[covered].max()) if covered.any() else 0.0


def _gamma_errors(res: Measured) -> tuple[float | None, float | None]:
    """Return the RMS [deg] over the polishing of the estimated γ against the real wall's at the
    planned point (over the estimates used; None without any) and of the tool's commanded angle
    against the real wall's γ where it touches (None without polishing)."""
    log, real = res.log, res.real_wall
    assert real is not None
    if log.touch is None or log.gamma_cmd is None or log.plan_index is None:
        return None, None
    pol = log.polishing
    if not pol.any():
        return None, None
    # The real wall's γ where the tool touches it: at the arc length the log found (in the wall's
    # own frame; a translation leaves γ as it is).
    tool_s = log.touch_s[pol] if log.touch_s is not None else real.closest(log.touch[pol])[0]
    tool_err = _wrap(log.gamma_cmd[pol] - real.gamma(tool_s))
    tool_rms = units.rad_to_deg(float(np.sqrt(np.mean(tool_err**2))))
    if log.est_index is None or log.est_valid is None or log.est_gamma is None:
        return None, tool_rms
    used = log.est_valid & pol[log.est_index]
    if not used.any():
        return None, tool_rms
    rows = log.est_index[used]
    if log.wanted_s is not None:
        s_true = log.wanted_s[rows]
    else:
        s_true = real.closest(res.trajectory.point[log.plan_index[rows]])[0]
    err = _wrap(log.est_gamma[used] - real.gamma(s_true))
    return units.rad_to_deg(float(np.sqrt(np.mean(err**2)))), tool_rms


def _wrap(angle: np.ndarray) -> np.ndarray:
    """Return ``angle`` [rad] wrapped to [−π, π)."""
    return np.asarray(np.remainder(angle + np.pi, 2.0 * np.pi) - np.pi)


def _episodes(flag: np.ndarray) -> int:
    """Return how many runs of True ``flag`` holds."""
    f = np.asarray(flag, dtype=bool)
    return int(np.count_nonzero(f[1:] & ~f[:-1]) + (1 if len(f) and f[0] else 0))


def _faults(res: Measured) -> dict[str, int]:
    """Return the job's fault counts by kind: the sensors' and estimator's (readings dropped,
    out of range, outliers, stale episodes, estimates held back by the tracks, track restarts)
    and the polishing's episodes (contact lost after the first touch, force beyond F_d ± F_d/2
    after it had settled) and the job's actuator saturation."""
    log = res.log
    out = dict(log.sensor_faults or {})
    fn = log.normal_force[log.polishing]
    # The set point of each row (the dwell plan's profile, or F_d).
    fd = log.force_ref[log.polishing] if log.force_ref is not None else res.scenario.control.desired_force_N
    touched = np.flatnonzero(fn > 0.0)
    after = np.zeros(len(fn), dtype=bool)
    if len(touched):
        after[touched[0] :] = True
    settled = np.flatnonzero(after & (np.abs(fn - fd) < 0.1 * fd))
    after_settle = np.zeros(len(fn), dtype=bool)
    if len(settled):
        after_settle[settled[0] :] = True
    out["contact_lost"] = _episodes(after & (fn <= 0.0))
    out["force_excursion"] = _episodes(after_settle & (np.abs(fn - fd) > 0.5 * fd))
    out["saturation"] = _episodes(log.saturated)
    return out


def _wall_at_stop(res: Measured, s: float) -> dict[str, float]:
    """Return where a stopped job met the real wall: within two tool radii of the path's arc
    length ``s`` [m], the place where the real wall stands farthest off the drawing (``wall_s_mm``,
    along the drawing's meridian) and by how much, along the drawing's normal (``wall_offset_mm``:
    + toward the tool, a bead or a nub; − into the wall, a dent), and how much of the meridian
    the pass left (``unpolished_mm``). Empty without a drawing and a real wall."""
    drawn, real = res.drawing, res.real_wall
    if drawn is None or real is None:
        return {}
    reach = 2.0 * res.scenario.robot.r
    ends = drawn.point(np.array([max(0.0, s - reach), min(drawn.length, s + reach)]))
    lo, hi = np.sort(real.closest(ends)[0])
    pts = real.point(np.linspace(lo, hi, 801))
    off = drawn.signed_distance(pts)
    k = int(np.argmax(np.abs(off)))
    return {
        "wall_s_mm": units.m_to_mm(float(drawn.closest(pts[k])[0])),
        "wall_offset_mm": units.m_to_mm(float(off[k])),
        "unpolished_mm": units.m_to_mm(max(0.0, drawn.length - s)),
    }
