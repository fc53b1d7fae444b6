"""A pass of the closed loop: the blocks set up, the loop's kernel run, the log assembled.

:func:`run_closed_loop` builds the arrays of every block (their parameters and their state at
the start, by name), runs :func:`polishbot.sim.loop.kernel.run` — compiled, or with
``compiled=False`` in the interpreter: the same function — a chunk of samples at a time (the
progress callback between chunks), and assembles the :class:`~polishbot.sim.loop.log.LoopLog`:
the rows by name, the path error and the touch found on the real wall, the estimator's answers,
the readings, the faults and the outcome.

Without ``approach`` the pass starts at rest against the wall at the nominal bite (the contact
law's depth at F_d: the planar studies of the tests); the job (:func:`polishbot.sim.job.job.run_job`)
always approaches.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
import numpy.typing as npt

from polishbot import plugins
from polishbot.control.base import KernelController
from polishbot.environment import Surface
from polishbot.errors import ParameterError
from polishbot.kernels import Bound, Fn, kernel
from polishbot.layout import new, spec, table
from polishbot.planning import PathTrajectory
from polishbot.robot import RobotParams, UnreachableError, inverse_kinematics, inverse_kinematics_s
from polishbot.robot.kinematics import ik_geometry
from polishbot.sensing import RangefinderArray, WallEstimator
from polishbot.sensing.array import ARRAY, GEOMETRY, READING, SENSOR
from polishbot.sensing.estimator import ANSWER, EST, LAST, UPDATE, Window, est_query, est_update
from polishbot.sensing.estimator import QUERY as EST_QUERY
from polishbot.sensing.fit import CFG, FIT
from polishbot.sim.loop import kernel as lk
from polishbot.sim.loop.blocks.deputy import PARAMS as DEP_P
from polishbot.sim.loop.blocks.deputy import STATE as DEP_S
from polishbot.sim.loop.blocks.deputy import DeputyBlock
from polishbot.sim.loop.blocks.encoders import encoder_arrays
from polishbot.sim.loop.blocks.force import FORCE
from polishbot.sim.loop.blocks.force_sensor import PARAMS as FT_PARAMS
from polishbot.sim.loop.blocks.force_sensor import STATE as FT_STATE
from polishbot.sim.loop.blocks.joints import JOINT_CONTROL, joint_gains
from polishbot.sim.loop.blocks.sensing import SensingLoop
from polishbot.sim.loop.blocks.supervisor import INPUTS, STATE, AbortReason, SupervisorLimits, reason, tables
from polishbot.sim.loop.blocks.tracker import PARAMS as TRACK_PARAMS
from polishbot.sim.loop.blocks.tracker import STATE as TRACK
from polishbot.sim.loop.blocks.tracker import track_reset
from polishbot.sim.loop.log import LOG, QUERY, LoopLog
from polishbot.sim.loop.phases import APPROACH, POLISH, ApproachParams, RetractParams, retract_profile
from polishbot.sim.plant.arm import N_Y, OBS, WORK_ROWS, ArmPlant, non_finite, plant_state

__all__ = ["CHUNK_ROWS", "TOUCH_SIGMA_ANGLE", "TOUCH_SIGMA_OFFSET", "run_closed_loop"]

Array = npt.NDArray[np.float64]
#: The σ given to the contact's measurement of the wall: offset [m] (the pad's compression
#: inferred from F_n, the joint encoders) and angle [rad] (the force sensor's direction).
TOUCH_SIGMA_OFFSET = 5e-5
TOUCH_SIGMA_ANGLE = 0.003
#: Rows of the log per return of the kernel (and per call of ``progress``).
CHUNK_ROWS = 8192
#: Rows of the log made room for beyond the plan's and the retract's, for the approach (more are
#: added when it takes longer).
SPARE_ROWS = 4 * CHUNK_ROWS


def run_closed_loop(
    robot: RobotParams,
    wall: Surface,
    trajectory: PathTrajectory,
    force_controller: KernelController,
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
    compiled: bool | None = None,
    force_sensor: lk.ForceSensor | None = None,
    encoders: lk.Encoders | None = None,
    contact_threshold: float = 0.0,
    friction_feedforward: tuple[float, float, float] = (0.0, 0.0, 0.0),
    friction_v: tuple[float, float, float] = (0.01, 0.01, 0.01),
) -> LoopLog:
    """Run the pass along ``trajectory`` (sampled at the controller's period) on ``wall``.

    ``wall`` is the real wall; the trajectory's points and tangents come from the drawing.
    ``force_controller`` is a registered controller (:mod:`polishbot.plugins`) from Python:
    :class:`~polishbot.control.PID`, :class:`~polishbot.control.HSIC`, ... ``sensing``: a
    :class:`SensingLoop` (or an array and an estimator, asked every sample, the angle corrected
    only). ``approach`` / ``retract``: the phases before and after the feed (None: start against
    the wall, stop at the feed's end). ``limits``: the supervisor's (None: none). ``deputy``: the
    deputy body turning the shell along the plan (the spiral; None: the shell at rest).
    ``force_profile``: the force set point F_d [N] per plan sample (the dwell plan's; None:
    ``desired_force`` throughout). ``force_sensor``: the sensor the controller reads
    (:func:`polishbot.sim.loop.blocks.force_sensor.build`'s arrays; None: it reads the contact's
    normal force). ``encoders``: the joints' encoders the joint loops and the supervisor read
    (:func:`polishbot.sim.loop.blocks.encoders.encoder_arrays`; None: they read the state).
    ``substeps``: RK4 steps per control period. ``progress`` is
    called every :data:`CHUNK_ROWS` samples with the number done. ``compiled``: the kernel runs
    compiled (default: as the plant does), else in the interpreter; the same bits. Raises
    :class:`~polishbot.robot.UnreachableError` if the planned path leaves the arm's workspace,
    :class:`~polishbot.sim.plant.IntegrationError` if the integration goes unstable.
    ``contact_threshold``: a force reading above this is contact [N], for the wall's measurement
    by the contact and for the supervisor (0: any positive reading). ``friction_feedforward``:
    the Coulomb friction each motor feeds forward, its sign smoothed over ``friction_v``
    (:mod:`polishbot.sim.loop.blocks.joints`).
    """
    if isinstance(sensing, tuple):
        sensing = SensingLoop(sensing[0], sensing[1], estimate_every=1, correct_distance=False)
    if joint_control not in JOINT_CONTROL:
        raise ParameterError("joint_control", joint_control, f"must be one of {', '.join(JOINT_CONTROL)}")
    if not isinstance(force_controller, KernelController):
        raise TypeError(
            f"force_controller must be a registered controller (polishbot.plugins), not {force_controller!r}"
        )
    dt = float(trajectory.t[1] - trajectory.t[0])
    plant = plant or ArmPlant(robot, wall)
    run_compiled = plant.compiled if compiled is None else compiled
    pts, tans = trajectory.point, trajectory.tangent
    gam = np.arctan2(tans[:, 1], tans[:, 0])
    normals = np.column_stack([np.sin(gam), -np.cos(gam)])
    bite0 = plant.depth(desired_force)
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
    q0t = (float(q0[0]), float(q0[1]), float(q0[2]))
    n_traj = len(trajectory.s)
    retract_pos = retract_profile(retract, dt) if retract is not None else np.zeros(1)

    reg = force_controller.registration
    K = new(
        lk.CONFIG, dt=dt, r=robot.r, l1=robot.l1, fd=desired_force, force_gain=force_gain, substeps=substeps,
        n_traj=n_traj, k_max=n_traj + 10**7, has_retract=float(retract is not None),
        n_retract=len(retract_pos), has_supervisor=float(limits is not None),
        joint_mode=JOINT_CONTROL.index(joint_control), has_profile=float(force_profile is not None),
        resync=plant.resync, mode_slot=spec(reg.state).start("mode"), n_modes=len(reg.modes),
        every=sensing.estimate_every if sensing is not None else 1,
        has_force_sensor=float(force_sensor is not None), has_encoders=float(encoders is not None),
        f_contact=contact_threshold,
    )  # fmt: skip
    if approach is not None:
        a = approach
        K[lk.CONFIG.v_max], K[lk.CONFIG.v_touch], K[lk.CONFIG.approach_gain] = (
            a.max_speed,
            a.touch_speed,
            a.gain,
        )
        K[lk.CONFIG.approach_accel], K[lk.CONFIG.f_touch], K[lk.CONFIG.ramp] = (
            a.accel,
            a.touch_force,
            a.ramp_s,
        )
        K[lk.CONFIG.max_landing], K[lk.CONFIG.overrun] = a.max_landing_s, a.overrun
    if retract is not None:
        K[lk.CONFIG.retract_accel] = retract.stop_accel
    S = new(
        lk.LOOP, phase=APPROACH if approach is not None else POLISH, touched=float(approach is None),
        touched_at=-1e9, g_tool=float(gam[0]), q_last=q0t, ref23=q0t[1:], observed=float(plant.observed),
        a_centre=(float(start[0] + robot.r * normals[0][0]), float(start[1] + robot.r * normals[0][1])),
    )  # fmt: skip
    plan = lk.Plan(
        np.ascontiguousarray(np.column_stack([pts, normals, gam, trajectory.s, qd_a, qdd_a, trajectory.v])),
        np.asarray(force_profile if force_profile is not None else [0.0], dtype=np.float64),
        np.zeros((1, 3)),
        np.ascontiguousarray(retract_pos, dtype=np.float64),
    )
    if deputy is not None:
        K[lk.CONFIG.has_deputy] = 1.0
        d = deputy.p
        G = lk.CONFIG.deputy
        K[G : G + spec(DEP_P).size] = new(
            DEP_P, inertia=d.inertia_kg_m2, friction=d.friction_N_m_s, torque_max=d.torque_max_N_m,
            kp=deputy.kp, kd=deputy.kd,
        )  # fmt: skip
        K[lk.CONFIG.runout], K[lk.CONFIG.runout_phase] = deputy.runout, deputy.runout_phase
        D = lk.LOOP.deputy
        S[D + DEP_S.angle], S[D + DEP_S.rate] = deputy.angle, deputy.rate
        plan = plan._replace(
            deputy=np.ascontiguousarray(
                np.column_stack([np.asarray(r, dtype=np.float64) for r in deputy.ref])
            )
        )
    y0 = plant_state(q0t)
    arm = lk.Plant(
        plant.params, plant.inputs, plant.law_params, plant.vertices, plant.tangents, plant.hint, y0,
        np.empty((WORK_ROWS, N_Y)), new(OBS), new(OBS),
    )  # fmt: skip
    joints = lk.Joints(
        np.array(robot.dynamics_constants, dtype=np.float64),
        joint_gains(robot, joint_bandwidth_hz, dt, q0t, friction_feedforward, friction_v),
        ik_geometry(robot),
    )  # fmt: skip
    fd0 = desired_force if force_profile is None else float(force_profile[0])
    ctrl = lk.Control(
        force_controller.params, force_controller.state, new(FORCE, f0=desired_force, fd=fd0, used=fd0)
    )
    reg.reset(ctrl.params, ctrl.state)
    if approach is None:  # the force block's start at the nominal bite
        ctrl.force[FORCE.base], ctrl.force[FORCE.f0] = bite0, desired_force
    tracks, sensors, est = _sensing(sensing, dt, K)
    fts = force_sensor if force_sensor is not None else _NO_FORCE_SENSOR
    enc = encoders if encoders is not None else _NO_ENCODERS
    tab = tables(limits if limits is not None else _NO_LIMITS)
    sup = lk.Supervision(
        new(INPUTS, dt=limits.dt if limits is not None else dt, gain_scale=1.0), new(STATE, limit=-1.0),
        tab.lp, tab.ls,
        new(INPUTS), np.zeros(tab.ls.shape[1]),
    )  # fmt: skip
    functions = (
        Fn(plugins.CONTROLLER_UPDATE, reg.update), Fn(plugins.CONTROLLER_RESET, reg.reset),
        Fn(plugins.CONTACT_FORCE, plant.law.force), Fn(plugins.CONTACT_DEPTH, plant.law.depth),
        tuple(Fn(plugins.LIMIT_CHECK, c) for c in tab.checks),
        # Without sensing, stand-ins of the estimator's kinds (never called; compiled in a moment).
        Fn(UPDATE, est_update if sensing is not None else _no_update),
        Fn(EST_QUERY, est_query if sensing is not None else _no_query),
    )  # fmt: skip
    log = np.empty((n_traj + len(retract_pos) + SPARE_ROWS, spec(LOG).size))
    queries = np.zeros((CHUNK_ROWS + 1, spec(QUERY).size))
    abort = new(lk.ABORT)
    done = 0
    q_rows: list[Array] = []
    readings: list[Array] = []
    step = Bound(lk.run, run_compiled)
    while True:
        logs = lk.Logs(log[done : done + CHUNK_ROWS], queries, abort)
        code = int(step(K, S, plan, arm, joints, ctrl, fts, enc, tracks, sensors, est, sup, logs, *functions))
        if sensing is not None:
            readings.append(sensors.log[: int(sensors.state[ARRAY.logged])].copy())
            sensors.state[ARRAY.logged] = 0.0
        done += int(S[lk.LOOP.n_rows])
        q_rows.append(queries[: int(S[lk.LOOP.n_queries])].copy())
        S[lk.LOOP.n_rows] = S[lk.LOOP.n_queries] = 0.0
        if code == lk.FAULT:
            raise non_finite(dt / substeps)
        if code == lk.DONE:
            break
        if done + CHUNK_ROWS > len(log):  # a long approach: a quarter more room
            log = np.concatenate([log[:done], np.empty((len(log) // 4 + CHUNK_ROWS, spec(LOG).size))])
        if progress is not None:
            progress(int(S[lk.LOOP.now]))
    plant.observed = int(S[lk.LOOP.observed])
    if deputy is not None:
        D = lk.LOOP.deputy
        deputy.angle, deputy.rate = float(S[D + DEP_S.angle]), float(S[D + DEP_S.rate])
        deputy.torque, deputy.saturated = float(S[D + DEP_S.torque]), bool(S[D + DEP_S.saturated])
        if sensing is not None:
            sensing.array.wall_shift_y = deputy.runout * math.cos(deputy.angle + deputy.runout_phase)
    why = _reason(robot, approach, S, abort, tab, sup)
    faults: dict[str, int] = {}
    if sensing is not None:
        ts = tracks.state
        faults = {
            **sensing.estimator.faults,
            "estimate_rejected": int(ts[0, TRACK.rejected] + ts[1, TRACK.rejected]),
            "track_reset": int(ts[0, TRACK.resets] + ts[1, TRACK.resets]),
        }
    return _assemble(
        log[:done], np.concatenate(q_rows), np.concatenate(readings) if sensing is not None else None,
        wall, robot.r, pts, gam, deputy, reg.modes, faults, why,
    )  # fmt: skip


@kernel
def _no_update(
    X: Array, cfg: Array, bf: Array, ba: Array, br: Array, bt: Array, bp: Array, bfl: Array, rows: Array,
    first: int, count: int, t: float,
) -> None:  # fmt: skip
    """The estimator's update where the loop has no sensing (never called)."""


@kernel
def _no_query(
    X: Array, cfg: Array, bf: Array, ba: Array, br: Array, bp: Array, bfl: Array, model: Array, cand: Array,
    last: Array, ox: float, oy: float, dx: float, dy: float, out: Array,
) -> None:  # fmt: skip
    """The estimator's query where the loop has no sensing (never called)."""


#: The force sensor's stand-in where the controller reads F_n itself (never read).
_NO_FORCE_SENSOR = lk.ForceSensor(
    np.zeros(spec(FT_PARAMS).size), np.zeros(spec(FT_STATE).size), np.zeros((1, 2)), np.random.default_rng(0)
)
#: The encoders' stand-in where the loops read the state itself (never read).
_NO_ENCODERS = lk.Encoders(*encoder_arrays((0.0, 0.0, 0.0), 0.0, 1e-3))
_NO_LIMITS = SupervisorLimits(math.inf, math.inf, math.inf, math.inf, ((-math.inf, math.inf),) * 3)


def _sensing(sensing: SensingLoop | None, dt: float, K: Array) -> tuple[lk.Tracks, lk.Sensors, lk.Estimator]:
    """Return the tracks', rangefinders' and estimator's arrays, reset (stand-ins without
    sensing); the array's and the estimator's are those objects' own, so that they end as the
    pass left them."""
    if sensing is None:
        tracks = lk.Tracks(
            np.zeros((2, spec(TRACK_PARAMS).size)), np.zeros((2, spec(TRACK).size)), np.zeros((2, 1, 3))
        )
        sensors = lk.Sensors(
            np.zeros((2, 2)), np.zeros((3, spec(SENSOR).size)), new(GEOMETRY), np.zeros((0, 2)),
            np.random.default_rng(0), new(ARRAY), np.zeros((1, spec(READING).size)),
            np.zeros((1, spec(READING).size)), np.zeros((3, 2)), np.zeros((3, 2)),
        )  # fmt: skip
        w = Window.empty(1)
        est = lk.Estimator(new(EST), new(CFG), *w.arrays(), new(FIT), new(FIT), new(LAST), new(ANSWER))
        return tracks, sensors, est
    K[lk.CONFIG.has_sense], K[lk.CONFIG.correct] = 1.0, float(sensing.correct_distance)
    K[lk.CONFIG.look] = max(0, round(sensing.look_ahead / dt))
    g = sensing.array.geometry
    K[lk.CONFIG.mount_a], K[lk.CONFIG.mount_l0] = g.a, g.l0
    K[lk.CONFIG.sigma_offset], K[lk.CONFIG.sigma_angle] = TOUCH_SIGMA_OFFSET, TOUCH_SIGMA_ANGLE
    tp = np.stack([sensing.distance.array(dt), sensing.angle.array(dt)])
    ts = np.zeros((2, spec(TRACK).size))
    track_reset(tp[0], ts[0])
    track_reset(tp[1], ts[1])
    held = np.zeros((2, max(sensing.distance.reset_after, sensing.angle.reset_after) + 1, 3))
    arr = sensing.array
    arr.reset()
    room = arr.pending + 3 * CHUNK_ROWS + 64
    sensors = lk.Sensors(
        arr.vertices, arr.spec, arr.geo, arr.blackout_table, arr.rng, arr.state, arr.queue,
        np.zeros((room, spec(READING).size)), np.zeros((3, 2)), np.zeros((3, 2)),
    )  # fmt: skip
    e = sensing.estimator
    e.reset()
    # Room for the window and a chunk's readings (the kernel cannot grow the buffers).
    e.window = Window.empty(e.config.max_points + arr.pending + 64)
    w = e.window
    est = lk.Estimator(
        e.X, e.cfg, w.faces, w.axes, w.ranges, w.times, w.points, w.flagged, e.fit_held, e.fit_cand,
        e.last_held, e.out,
    )  # fmt: skip
    return lk.Tracks(tp, ts, held), sensors, est


def _reason(
    robot: RobotParams, approach: ApproachParams | None, S: Array, A: Array, tab: Any, sup: lk.Supervision
) -> AbortReason | None:
    """Return why the loop stopped early, in words (None: it did not)."""
    source = int(S[lk.LOOP.abort])
    if source == 0:
        return None
    t, cx, cy, s = (
        float(A[lk.ABORT.t]),
        float(A[lk.ABORT.centre]),
        float(A[lk.ABORT.centre + 1]),
        float(A[lk.ABORT.s]),
    )
    if source == lk.OVERRUN:
        assert approach is not None
        return AbortReason(
            "no_contact",
            f"no contact {approach.overrun * 1e3:.3g} mm past where the wall was expected",
            t,
            cx,
            cy,
            s,
        )
    if source == lk.UNREACHABLE:
        x, y, g = (float(v) for v in A[lk.ABORT.target : lk.ABORT.target + 3])
        ref2, ref3 = (float(v) for v in A[lk.ABORT.ref23 : lk.ABORT.ref23 + 2])
        try:
            inverse_kinematics_s(robot, x, y, g, ref2, ref3)
        except UnreachableError as exc:
            return AbortReason("workspace", f"the target left the workspace ({exc})", t, cx, cy, s)
        raise AssertionError("the kernel's inverse kinematics refused a target the reference reaches")
    out = reason(tab, sup.state, sup.x_at, sup.s_at)
    assert out is not None
    return out


def _estimates(
    q: Array, gam: Array
) -> tuple[
    npt.NDArray[np.int64], npt.NDArray[np.bool_], npt.NDArray[np.bool_], Array, Array, npt.NDArray[np.bool_]
]:
    """Return the estimator's answers at its queries (rows of :data:`QUERY`) as arrays, those not
    valid replaced by the last valid answer (before the first: zeros and the drawing's γ), so
    that no NaN is logged."""
    cols = table(QUERY, q)
    valid = cols["valid"]
    # Each row's last valid row (−1 before the first): its answer is the row's.
    last = (
        np.maximum.accumulate(np.where(valid, np.arange(len(q)), -1))
        if len(q)
        else np.zeros(0, dtype=np.int64)
    )
    held = np.maximum(last, 0)
    before = last < 0
    point = np.where(before[:, None], 0.0, cols["point"][held])
    gamma = np.where(before, float(gam[0]), cols["gamma"][held])
    return cols["k"], valid, cols["stale"], point, gamma, cols["taken"]


def _assemble(
    rows: Array, q: Array, readings: Array | None, wall: Surface, r: float, pts: Array, gam: Array,
    deputy: DeputyBlock | None, modes: tuple[str, ...], faults: dict[str, int], why: AbortReason | None,
) -> LoopLog:  # fmt: skip
    """Return the log of the kernel's rows: the rows by name, the path error and the touch found
    on the real wall, the estimator's answers, the readings, the faults and the outcome."""
    c = table(LOG, rows)
    centres = c["tool_centre"]
    plan_index = c["plan_index"]
    # Path error: where the tool touches the real wall against where the plan of the same sample
    # wants it (its point carried onto the real wall). The touch is the contact point, the centre
    # less r along the wall's normal, projected onto the wall: projected from the centre itself,
    # 25 mm off a 1 mm polyline, the nearest point would flip between neighbouring chords at every
    # vertex (a ±0.04 mm ripple at the vertex rate). With the deputy turning the shell, the wall
    # moved along y by the runout: found in its own frame, then moved back.
    shift = c["deputy"][:, 6]
    moved = np.column_stack([np.zeros(len(rows)), shift]) if deputy is not None else np.zeros((len(rows), 2))
    s_c, _, _ = wall.closest(centres - moved)
    touch_s, touch, _ = wall.closest(centres - moved - r * wall.normal(s_c))
    touch = touch + moved
    wanted_s, wanted, _ = wall.closest(pts[plan_index] - moved)
    wanted = wanted + moved
    est_index, est_valid, est_stale, est_point, est_gamma, est_taken = _estimates(q, gam)
    names = np.array([*modes, "approach", "retract"])
    return LoopLog(
        t=c["t"], q=c["q"], q_ref=c["q_ref"], u=c["u"], normal_force=c["normal_force"], bite=c["bite"],
        path_error=np.hypot(*(touch - wanted).T), wall_mode=c["wall_mode"], saturated=c["saturated"],
        sensed=c["sensed"], force_mode=tuple(names[c["mode"]].tolist()), gamma_cmd=c["gamma_cmd"],
        correction=c["correction"], est_index=est_index, est_valid=est_valid, est_stale=est_stale,
        est_point=est_point, est_gamma=est_gamma, sensor_faults=faults, touch=touch, phase=c["phase"],
        plan_index=plan_index, tool_centre=centres, status="aborted" if why is not None else "completed",
        abort_reason=why, force_peak=float(c["normal_force"].max(initial=0.0)),
        est_taken=est_taken, qd=c["qd"], wall_rate=c["wall_rate"],
        wall_compliance=c["wall_compliance"], wall_mode_hz=c["wall_mode_hz"], gain_scale=c["gain_scale"],
        readings=readings,
        mount_angle=c["mount_angle"] if readings is not None else None, contact_wrench=c["contact_wrench"],
        slip=c["slip"], deputy=c["deputy"] if deputy is not None else None, force_ref=c["force_ref"],
        touch_s=touch_s, wanted_s=wanted_s, measured_force=c["measured_force"],
    )  # fmt: skip
