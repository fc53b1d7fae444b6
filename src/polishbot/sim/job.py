"""The polishing job: a scenario planned, simulated in closed loop, and measured."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np

from polishbot import __version__, units
from polishbot.control import HSIC, PID, ExtendedHSIC
from polishbot.control.base import Controller
from polishbot.environment import Surface
from polishbot.planning import Path, PathLimits, PathPlan, PathTrajectory, plan_path, shell_inner_wall_path
from polishbot.sensing import RangefinderArray, WallEstimator
from polishbot.sim.closed_loop import LoopLog, SensingLoop, run_closed_loop
from polishbot.sim.plant import ArmPlant
from polishbot.sim.scenario import Scenario

__all__ = ["JobResult", "plan_job", "run_job"]


@dataclass(frozen=True)
class JobResult:
    """The job's scenario, planned trajectory, loop log and metrics (units in the keys)."""

    scenario: Scenario
    trajectory: PathTrajectory
    log: LoopLog
    junction_times: tuple[float, ...]
    metrics: dict[str, Any] = field(default_factory=dict)
    #: Material removal along the path: (bin centres s [m], Σ F_n·v·dt [N·m] per 5 mm bin),
    #: proportional to the depth by Preston's law with an unknown coefficient k.
    removal: tuple[Any, Any] = ((), ())
    #: The real wall the job ran on (the drawing with the deviations, or the given surface).
    real_wall: Surface | None = None


def _controller(scenario: Scenario, dt: float) -> Controller:
    c = scenario.control
    if c.controller == "pid":
        g = c.pid
        return PID(g.kp, g.ki, g.kd, dt, c.u_max)
    if c.controller == "hsic":
        h = c.hsic
        return HSIC(h.kp, h.ki, h.kd, dt, c.u_max, h.e_thresholds_N, h.de_thresholds_N, form=h.form)
    x = c.extended_hsic
    return ExtendedHSIC(
        x.kp, x.ki, x.kd, dt, c.u_max, x.e_thresholds_N, x.de_thresholds_N,
        memory_gain=x.memory_gain, inhibit_samples=x.inhibit_samples,
    )  # fmt: skip


def _sensing(scenario: Scenario, real: Surface, initial_gamma: float) -> SensingLoop | None:
    cfg = scenario.sensing
    if not cfg.enabled:
        return None
    # The sensors see the shell's wall go on past its poles (the mirrored meridian), as on the
    # real part; the tool works on the meridian itself.
    seen = real.past_poles()
    array = RangefinderArray(seen, cfg.geometry, cfg.sensor, scenario.seed + cfg.seed_offset, cfg.blackouts_s)
    estimator = WallEstimator(cfg.estimator, initial_gamma, cfg.sensor.beam_half_angle)
    return SensingLoop(
        array,
        estimator,
        cfg.estimate_every,
        cfg.correct_distance,
        cfg.angle_time_constant_s,
        cfg.distance_time_constant_s,
        cfg.max_correction_m,
        cfg.max_angle_correction_rad,
        cfg.look_ahead_s,
        cfg.distance_sigma_ref_m,
    )


def plan_job(scenario: Scenario) -> tuple[PathPlan, Path]:
    """Return the job's feed plan along the drawing's inner wall, and the path."""
    sh = scenario.shell
    path = shell_inner_wall_path(sh.radius_m, sh.cylinder_length_m, None, sh.x0_m)
    pl = scenario.planning
    kind: Literal["scurve", "trapezoid"] = "trapezoid" if pl.planner == "trapezoid" else "scurve"
    junctions: Literal["blend", "stop"] = "stop" if pl.planner == "stop" else "blend"
    plan = plan_path(
        path,
        pl.feeds_m_s,
        PathLimits(amax=pl.amax_m_s2, jmax=pl.jmax_m_s3),
        profile=kind,
        junctions=junctions,
    )
    return plan, path


def run_job(
    scenario: Scenario,
    actual_surface: Surface | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> JobResult:
    """Return the job simulated (at the scenario's control period and RK4 substeps).

    ``actual_surface`` replaces the real wall (by default the drawing with the scenario's
    deviations); the planning always uses the drawing. ``progress(done, total)`` is called as
    control samples complete.
    """
    plan, path = plan_job(scenario)
    dt = scenario.simulation.control_period_s
    traj = plan.sample(dt, hold=scenario.simulation.settle_s)
    drawing = Surface.from_path(path, name="shell")
    real = actual_surface if actual_surface is not None else scenario.deviations.apply(drawing)
    log = run_closed_loop(
        scenario.robot,
        real,
        traj,
        _controller(scenario, dt),
        desired_force=scenario.control.desired_force_N,
        force_gain=scenario.control.force_gain_m,
        joint_bandwidth_hz=scenario.control.joint_bandwidth_Hz,
        substeps=scenario.simulation.substeps,
        joint_control=scenario.control.joint_control,
        plant=ArmPlant(scenario.robot, real, scenario.contact, scenario.wall_mode),
        sensing=_sensing(scenario, real, float(np.arctan2(traj.tangent[0, 1], traj.tangent[0, 0]))),
        progress=None if progress is None else (lambda k: progress(k, len(traj.t))),
    )
    junction_times = tuple(float(t) for t in plan.section_start_times[1:])
    result = JobResult(scenario, traj, log, junction_times, real_wall=real)
    object.__setattr__(result, "metrics", _metrics(result, plan.cycle_time))
    return result


def _metrics(res: JobResult, cycle_time: float) -> dict[str, Any]:
    log, traj, sc = res.log, res.trajectory, res.scenario
    fd = sc.control.desired_force_N
    f_err = log.normal_force - fd
    contact = log.normal_force > 0.0
    jerk = traj.sampled_jerk
    limits = np.array([sc.robot.f1_max, sc.robot.tau2_max, sc.robot.tau3_max])
    ratio = np.abs(log.u) / limits
    dt = float(traj.t[1] - traj.t[0])
    # Residual vibration: the wall mode's largest dynamic amplitude (its deflection beyond the
    # quasi-static −F_n/k_s under the force of the moment) in the 0.2 s after each junction and
    # after the stop.
    dynamic = log.wall_mode + log.normal_force / sc.wall_mode.stiffness
    residual = []
    for tj in res.junction_times:
        win = (log.t >= tj) & (log.t < tj + 0.2)
        residual.append(units.m_to_mm(float(np.max(np.abs(dynamic[win])))) if win.any() else 0.0)
    # Material removal by Preston's law, depth ∝ k·p·v·t, accumulated along the path in 5 mm bins.
    bins = np.arange(0.0, traj.s[-1] + 0.005, 0.005)
    depth = np.zeros(len(bins) - 1)
    idx = np.clip(np.searchsorted(bins, traj.s, side="right") - 1, 0, len(depth) - 1)
    np.add.at(depth, idx, log.normal_force * traj.v * dt)
    covered = depth > 0
    uniformity = float(depth[covered].min() / depth[covered].max()) if covered.any() else 0.0
    object.__setattr__(res, "removal", (bins[:-1] + 0.0025, depth))
    gamma_rms, tool_rms = _gamma_errors(res)
    return {
        "cycle_time_s": cycle_time,
        "path_error_rms_mm": units.m_to_mm(float(np.sqrt(np.mean(log.path_error**2)))),
        "path_error_max_mm": units.m_to_mm(float(np.max(log.path_error))),
        "force_error_rms_N": float(np.sqrt(np.mean(f_err**2))),
        "force_error_max_N": float(np.max(np.abs(f_err))),
        "contact_fraction": float(np.mean(contact)),
        "gamma_estimation_rms_deg": gamma_rms,
        "tool_angle_error_rms_deg": tool_rms,
        "jerk_rms_m_s3": float(np.sqrt(np.mean(jerk**2))),
        "jerk_peak_m_s3": float(np.max(np.abs(jerk))),
        "residual_vibration_mm": residual,
        "peak_actuator_ratio": float(np.max(ratio)),
        "saturation_time_s": float(np.sum(log.saturated) * dt),
        "removal_uniformity": uniformity,
        "faults": _faults(res),
        "seed": sc.seed,
        "version": __version__,
    }


def _gamma_errors(res: JobResult) -> tuple[float | None, float]:
    """Return the RMS [deg] of the estimated γ against the real wall's at the planned point
    (over the estimates used; None without any) and of the tool's commanded angle against the
    real wall's γ where it touches."""
    log, real = res.log, res.real_wall
    assert real is not None
    assert log.touch is not None and log.gamma_cmd is not None
    tool_s, _, _ = real.closest(log.touch)
    tool_err = _wrap(log.gamma_cmd - real.gamma(tool_s))
    tool_rms = units.rad_to_deg(float(np.sqrt(np.mean(tool_err**2))))
    if log.est_index is None or log.est_valid is None or log.est_gamma is None or not log.est_valid.any():
        return None, tool_rms
    idx = log.est_index[log.est_valid]
    s_true, _, _ = real.closest(res.trajectory.point[idx])
    err = _wrap(log.est_gamma[log.est_valid] - real.gamma(s_true))
    return units.rad_to_deg(float(np.sqrt(np.mean(err**2)))), tool_rms


def _wrap(angle: np.ndarray) -> np.ndarray:
    """Return ``angle`` [rad] wrapped to [−π, π)."""
    return np.asarray(np.remainder(angle + np.pi, 2.0 * np.pi) - np.pi)


def _episodes(flag: np.ndarray) -> int:
    """Return how many runs of True ``flag`` holds."""
    f = np.asarray(flag, dtype=bool)
    return int(np.count_nonzero(f[1:] & ~f[:-1]) + (1 if len(f) and f[0] else 0))


def _faults(res: JobResult) -> dict[str, int]:
    """Return the job's fault counts by kind: the sensors' and estimator's (readings dropped,
    out of range, outliers, stale episodes, estimates rejected as implausible) and the loop's
    episodes (contact lost after the first touch, force beyond F_d ± F_d/2 after it had
    settled, actuator saturation)."""
    log, fd = res.log, res.scenario.control.desired_force_N
    out = dict(log.sensor_faults or {})
    fn = log.normal_force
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
