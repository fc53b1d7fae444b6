"""The polishing job: a scenario planned, simulated in closed loop, and measured."""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, replace
from typing import Any, Literal

import numpy as np

from polishbot import __version__, plugins
from polishbot.control.base import KernelController
from polishbot.environment import Surface
from polishbot.errors import ParameterError, PolishbotError
from polishbot.geometry import ProfileError, check_profile, path_from_measured
from polishbot.planning import (
    Path,
    PathLimits,
    PathPlan,
    PathTrajectory,
    max_curvature,
    plan_path,
)
from polishbot.robot import UnreachableError, inverse_kinematics
from polishbot.sensing import RangefinderArray, WallEstimator
from polishbot.sensing.profile_fit import (
    MeasuredProfile,
    ProfileFitError,
    complete_poles,
    fit_profile,
    poor_caps,
)
from polishbot.shell import solve_shell
from polishbot.sim.job.result import JobResult
from polishbot.sim.job.scan import ScanRecord, scan_wall
from polishbot.sim.job.scenario import Scenario
from polishbot.sim.job.wall import contact_on_wall, shell_spec, wall_modes
from polishbot.sim.loop.blocks.deputy import DeputyBlock
from polishbot.sim.loop.blocks.encoders import encoder_arrays
from polishbot.sim.loop.blocks.force_sensor import build as build_force_sensor
from polishbot.sim.loop.blocks.sensing import SensingLoop
from polishbot.sim.loop.blocks.supervisor import SupervisorLimits
from polishbot.sim.loop.blocks.tracker import TrackParams
from polishbot.sim.loop.kernel import Encoders, ForceSensor
from polishbot.sim.loop.phases import ApproachParams, RetractParams
from polishbot.sim.loop.run import run_closed_loop
from polishbot.sim.plant.arm import ArmPlant
from polishbot.sim.plant.stepping import StepChoice, stable_substeps
from polishbot.sim.plant.wall import WallModes

__all__ = [
    "JobResult",
    "ScanAbortedError",
    "ScanOutcome",
    "check_workpiece",
    "drawing_path",
    "force_controller",
    "plan_job",
    "run_job",
    "run_pass",
    "scan_workpiece",
    "unknown_real_wall",
]


def force_controller(scenario: Scenario, dt: float) -> KernelController:
    """Return the scenario's force controller (any registered one, :mod:`polishbot.plugins`) with
    its keys, at control period ``dt`` [s]."""
    c = scenario.control
    reg = plugins.controller(c.controller)
    return KernelController(reg.build(c.gains(), dt, c.u_max), dt, reg.name)


def _sensing(scenario: Scenario, real: Surface, initial_gamma: float) -> SensingLoop | None:
    cfg = scenario.sensing
    if not cfg.enabled:
        return None
    # The sensors see the shell's wall go on past its poles (the mirrored meridian), as on the
    # real part; the tool works on the meridian itself.
    seen = real.past_poles()
    compiled = scenario.simulation.compiled
    array = RangefinderArray(
        seen, cfg.geometry, cfg.sensor, scenario.seed + cfg.seed_offset, cfg.blackouts_s, compiled=compiled
    )
    estimator = WallEstimator(cfg.estimator, initial_gamma, cfg.sensor.beam_half_angle, compiled=compiled)
    distance = TrackParams(
        initial_sigma=0.05,
        initial_slope_sigma=0.5,
        q=cfg.distance_slope_noise,
        sigma_floor=cfg.distance_sigma_floor_m,
        gate=cfg.track_gate,
        reset_after=cfg.track_reset_after,
        max_rate=cfg.correction_rate_max_m_s,
    )
    angle = TrackParams(
        initial_sigma=0.1,
        initial_slope_sigma=5.0,
        q=cfg.angle_slope_noise,
        sigma_floor=cfg.angle_sigma_floor_rad,
        gate=cfg.track_gate,
        reset_after=cfg.track_reset_after,
        max_rate=cfg.angle_rate_max_rad_s,
        output_time_constant=cfg.angle_time_constant_s,
    )
    return SensingLoop(
        array, estimator, cfg.estimate_every, cfg.correct_distance, cfg.look_ahead_s, distance, angle
    )


def drawing_path(scenario: Scenario, drawing: Path | None = None) -> Path:
    """Return the drawing's path: ``drawing`` if given (a file read by the caller, e.g.
    :func:`polishbot.io.load_drawing`), else the scenario's ``[shell]``."""
    if drawing is not None:
        return drawing
    wp = scenario.workpiece
    if wp.drawing == "unknown":
        raise ParameterError("workpiece.drawing", wp.drawing, "is unknown: the job scans it (run_job)")
    if wp.is_file:
        raise ParameterError(
            "workpiece.drawing",
            wp.drawing,
            "is a file: read it with polishbot.io.load_drawing and pass its path",
        )
    sh = scenario.shell
    return sh.path()


def plan_job(scenario: Scenario, drawing: Path | None = None) -> tuple[PathPlan, Path]:
    """Return the job's feed plan along the drawing's inner wall (see :func:`drawing_path`),
    and the path; each section's feed from ``[planning]``."""
    path = drawing_path(scenario, drawing)
    pl = scenario.planning
    kind: Literal["scurve", "trapezoid"] = "trapezoid" if pl.planner == "trapezoid" else "scurve"
    junctions: Literal["blend", "stop"] = "stop" if pl.planner == "stop" else "blend"
    feeds = pl.section_feeds([_typical_curvature(sec) for sec in path.sections])
    plan = plan_path(
        path,
        feeds,
        PathLimits(amax=pl.amax_m_s2, jmax=pl.jmax_m_s3),
        profile=kind,
        junctions=junctions,
    )
    # The work's size, before any of it: the samples of the pass (and so the log's memory).
    duration = plan.cycle_time + scenario.simulation.settle_s
    samples = duration / scenario.simulation.control_period_s
    if duration > MAX_PASS_S or samples > MAX_SAMPLES:
        raise ParameterError(
            "planning",
            "feeds " + ", ".join(f"{f:.3g}" for f in feeds) + " m/s",
            f"the pass would last {duration:.3g} s in {samples:.3g} control samples "
            f"(at most {MAX_PASS_S:g} s and {MAX_SAMPLES:g} samples)",
        )
    scenario.force_sensor.check(scenario.simulation.control_period_s, duration)
    scenario.actuators.check(scenario.simulation.control_period_s)
    scenario.supervisor.check(scenario.simulation.control_period_s)
    return plan, path


def check_workpiece(scenario: Scenario, drawing: Path | None = None) -> tuple[PathPlan, Path]:
    """Return :func:`plan_job`'s plan and path after checking, before any work, that the tool can
    reach the drawing: the drawn path's points every 5 mm, the tool normal to the wall. Raises
    :class:`ParameterError` naming the drawing, the point and the joint's limit.

    The real wall is not checked: the robot does not know it, and what it cannot reach there
    (a nub, a bead, a wall other than drawn) it finds in the run, as a cell would, where the
    supervisor stops it (exit 3) or it polishes over it."""
    plan, path = plan_job(scenario, drawing)
    try:
        scenario.deviations.check(path.length)
    except ParameterError as exc:
        raise ParameterError(f"deviations.{exc.field}", exc.value, exc.rule) from None
    surface = Surface.from_path(path, name="drawing")
    s = np.linspace(0.0, surface.length, max(2, math.ceil(surface.length / 0.005) + 1))
    drawn = surface.point(s)
    try:
        inverse_kinematics(scenario.robot, drawn[:, 0], drawn[:, 1], surface.gamma(s))
    except UnreachableError as exc:
        i = exc.index or 0
        x, y = drawn[i]
        raise ParameterError(
            "shell" if drawing is None else "workpiece.drawing",
            f"the drawn wall at s = {s[i] * 1e3:.0f} mm (x = {x * 1e3:.1f}, y = {y * 1e3:.1f} mm)",
            f"is out of the arm's reach, the tool normal to it: {str(exc).split(': ', 1)[1]}",
        ) from None
    return plan, path


#: The longest pass and the most control samples a job may take (the log's memory).
MAX_PASS_S = 1.0e4
MAX_SAMPLES = 2.0e7


def _typical_curvature(section: Any) -> float:
    """Return a section's mean curvature, its tangent's net turn over its length [1/m] (0 for a
    line): a measured cylinder's wiggles, of both signs, do not make it curved."""
    if max_curvature(section) == 0.0:
        return 0.0
    t0, t1 = section.tangent(0.0), section.tangent(section.length)
    turn = abs(math.atan2(float(t0[0] * t1[1] - t0[1] * t1[0]), float(t0 @ t1)))
    return float(turn / section.length)


def _substeps(scenario: Scenario, traj: PathTrajectory, wall: WallModes | None = None) -> StepChoice:
    """Return the RK4 substeps: the scenario's, or from the plant's physics along the plan."""
    sim = scenario.simulation
    if sim.substeps != "auto":
        return StepChoice(int(sim.substeps), {})
    idx = np.linspace(0, len(traj.t) - 1, 25).astype(int)
    g = np.arctan2(traj.tangent[idx, 1], traj.tangent[idx, 0])
    try:
        q = inverse_kinematics(scenario.robot, traj.point[idx, 0], traj.point[idx, 1], g)
    except UnreachableError:
        return StepChoice(1, {})  # the loop refuses the drawing, saying where it leaves the workspace
    normals = np.column_stack([np.sin(g), -np.cos(g)])
    sv = scenario.supervisor
    force = (
        sv.force_max_N
        if (sv.enabled and sv.force_max_N is not None)
        else 2.0 * scenario.control.desired_force_N
    )
    # (the real arm's physics: the plant integrates it)
    real_arm = scenario.model_error.true_robot(scenario.robot)
    return stable_substeps(
        real_arm, contact_on_wall(scenario), scenario.wall_mode if wall is None else wall,
        sim.control_period_s, q, normals, force,
    )  # fmt: skip


def believed_friction(scenario: Scenario) -> tuple[float, float, float]:
    """Return the Coulomb friction each motor feeds forward: none unless ``[control]
    friction_feedforward``; else the drives' (``[actuators]``) over 1 + ``[model_error]
    friction``, the friction the controller believes."""
    if not scenario.control.friction_feedforward:
        return (0.0, 0.0, 0.0)
    k = 1.0 + scenario.model_error.friction
    f1, f2, f3 = scenario.actuators.coulomb_friction
    return (f1 / k, f2 / k, f3 / k)


def contact_threshold(scenario: Scenario) -> float:
    """Return the force reading above which the loop and the supervisor take it for contact [N]:
    any positive reading of the true force (the ideal cell); with a force sensor, its
    ``contact_threshold_N``, by default half the approach's touch force (so that its noise and
    bias, off the wall, are not taken for contact)."""
    fs = scenario.force_sensor
    if not fs.enabled:
        return 0.0
    if fs.contact_threshold_N is not None:
        return fs.contact_threshold_N
    return 0.5 * scenario.approach.touch_force_N


def _limits(scenario: Scenario, threshold: float) -> SupervisorLimits | None:
    sv = scenario.supervisor
    if not sv.enabled:
        return None
    rb = scenario.robot
    fd = scenario.control.desired_force_N
    limits = SupervisorLimits(
        force_max=sv.force_max_N if sv.force_max_N is not None else 2.0 * fd,
        penetration_max=sv.penetration_max_m,
        tool_angle_max=sv.tool_angle_max_rad,
        contact_loss_s=sv.contact_loss_max_s,
        joint_ranges=(rb.d1_range, rb.theta2_range, rb.theta3_range),
        joint_margin=sv.joint_margin,
        approach_timeout_s=sv.approach_timeout_s,
        dt=scenario.simulation.control_period_s,
        contact_threshold=threshold,
        chatter_rms=(sv.chatter_rms_N if sv.chatter_rms_N is not None else 0.1 * fd)
        if sv.chatter_observer
        else math.inf,
        chatter_band_hz=sv.chatter_band_hz,
        chatter_backoff=sv.chatter_backoff,
    )
    # A plugin limit takes its own keys ([supervisor.<name>]) besides the built-ins' settings.
    return replace(limits, extra=tuple(sv.settings.items()))


def run_job(
    scenario: Scenario,
    actual_surface: Surface | None = None,
    progress: Callable[[int, int], None] | None = None,
    drawing: Path | None = None,
) -> JobResult:
    """Return the job simulated (at the scenario's control period and RK4 substeps).

    ``drawing`` is the drawing's path when ``[workpiece] drawing`` names a file (read it with
    :func:`polishbot.io.load_drawing`); otherwise the ``[shell]`` section's. ``actual_surface``
    replaces the real wall (by default the drawing with the scenario's deviations); the planning
    always uses the drawing. ``progress(done, total)`` is called as control samples complete.
    """
    dt = scenario.simulation.control_period_s
    scan: ScanOutcome | None = None
    if drawing is None and scenario.workpiece.drawing == "unknown":
        actual_surface = actual_surface or unknown_real_wall(scenario)
        scan = scan_workpiece(scenario, actual_surface)
        drawing = scan.drawing
    plan, path = plan_job(scenario, drawing)
    traj = plan.sample(dt, hold=scenario.simulation.settle_s)
    return run_pass(scenario, path, traj, actual_surface, progress, plan=plan, scan=scan)


def _force_sensor_seed(scenario: Scenario) -> int:
    """Return the seed of the force sensor's noise: the sensors' (its stream its own)."""
    return scenario.seed + scenario.sensing.seed_offset


def run_pass(
    scenario: Scenario,
    path: Path,
    traj: PathTrajectory,
    actual_surface: Surface | None = None,
    progress: Callable[[int, int], None] | None = None,
    *,
    plan: PathPlan | None = None,
    scan: ScanOutcome | None = None,
    deputy: DeputyBlock | None = None,
    force_profile: list[float] | None = None,
) -> JobResult:
    """Return one pass along the drawing ``path`` on the trajectory ``traj`` (sampled at the
    control period), simulated in closed loop: :func:`run_job`'s pass, or the spiral's
    (:mod:`polishbot.sim.coverage.spiral`) with the deputy body turning the shell along the plan and
    the force set point per plan sample ``force_profile`` [N] (None: ``desired_force_N``).
    ``plan`` is the feed plan ``traj`` was sampled from (its junctions are measured), ``scan``
    the scan the drawing came from."""
    dt = scenario.simulation.control_period_s
    surface = Surface.from_path(path, name="drawing")
    real = actual_surface if actual_surface is not None else scenario.deviations.apply(surface)
    ap, rt = scenario.approach, scenario.retract
    total = len(traj.t) + round((ap.standoff_m / ap.touch_speed_m_s + ap.max_landing_s) / dt)
    spec = shell_spec(scenario, path)
    shell = None if spec is None else solve_shell(spec)
    modes = None if spec is None or shell is None else wall_modes(scenario, spec, shell, real)
    steps = _substeps(scenario, traj, modes)
    fs = scenario.force_sensor
    fs.check(dt, float(traj.t[-1]))
    threshold = contact_threshold(scenario)  # (the loop's and the supervisor's: one value)
    log = run_closed_loop(
        scenario.robot,
        real,
        traj,
        force_controller(scenario, dt),
        desired_force=scenario.control.desired_force_N,
        force_gain=scenario.control.force_gain_m,
        joint_bandwidth_hz=scenario.control.joint_bandwidth_Hz,
        substeps=steps.substeps,
        joint_control=scenario.control.joint_control,
        plant=ArmPlant(
            scenario.model_error.true_robot(scenario.robot),
            real,
            contact_on_wall(scenario),
            scenario.wall_mode,
            scenario.tool.spindle_rpm,
            compiled=scenario.simulation.compiled,
            actuators=scenario.actuators,
            wall_modes=modes,
        ),
        sensing=_sensing(scenario, real, float(np.arctan2(traj.tangent[0, 1], traj.tangent[0, 0]))),
        progress=None if progress is None else (lambda k: progress(min(k, total), total)),
        approach=ApproachParams(
            ap.standoff_m,
            ap.max_speed_m_s,
            ap.touch_speed_m_s,
            ap.gain_1_s,
            ap.accel_m_s2,
            ap.touch_force_N,
            ap.ramp_s,
            ap.max_landing_s,
            ap.overrun_m,
        ),
        retract=RetractParams(
            rt.distance_m, rt.speed_m_s, rt.accel_m_s2, rt.jerk_m_s3, rt.hold_s, rt.stop_accel_m_s2
        ),
        limits=_limits(scenario, threshold),
        contact_threshold=threshold,
        friction_feedforward=believed_friction(scenario),
        friction_v=scenario.actuators.stribeck_velocity,
        deputy=deputy,
        force_profile=force_profile,
        compiled=scenario.simulation.compiled,
        force_sensor=(
            ForceSensor(*build_force_sensor(fs, dt, scenario.robot.g, _force_sensor_seed(scenario)))
            if fs.enabled
            else None
        ),
        encoders=(
            None
            if scenario.actuators.exact_encoders
            else Encoders(
                *encoder_arrays(
                    scenario.actuators.encoder_resolution, scenario.actuators.velocity_filter_Hz, dt
                )
            )
        ),
    )
    junction_times = tuple(float(t) for t in plan.section_start_times[1:]) if plan is not None else ()
    polish_time = plan.cycle_time if plan is not None else float(traj.t[-1]) - scenario.simulation.settle_s
    return JobResult.measured(
        scenario, traj, log, junction_times, polish_time, real_wall=real, drawing=surface, scan=scan,
        steps=steps, plan=plan, shell=shell,
    )  # fmt: skip


class ScanAbortedError(PolishbotError):
    """A scan that found no wall to plan on: the job stops (exit 3) with this reason.

    Attributes
    ----------
    summary:
        The summary of the stopped job (status, abort_reason, scan_time_s, the scan's faults).
    """

    def __init__(self, message: str, summary: dict[str, Any]) -> None:
        self.summary = summary
        super().__init__(message)


@dataclass(frozen=True)
class ScanOutcome:
    """The scan of an unknown wall: its readings, the fitted profile and the drawing made of it."""

    record: ScanRecord
    profile: MeasuredProfile
    drawing: Path
    notes: tuple[str, ...] = ()
    #: The touch probes taken in the caps the beams saw poorly (each ``[scan] probe_time_s``).
    probes: int = 0


#: The σ of a pole touched off by the tool [m]: the pad's compression at the touch force, the
#: encoders.
TOUCH_OFF_SIGMA = 1e-4


def _touch_probe_caps(
    real: Surface, prof: MeasuredProfile, sigma_trust: float, spacing: float
) -> tuple[np.ndarray, np.ndarray]:
    """Return the wall points the tool measures by touch in the two poorly seen caps, pole first:
    the pole (approached along the axis from inside the part), then every ``spacing`` [m] of the
    cap, each approached along the fitted wall's normal from 30 mm inside it until the contact,
    which is where the real wall meets that line. A probe that meets no wall within 50 mm
    is dropped (a pole that meets none keeps the fitted end)."""
    p = prof.points
    i0, i1 = poor_caps(prof, sigma_trust)
    s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(p, axis=0), axis=1))])
    t = np.gradient(p, axis=0)
    n = np.column_stack([t[:, 1], -t[:, 0]]) / np.maximum(np.hypot(t[:, 0], t[:, 1]), 1e-12)[:, None]

    def touch(origin: np.ndarray, direction: np.ndarray, reach: float) -> np.ndarray | None:
        hit = real.intersect_ray(origin, direction, reach)
        return np.asarray(hit.point) if hit is not None else None

    # Just above the axis: a ray along it would graze the wall's end vertex.
    mid = np.array([0.5 * (p[0, 0] + p[-1, 0]), 1e-6])
    poles = []
    for direction, end in ((-1.0, p[0]), (1.0, p[-1])):
        hit = touch(mid, np.array([direction, 0.0]), 10.0)
        poles.append(np.array([(hit if hit is not None else end)[0], 0.0]))
    caps: list[list[np.ndarray]] = [[poles[0]], [poles[1]]]
    for cap, targets in (
        (caps[0], np.arange(spacing, s[i0], spacing)),
        (caps[1], np.arange(s[-1] - spacing, s[i1], -spacing)),
    ):
        for target in targets:
            k = int(np.searchsorted(s, target))
            hit = touch(p[k] + 0.03 * n[k], -n[k], 0.08)
            if hit is not None and float(np.hypot(*(hit - cap[-1]))) > 1e-3:
                cap.append(hit)
    return np.array(caps[0]), np.array(caps[1])


def unknown_real_wall(scenario: Scenario) -> Surface:
    """Return the real wall a simulated job on an unknown part scans when none is given: the
    ``[shell]`` with the deviations (the robot is told neither)."""
    sh = scenario.shell
    shell = sh.path()
    return scenario.deviations.apply(Surface.from_path(shell, name="shell"))


def scan_workpiece(scenario: Scenario, real: Surface) -> ScanOutcome:
    """Return the scan of the real wall ``real`` and the drawing fitted to it (see
    :mod:`polishbot.sim.job.scan`), or raise :class:`ScanAbortedError`."""
    return _scan(scenario, real, scenario.simulation.control_period_s)


def _scan(scenario: Scenario, real: Surface, dt: float) -> ScanOutcome:
    cfg, wp = scenario.sensing, scenario.workpiece
    record = scan_wall(
        scenario.robot, real, scenario.scan, cfg.geometry, cfg.sensor, scenario.seed + cfg.seed_offset, dt,
        wp.envelope_x_m,
    )  # fmt: skip
    faces, axes, ranges = record.faces, record.axes, record.ranges
    if wp.envelope_radius_m is not None and len(ranges):
        echo = faces + ranges[:, None] * axes
        keep = np.abs(echo[:, 1]) <= wp.envelope_radius_m + 0.02
        faces, axes, ranges = faces[keep], axes[keep], ranges[keep]
    summary: dict[str, Any] = {
        "status": "aborted",
        "abort_reason": None,
        "scan_time_s": record.duration,
        "scan_echoes": len(ranges),
        "faults": dict(record.faults),
        "seed": scenario.seed,
        "version": __version__,
    }
    try:
        prof = fit_profile(
            faces, axes, ranges, cfg.sensor.beam_half_angle, max(cfg.sensor.noise_std, 1e-4),
            scenario.scan.knot_spacing_m,
        )  # fmt: skip
        near, far = _touch_probe_caps(real, prof, scenario.scan.trust_sigma_m, scenario.scan.probe_spacing_m)
        probes = len(near) + len(far)
        prof = complete_poles(prof, near, far, scenario.scan.trust_sigma_m, TOUCH_OFF_SIGMA)
        checked = check_profile(prof.points)
        drawing = path_from_measured(checked.points, prof.sigma if not checked.notes else prof.sigma[::-1])
    except (ProfileFitError, ProfileError, ValueError) as exc:
        summary["abort_reason"] = {"what": "no_wall", "message": f"the scan found no wall to plan on: {exc}"}
        raise ScanAbortedError(summary["abort_reason"]["message"], summary) from None
    return ScanOutcome(record, prof, drawing, checked.notes, probes)
