"""The closed loop of one pass, a chain of sampled blocks stepped at the control period.

Every 1 kHz sample k, at t_k = k·dt, from the state measured at t_k:

1. **phase** — ``approach`` (the tool moves along the drawing's normal toward the wall, at a
   speed scheduled on the expected gap, slowing to a touch speed: :class:`ApproachParams`),
   ``landing`` (touched: the force set point ramps to F_d, the feed at rest), ``polish`` (the
   planned S-curve feed advances one sample per sample), ``retract`` (the tool leaves the wall
   along the normal on an S-curve within the actuator limits: :class:`RetractParams`), then done;
2. **sensing** (:mod:`~polishbot.sim.blocks.sensing`) — readings, the estimator and the tracks of
   the wall's difference from the drawing: the corrected wall point and tool angle;
3. **force** (:mod:`~polishbot.sim.blocks.force`) — the bite from the contact force, bumpless
   from the approach;
4. **joints** (:mod:`~polishbot.sim.blocks.joints`) — inverse kinematics of the tool's target,
   then the inner loops and the actuators' saturation;
5. **supervisor** (:mod:`~polishbot.sim.blocks.supervisor`) — the limits; a violation starts the
   retract and ends the job as aborted;
6. **log** — the row of sample k: the state at t_k, the references and the motor forces u_k of
   sample k (held over [t_k, t_k+1)), the plan's index;
7. **plant** (:class:`~polishbot.sim.plant.ArmPlant`) — the arm, the contact and the wall mode
   advance one period by RK4 (``substeps`` steps) to t_k+1.

In the spiral a **deputy** block (:mod:`~polishbot.sim.blocks.deputy`) runs first each sample:
its rate and the runout's shift of the wall are the plant's inputs for the period, and it
advances under its motor and the load the contact's friction put on the shell at t_k.

Without ``approach`` the pass starts at rest against the wall at the nominal bite F_d/k (the
planar studies of the tests); the job (:func:`polishbot.sim.job.run_job`) always approaches.
"""

from __future__ import annotations

import bisect
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import cast

import numpy as np
import numpy.typing as npt
from numba.extending import register_jitable

from polishbot._jitmath import remainder
from polishbot.control.base import Controller
from polishbot.environment import Surface
from polishbot.errors import ParameterError
from polishbot.planning import PathTrajectory, plan_scurve
from polishbot.robot import RobotParams, UnreachableError, inverse_kinematics
from polishbot.sensing import RangefinderArray, WallEstimator
from polishbot.sim.blocks.deputy import DeputyBlock
from polishbot.sim.blocks.force import ForceBlock
from polishbot.sim.blocks.joints import JOINT_CONTROL, JointBlock
from polishbot.sim.blocks.sensing import SensingBlock, SensingLoop
from polishbot.sim.blocks.supervisor import AbortReason, Supervisor, SupervisorLimits
from polishbot.sim.plant import ArmPlant

__all__ = [
    "JOINT_CONTROL",
    "PHASES",
    "ApproachParams",
    "LoopLog",
    "RetractParams",
    "SensingLoop",
    "run_closed_loop",
]

Array = npt.NDArray[np.float64]
#: The phases by their code in :attr:`LoopLog.phase`.
PHASES = ("approach", "landing", "polish", "retract")
APPROACH, LANDING, POLISH, RETRACT = range(4)
#: The σ given to the contact's measurement of the wall: offset [m] (the pad's compression
#: inferred from F_n/k, the joint encoders) and angle [rad] (the force sensor's direction).
TOUCH_SIGMA_OFFSET = 5e-5
TOUCH_SIGMA_ANGLE = 0.003


@dataclass(frozen=True)
class ApproachParams:
    """How the tool comes to the wall (SI).

    It starts ``standoff`` clear of the expected wall (the drawing, corrected by the sensors
    once they see it) along the normal at the pass's first point and moves in at
    v = clamp(``gain``·gap, ``touch_speed``, ``max_speed``), changing speed at most by ``accel``,
    until the contact force reaches ``touch_force``; then the force loop lands it (the set point
    ramps to F_d over ``ramp_s``) and the feed starts once the force has stayed within 5 % of
    F_d for 20 ms (or after ``max_landing_s``). It goes at most ``overrun`` past the expected
    wall looking for it.
    """

    standoff: float = 0.01
    max_speed: float = 0.02
    touch_speed: float = 0.002
    gain: float = 2.0
    accel: float = 0.2
    touch_force: float = 2.0
    ramp_s: float = 0.25
    max_landing_s: float = 1.5
    overrun: float = 0.015


@dataclass(frozen=True)
class RetractParams:
    """How the tool leaves the wall (SI): ``distance`` along the normal on an S-curve of
    ``speed``, ``accel`` and ``jerk``, then ``hold`` [s] at rest. If the feed was moving (an
    abort), it is brought to rest along the plan at ``accel`` meanwhile, so that the arm is not
    stopped dead against a curving wall."""

    distance: float = 0.02
    speed: float = 0.05
    accel: float = 1.0
    jerk: float = 100.0
    hold: float = 0.05


@dataclass(frozen=True)
class LoopLog:
    """Time series of one run (SI), one row per control sample k: the state at t_k = k·dt and
    what the loop commanded at sample k (held until t_k+1).

    t; q, q_ref; u (motor forces); normal_force F_n, bite δ_c; path_error (where the tool
    touches the real wall — its point nearest to the tool's centre — to the planned point of the
    same sample carried onto the real wall); wall_mode w; saturated; sensed (a sensed correction
    in use); the controller's mode; gamma_cmd (the tool angle commanded [rad]) and correction
    (the sensed offset of the wall from the drawing along its normal [m], positive beyond it);
    the estimator's answers at its queries (est_valid: valid by the estimator; est_taken: taken by
    the tracks); touch (the real wall's point nearest the tool centre);
    phase (codes of :data:`PHASES`), plan_index (the planned sample in use); and the outcome:
    status ("completed" or "aborted"), abort_reason, force_peak [N].
    """

    t: Array
    q: Array
    q_ref: Array
    u: Array
    normal_force: Array
    bite: Array
    path_error: Array
    wall_mode: Array
    saturated: npt.NDArray[np.bool_]
    sensed: npt.NDArray[np.bool_]
    force_mode: tuple[str, ...] = ()
    gamma_cmd: Array | None = None
    correction: Array | None = None
    est_index: npt.NDArray[np.int64] | None = None
    est_valid: npt.NDArray[np.bool_] | None = None
    est_stale: npt.NDArray[np.bool_] | None = None
    est_point: Array | None = None
    est_gamma: Array | None = None
    sensor_faults: dict[str, int] | None = None
    touch: Array | None = None
    phase: npt.NDArray[np.int8] | None = None
    plan_index: npt.NDArray[np.int64] | None = None
    tool_centre: Array | None = None
    status: str = "completed"
    abort_reason: AbortReason | None = None
    force_peak: float = 0.0
    #: At the estimator's queries: whether the tracks took the (valid) estimate.
    est_taken: npt.NDArray[np.bool_] | None = None
    #: The joint rates q̇ [m/s, rad/s] and the wall mode's rate ẇ [m/s] at t_k: with q and w, the
    #: plant's whole state (a run can be replayed from any row).
    qd: Array | None = None
    wall_rate: Array | None = None
    #: Every rangefinder reading as delivered, one row each (columns
    #: :data:`~polishbot.sim.blocks.sensing.READING_COLUMNS`; the range +inf without an echo), and
    #: the sensor mount's angle φ [rad] at t_k (None without sensing).
    readings: Array | None = None
    mount_angle: Array | None = None
    #: The wall's force on the tool at t_k, (F_x, F_y) [N] in the arm's plane with the friction,
    #: and its moment about the tool's centre [N·m] (the spindle's out-of-plane friction is borne
    #: by the structure and not simulated).
    contact_wrench: Array | None = None
    #: The contact point's sliding at t_k [m/s]: along the wall in the plane (v_t) and out of it
    #: (v_z, the spindle's and the turning shell's), zero off the wall.
    slip: Array | None = None
    #: The deputy body in the loop (the spiral), at t_k: φ and φ_ref [rad], φ̇ [rad/s], the
    #: motor's torque and the friction's load on the shell [N·m], the motor saturated (0/1), the
    #: runout's shift of the wall along y [m]; None when the shell does not turn.
    deputy: Array | None = None
    #: The force loop's set point F_ref at t_k [N] (the landing's ramp, then F_d or the dwell
    #: plan's profile; F_d outside the landing and the polishing).
    force_ref: Array | None = None
    #: The arc lengths s [m] on the real wall of ``touch`` and of the planned point carried onto
    #: the real wall (the path error's two ends), at t_k, in the wall's own frame (with the
    #: deputy, before the runout's shift): where the metrics take the real wall's γ.
    touch_s: Array | None = None
    wanted_s: Array | None = None

    @property
    def polishing(self) -> npt.NDArray[np.bool_]:
        """Return which rows belong to the polishing (the planned feed)."""
        if self.phase is None:
            return np.ones(len(self.t), dtype=bool)
        return np.asarray(self.phase == POLISH)


def _retract_profile(params: RetractParams, dt: float) -> Array:
    """Return the retract's distance [m] at each sample, the hold included."""
    prof = plan_scurve(params.distance, 0.0, 0.0, params.speed, params.accel, params.jerk)
    n = math.ceil((prof.duration + params.hold) / dt) + 1
    pos, _, _, _ = prof.sample(np.arange(n) * dt)
    return np.minimum(np.asarray(pos, dtype=np.float64), params.distance)


def run_closed_loop(
    robot: RobotParams,
    wall: Surface,
    trajectory: PathTrajectory,
    force_controller: Controller,
    desired_force: float = 20.0,
    force_gain: float = 1e-4,
    joint_bandwidth_hz: float = 15.0,
    substeps: int = 1,
    joint_control: str = "computed-torque",
    plant: ArmPlant | None = None,
    sensing: SensingLoop | tuple[RangefinderArray, WallEstimator] | None = None,
    progress: Callable[[int], None] | None = None,
    approach: ApproachParams | None = None,
    retract: RetractParams | None = None,
    limits: SupervisorLimits | None = None,
    deputy: DeputyBlock | None = None,
    force_profile: Sequence[float] | None = None,
    kernel: bool | None = None,
) -> LoopLog:
    """Run the pass along ``trajectory`` (sampled at the controller's period) on ``wall``.

    ``wall`` is the real wall; the trajectory's points and tangents come from the drawing.
    ``sensing``: a :class:`SensingLoop` (or an array and an estimator, asked every sample, the
    angle corrected only). ``approach`` / ``retract``: the phases before and after the feed
    (None: start against the wall, stop at the feed's end). ``limits``: the supervisor's (None:
    none). ``deputy``: the deputy body turning the shell along the plan (the spiral; None: the
    shell at rest). ``force_profile``: the force set point F_d [N] per plan sample (the dwell
    plan's; None: ``desired_force`` throughout). ``substeps``: RK4 steps per control period.
    ``progress`` is called every 1000 samples with the number done. ``kernel``: run the samples
    on the compiled loop (:mod:`polishbot.sim.compiled_loop`; None: where the plant is compiled
    and the controller has a port there), or in the interpreter, block by block (False: the
    reference; the same bits). Raises
    :class:`~polishbot.robot.UnreachableError` if the planned path leaves the arm's workspace,
    :class:`~polishbot.sim.plant.IntegrationError` if the integration goes unstable.
    """
    if isinstance(sensing, tuple):
        sensing = SensingLoop(sensing[0], sensing[1], estimate_every=1, correct_distance=False)
    if joint_control not in JOINT_CONTROL:
        raise ParameterError("joint_control", joint_control, f"must be one of {', '.join(JOINT_CONTROL)}")
    dt = float(trajectory.t[1] - trajectory.t[0])
    plant = plant or ArmPlant(robot, wall)
    pts, tans = trajectory.point, trajectory.tangent
    gam = np.arctan2(tans[:, 1], tans[:, 0])
    normals = np.column_stack([np.sin(gam), -np.cos(gam)])
    bite0 = desired_force / plant.contact.stiffness
    # The rates and accelerations fed forward come from the planned motion alone (the nominal
    # bite): the drawing's path must lie in the workspace (else UnreachableError, before any work).
    nominal = pts - bite0 * normals
    try:
        q_nom = inverse_kinematics(robot, nominal[:, 0], nominal[:, 1], gam)
    except UnreachableError as exc:
        i = exc.index or 0
        x, y = pts[i]
        raise UnreachableError(
            exc.condition,
            f"the drawing leaves the arm's workspace at s = {trajectory.s[i] * 1e3:.1f} mm "
            f"(x = {x * 1e3:.1f}, y = {y * 1e3:.1f} mm, the tool normal to the wall): "
            f"{str(exc).split(': ', 1)[1]}",
        ) from None
    qd_a = np.asarray(np.gradient(q_nom, dt, axis=0), dtype=np.float64)
    qdd_a = np.asarray(np.gradient(qd_a, dt, axis=0), dtype=np.float64)

    # The start: against the wall at the nominal bite, or clear of it by the standoff.
    start = pts[0] - bite0 * normals[0] if approach is None else pts[0] + approach.standoff * normals[0]
    q0 = inverse_kinematics(robot, start[0], start[1], gam[0])
    y = [float(q0[0]), float(q0[1]), float(q0[2]), 0.0, 0.0, 0.0, 0.0, 0.0]
    joints = JointBlock(robot, joint_control, joint_bandwidth_hz, dt, (y[0], y[1], y[2]), plant.compiled)
    force = ForceBlock(force_controller, desired_force, force_gain, dt, force_profile)
    sense = SensingBlock(sensing, pts, dt) if sensing is not None else None
    supervisor = Supervisor(limits, plant.compiled) if limits is not None else None
    retract_pos = _retract_profile(retract, dt).tolist() if retract is not None else [0.0]
    if approach is None:
        force.start(bite0, desired_force, 0.0)
    p = _Pass(
        robot, wall, trajectory, dt, desired_force, substeps, plant, approach, retract, deputy, progress,
        sensing, joints, force, sense, supervisor, retract_pos, pts, normals, gam, trajectory.s, qd_a,
        qdd_a, (float(start[0]), float(start[1])), y, float(gam[0]),
        (float(normals[0][0]), float(normals[0][1])),
    )  # fmt: skip
    raw = None
    if plant.compiled if kernel is None else kernel:
        from polishbot.sim.compiled_loop import run_compiled

        raw = run_compiled(p)
    if raw is None:
        raw = _reference_loop(p)
    return _assemble(p, raw, pts, gam)


@dataclass
class _Pass:
    """What both loops start from: the pass's settings, its blocks and the plan as floats."""

    robot: RobotParams
    wall: Surface
    trajectory: PathTrajectory
    dt: float
    desired_force: float
    substeps: int
    plant: ArmPlant
    approach: ApproachParams | None
    retract: RetractParams | None
    deputy: DeputyBlock | None
    progress: Callable[[int], None] | None
    sensing: SensingLoop | None
    joints: JointBlock
    force: ForceBlock
    sense: SensingBlock | None
    supervisor: Supervisor | None
    retract_pos: list[float]
    pts: Array
    nrm: Array
    gam: Array
    s: Array
    qd: Array
    qdd: Array
    start: tuple[float, float]
    y0: list[float]
    g0: float
    n0: tuple[float, float]


@dataclass
class LoopRaw:
    """What a loop hands to the log: its rows (the 38 columns of :func:`_reference_loop` first), the
    controller's mode per row, the queries' sample, answer (valid, stale, x, y, γ) and whether
    the tracks took it, the faults, the readings and mount angles, and the outcome."""

    rows: Array
    modes: tuple[str, ...]
    idx: list[int]
    est: Array | list[tuple[bool, bool, float, float, float]]
    taken: npt.NDArray[np.bool_]
    faults: dict[str, int]
    readings: Array | None
    mount: Array | None
    reason: AbortReason | None
    force_peak: float


def _reference_loop(p: _Pass) -> LoopRaw:
    """Run the pass's samples in the interpreter, block by block (the reference)."""
    robot, dt, approach, retract, deputy = p.robot, p.dt, p.approach, p.retract, p.deputy
    plant, joints, force, sense, supervisor = p.plant, p.joints, p.force, p.sense, p.supervisor
    # Lists of floats: the interpreter indexes them several times faster than arrays.
    pts_l = cast("list[list[float]]", p.pts.tolist())
    nrm_l = cast("list[list[float]]", p.nrm.tolist())
    gam_l, s_l = cast("list[float]", p.gam.tolist()), cast("list[float]", p.s.tolist())
    qd_l = cast("list[list[float]]", p.qd.tolist())
    qdd_l = cast("list[list[float]]", p.qdd.tolist())
    retract_pos, sensing, substeps, desired_force, progress = (
        p.retract_pos, p.sensing, p.substeps, p.desired_force, p.progress,
    )  # fmt: skip
    r = robot.r
    n_traj = len(s_l)
    y = list(p.y0)
    zero3 = (0.0, 0.0, 0.0)
    phase = APPROACH if approach is not None else POLISH
    # The approach's reference (the tool centre, moving along the first normal) and speed.
    a_cx, a_cy = p.start[0] + r * p.n0[0], p.start[1] + r * p.n0[1]
    a_speed = 0.0
    phase_t = 0.0
    settled_for = 0
    touched = approach is None
    r_from = (0.0, 0.0, 0.0, 0.0, 0.0)  # retract: s, feed, tool distance, offset, angle correction
    r_k = 0
    reason: AbortReason | None = None
    j = 0
    g_tool = p.g0
    q_last: tuple[float, float, float] = (y[0], y[1], y[2])
    rows: list[tuple[float, ...]] = []
    modes: list[str] = []
    k_max = n_traj + 10**7  # bounded below by the phases; a guard against a loop without end
    fast = plant.fast
    stiffness = plant.contact.stiffness
    touch_every = sensing.estimate_every if sensing is not None else 1
    deputy_row: tuple[float, ...] = (0.0,) * 7
    for k in range(k_max):
        t = k * dt
        if deputy is not None:
            fast.shell_rate = deputy.rate
            shift = deputy.wall_shift
            fast.wall_shift = shift
            if sense is not None:
                sense.s.array.wall_shift_y = shift[0]
        fn, nxc, nyc, cx, cy = fast.observe(y)
        penetration, slip_in, wrench = fast.last[1], fast.last[2], fast.force
        slip_z, _, load = fast.out_of_plane
        if deputy is not None:
            rate_k = deputy.rate
            phi_ref, phi_k = deputy.step(j, load)
            deputy_row = (phi_k, phi_ref, rate_k, deputy.torque, load, float(deputy.saturated), shift[0])
        px, py = pts_l[j]
        nx, ny = nrm_l[j]
        gamma, s = gam_l[j], s_l[j]
        if sense is not None:
            so = sense.step(k, t, y[0] + robot.l1, j, s, px, py, nx, ny, gamma)
            corr_g, off, have = so.angle, so.offset, so.have
        else:
            corr_g, off, have = 0.0, 0.0, False
        # The wall point the sensors say the plan's point is at (along the drawing's normal).
        pcx, pcy = px - off * nx, py - off * ny
        bite = 0.0
        qd, qdd = zero3, zero3
        if phase == APPROACH:
            assert approach is not None
            g_tool = gamma
            # The tool surface's gap to the wall as drawn and as sensed: slow down for the nearer,
            # look as far as the farther.
            gap_drawn = (a_cx - px) * nx + (a_cy - py) * ny - r
            gap_sensed = gap_drawn + off
            gap = min(gap_drawn, gap_sensed)
            goal = min(max(approach.gain * gap, approach.touch_speed), approach.max_speed)
            dv = approach.accel * dt
            a_speed += min(max(goal - a_speed, -dv), dv)
            a_cx -= a_speed * dt * nx
            a_cy -= a_speed * dt * ny
            cx_ref, cy_ref = a_cx, a_cy
            bite = -gap_sensed
            if fn >= approach.touch_force:
                phase, phase_t, touched = LANDING, 0.0, True
                bite_now = -gap_drawn
                if sense is not None:
                    # The touch is where the wall is: the tracks start from it, and the bite is
                    # the tool's against it.
                    wo, wa = _touch_measurement(fn, stiffness, r, cx, cy, nxc, nyc, px, py, nx, ny, gamma)
                    sense.touch(k, s, wo, wa, TOUCH_SIGMA_OFFSET, TOUCH_SIGMA_ANGLE, first=True)
                    corr_g, off = sense.angle.output, sense.offset.output
                    pcx, pcy = px - off * nx, py - off * ny
                    bite_now = -((a_cx - pcx) * nx + (a_cy - pcy) * ny - r)
                force.start(bite_now, fn, approach.ramp_s)
            elif max(gap_drawn, gap_sensed) < -approach.overrun and reason is None:
                reason = AbortReason(
                    "no_contact",
                    f"no contact {approach.overrun * 1e3:.3g} mm past where the wall was expected",
                    t, cx, cy, s,
                )  # fmt: skip
        if phase in (LANDING, POLISH):
            if sense is not None and fn > 0.0 and k % touch_every == 0:
                # The contact measures the wall where the tool is (see SensingBlock.touch).
                wo, wa = _touch_measurement(fn, stiffness, r, cx, cy, nxc, nyc, px, py, nx, ny, gamma)
                sense.touch(k, s, wo, wa, TOUCH_SIGMA_OFFSET, TOUCH_SIGMA_ANGLE)
            g_tool = gamma + corr_g
            bite = force.step(fn, j)
            # The tool's centre stands off the corrected wall point along the wall's normal as
            # tracked (the drawing's where the sensors have nothing to say).
            ntx, nty = math.sin(g_tool), -math.cos(g_tool)
            cx_ref, cy_ref = pcx + (r - bite) * ntx, pcy + (r - bite) * nty
            if phase == POLISH:
                qd, qdd = tuple(qd_l[j]), tuple(qdd_l[j])  # type: ignore[assignment]
            else:
                assert approach is not None
                ok = abs(fn - desired_force) < 0.05 * desired_force and phase_t >= approach.ramp_s
                settled_for = settled_for + 1 if ok else 0
                if settled_for * dt >= 0.02 or phase_t >= approach.max_landing_s:
                    phase, phase_t = POLISH, -dt  # the feed starts at the next sample
        if phase == RETRACT:
            assert retract is not None
            s0, v0, d0, g_off, g_corr = r_from
            tau = r_k * dt
            t_stop = v0 / retract.accel
            s_t = s0 + (v0 * tau - 0.5 * retract.accel * tau * tau if tau < t_stop else 0.5 * v0 * t_stop)
            jr = min(bisect.bisect_right(s_l, s_t) - 1, n_traj - 1) if v0 > 0.0 else j
            px, py = pts_l[jr]
            nx, ny = nrm_l[jr]
            g_tool = gam_l[jr] + g_corr
            ntx, nty = math.sin(g_tool), -math.cos(g_tool)
            d = d0 + retract_pos[min(r_k, len(retract_pos) - 1)]
            cx_ref, cy_ref = px - g_off * nx + d * ntx, py - g_off * ny + d * nty
            r_k += 1
        try:
            q_ref = joints.reference(cx_ref, cy_ref, g_tool)
        except UnreachableError as exc:
            # Hold the last reference; outside the retract, that is a workspace violation.
            q_ref = q_last
            if phase != RETRACT:
                reason = reason or AbortReason(
                    "workspace", f"the target left the workspace ({exc})", t, cx, cy, s
                )
        q_last = q_ref
        s1, s2, s3, _, _, _ = joints.step(y, q_ref, qd, qdd)
        if supervisor is not None:
            gamma_c = math.atan2(nxc, -nyc)  # the contact normal's wall angle (n̂ = (sin γ, −cos γ))
            angle_err = math.remainder(y[2] - gamma_c - 0.5 * math.pi, 2.0 * math.pi)
            verdict = supervisor.step(
                t, PHASES[phase] if phase != LANDING else "polish", (y[0], y[1], y[2]), fn, penetration,
                angle_err, cx, cy, s, touched and phase == POLISH, phase_t,
            )  # fmt: skip
            reason = reason or verdict
        rows.append(
            (t, y[0], y[1], y[2], q_ref[0], q_ref[1], q_ref[2], s1, s2, s3, fn, bite, y[6], cx, cy, g_tool,
             off, float(joints.saturated), float(have), float(phase), float(j), y[3], y[4], y[5], y[7],
             *wrench, slip_in, slip_z, *deputy_row, force.used)
        )  # fmt: skip
        modes.append(force.mode if phase in (LANDING, POLISH) else PHASES[phase])
        if reason is not None and phase != RETRACT:
            if retract is None:
                break
            feed = float(p.trajectory.v[j]) if phase == POLISH else 0.0
            r_from = _retract_start(cx, cy, s, feed, px, py, nx, ny, off, g_tool, gamma)
            r_k, phase, phase_t = 0, RETRACT, 0.0
        phase_t += dt
        if phase == POLISH:
            if j + 1 >= n_traj:
                if retract is None:
                    break
                r_from = _retract_start(cx, cy, s, 0.0, px, py, nx, ny, off, g_tool, gamma)
                r_k, phase, phase_t = 0, RETRACT, 0.0
            else:
                j += 1
        elif phase == RETRACT and r_k >= len(retract_pos):
            break
        y = plant.step_floats(y, (s1, s2, s3), dt, substeps)
        if progress is not None and (k + 1) % 1000 == 0:
            progress(k + 1)
    a = np.array(rows, dtype=np.float64).reshape(len(rows), 38)
    return LoopRaw(
        a,
        tuple(modes),
        sense.idx if sense else [],
        [row[:5] for row in sense.rows] if sense else [],
        np.array([row[5] for row in sense.rows], dtype=bool) if sense else np.zeros(0, dtype=bool),
        sense.faults() if sense is not None else {},
        np.array(sense.readings, dtype=np.float64).reshape(-1, 9) if sense else None,
        np.array(sense.mount, dtype=np.float64) if sense else None,
        reason,
        float(supervisor.force_peak) if supervisor is not None else float(a[:, 10].max(initial=0.0)),
    )


def _assemble(p: _Pass, raw: LoopRaw, pts: Array, gam: Array) -> LoopLog:
    """Return the log of a loop's raw output: the rows split into their series, the path error
    and the touch found on the real wall."""
    wall, r, deputy = p.wall, p.robot.r, p.deputy
    a = raw.rows
    centres = a[:, 13:15]
    plan_index = a[:, 20].astype(np.int64)
    # Path error: where the tool touches the real wall against where the plan of the same sample
    # wants it (its point carried onto the real wall). The touch is the contact point, the centre
    # less r along the wall's normal, projected onto the wall: projected from the centre itself,
    # 25 mm off a 1 mm polyline, the nearest point would flip between neighbouring chords at every
    # vertex (a ±0.04 mm ripple at the vertex rate).
    # With the deputy turning the shell, the wall moved along y by the runout: found in its own
    # frame, then moved back.
    moved = np.column_stack([np.zeros(len(a)), a[:, 36]]) if deputy is not None else np.zeros((len(a), 2))
    s_c, _, _ = wall.closest(centres - moved)
    touch_s, touch, _ = wall.closest(centres - moved - r * wall.normal(s_c))
    touch = touch + moved
    wanted_s, wanted, _ = wall.closest(pts[plan_index] - moved)
    wanted = wanted + moved
    est = _estimates(raw.idx, raw.est, gam)
    spans: list[int | tuple[int, int]] = [0, (1, 4), (4, 7), (7, 10), 10, 11, 12, (13, 15), 15, 16]
    spans += [(21, 24), 24, (25, 28), (28, 30), 37]
    if deputy is not None:
        spans.append((30, 37))
    t, q, q_ref, tau, fn, bite, w, cx, gt, off, dq, wd, loads, slips, used, *dep = _columns(a, spans)
    return LoopLog(
        t,
        q,
        q_ref,
        tau,
        fn,
        bite,
        np.hypot(*(touch - wanted).T),
        w,
        a[:, 17] > 0.5,
        a[:, 18] > 0.5,
        raw.modes,
        gt,
        off,
        *est,
        raw.faults,
        touch,
        a[:, 19].astype(np.int8),
        plan_index,
        cx,
        "aborted" if raw.reason is not None else "completed",
        raw.reason,
        raw.force_peak,
        raw.taken,
        dq,
        wd,
        raw.readings,
        raw.mount,
        loads,
        slips,
        dep[0] if dep else None,
        used,
        touch_s,
        wanted_s,
    )


#: Rows per block of :func:`_columns` (40 columns: 1.3 MB, within a core's cache).
_COLUMN_BLOCK = 4096


def _columns(a: Array, columns: Sequence[int | tuple[int, int]]) -> list[Array]:
    """Return copies of the columns (an index) and runs of columns (a half-open pair) of the
    table ``a``, filled a block of rows at a time: a strided copy of each would read the whole
    table once per column (1.4 s of the full coverage's 1.2 million rows, against 0.2 s)."""
    n = len(a)
    out = [np.empty(n) if isinstance(c, int) else np.empty((n, c[1] - c[0])) for c in columns]
    for k in range(0, n, _COLUMN_BLOCK):
        block = a[k : k + _COLUMN_BLOCK]
        for c, o in zip(columns, out, strict=True):
            o[k : k + _COLUMN_BLOCK] = block[:, c] if isinstance(c, int) else block[:, c[0] : c[1]]
    return out


@register_jitable
def _retract_start(
    cx: float, cy: float, s: float, v: float, px: float, py: float, nx: float, ny: float,
    off: float, g_tool: float, gamma: float,
) -> tuple[float, float, float, float, float]:  # fmt: skip
    """Return the retract's start: the plan's arc length [m] and feed [m/s] then, the tool
    centre's distance [m] from the corrected wall point along the tool's normal (so that the
    retract's reference starts where the tool is), the wall's offset and the tool angle's
    correction to the plan's."""
    ntx, nty = math.sin(g_tool), -math.cos(g_tool)
    dist = (cx - (px - off * nx)) * ntx + (cy - (py - off * ny)) * nty
    return s, v, dist, off, g_tool - gamma


@register_jitable
def _touch_measurement(
    fn: float, stiffness: float, r: float, cx: float, cy: float, nxc: float, nyc: float,
    px: float, py: float, nx: float, ny: float, gamma: float,
) -> tuple[float, float]:  # fmt: skip
    """Return the wall's offset from the drawing [m] and the angle correction [rad] that the
    contact measures: the wall point is the tool centre less the radius and the pad's
    compression F_n/k along the contact's normal."""
    comp = fn / stiffness
    wx, wy = cx - (r - comp) * nxc, cy - (r - comp) * nyc
    return (px - wx) * nx + (py - wy) * ny, remainder(math.atan2(nxc, -nyc) - gamma, 2.0 * math.pi)


def _estimates(
    idx: list[int], rows: Array | list[tuple[bool, bool, float, float, float]], gam: Array
) -> tuple[npt.NDArray[np.int64], npt.NDArray[np.bool_], npt.NDArray[np.bool_], Array, Array]:
    """Return the estimator's answers (rows of valid, stale, x, y, γ: a list, or a table with the
    flags as 0/1) as arrays, those not valid replaced by the last valid answer (before the first:
    zeros and the drawing's γ), so that no NaN is logged."""
    index = np.asarray(idx, dtype=np.int64)
    if len(rows) == 0:
        return index, np.zeros(0, dtype=bool), np.zeros(0, dtype=bool), np.zeros((0, 2)), np.zeros(0)
    arr = np.array(rows, dtype=np.float64)
    valid, stale = arr[:, 0] > 0.5, arr[:, 1] > 0.5
    point, gamma = arr[:, 2:4].copy(), arr[:, 4].copy()
    last_p, last_g = np.zeros(2), float(gam[0])
    for i in range(len(arr)):
        if valid[i]:
            last_p, last_g = point[i].copy(), float(gamma[i])
        else:
            point[i], gamma[i] = last_p, last_g
    return index, valid, stale, point, gamma
