"""The closed loop's pass on its compiled kernel (:mod:`polishbot.sim._loop_kernel`).

:func:`run_compiled` packs the blocks :func:`~polishbot.sim.closed_loop.run_closed_loop` built
(their settings and their state at the start) into the kernel's arrays, runs it, and serves what
it hands back. The rangefinders and the wall estimator (a :class:`WallEstimator` with its
compiled refit) run in the kernel; every thousand samples this module keeps the rows, logs the
readings and calls ``progress``. With the numpy refit the estimator stays here:
at each query it runs the updates the kernel recorded since the last one, in order, then the
query, and hands the answer in. The log is the same, bit for bit, as the interpreter's run of the blocks
(``tests/sim/test_loop_kernel.py``).

A controller other than :class:`~polishbot.control.PID`, :class:`~polishbot.control.HSIC` and
:class:`~polishbot.control.ExtendedHSIC` (exactly those types) has no port in the kernel: the
pass then runs in the interpreter (``run_compiled`` returns None).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import numpy as np
import numpy.typing as npt

from polishbot.control import HSIC, PID, ExtendedHSIC
from polishbot.control.base import Controller
from polishbot.robot import UnreachableError, inverse_kinematics_s
from polishbot.sensing import Reading, WallEstimator
from polishbot.sensing import _estimator_kernel as ek
from polishbot.sensing.estimator import (
    COLD_START_EXTRA,
    FAULT_KINDS,
    RESTART_AFTER,
    _kernel_settings,
    _top_order,
)
from polishbot.sim import _loop_kernel as lk
from polishbot.sim.blocks.sensing import STATUS_CODES
from polishbot.sim.blocks.supervisor import CODES, AbortReason
from polishbot.sim.blocks.tracker import Track
from polishbot.sim.fast import RESYNC_EVERY, CompiledRHS
from polishbot.sim.plant import non_finite

if TYPE_CHECKING:
    from polishbot.sim.closed_loop import LoopRaw, _Pass

__all__ = ["controller_arrays", "run_compiled"]

Array = npt.NDArray[np.float64]
#: The readings' status by the kernel's code.
STATUS_NAMES = {code: name for name, code in STATUS_CODES.items()}
#: Rows of the log per return to Python (and per call of ``progress``).
CHUNK_ROWS = 1000
#: Rows of the log made room for beyond the plan's and the retract's, for the approach (more are
#: added when it takes longer).
SPARE_ROWS = 4 * CHUNK_ROWS


def controller_arrays(controller: Controller) -> tuple[Array, Array] | None:
    """Return the kernel's parameters and state of ``controller`` (reset), or None if it has no
    port in the kernel."""
    cp = np.zeros(lk.CP_SIZE)
    kind = type(controller)
    if kind is PID:
        assert isinstance(controller, PID)
        cp[lk.C_KIND] = 0.0
        cp[lk.C_AW] = float(controller.anti_windup)
        tf = controller.derivative_filter
        cp[lk.C_TF] = math.nan if tf is None else tf
    elif kind is HSIC or kind is ExtendedHSIC:
        assert isinstance(controller, HSIC)
        cp[lk.C_KIND] = 1.0 if kind is HSIC else 2.0
        cp[lk.C_E : lk.C_E + 4] = controller.e_thresholds
        cp[lk.C_DE : lk.C_DE + 4] = controller.de_thresholds
        cp[lk.C_RATE] = controller._rate_scale
        cp[lk.C_DSCALE] = controller._d_scale
        cp[lk.C_INTEG] = float(controller.integrate == "always")
        cp[lk.C_CLAMP] = float(controller.clamp == "all")
        cp[lk.C_FIRST0] = float(controller.first_difference == "zero")
        cp[lk.C_INCR] = float(controller.form == "incremental")
        cp[lk.C_PERSEC] = float(controller.derivative == "per_second")
        if isinstance(controller, ExtendedHSIC):
            for i, mode in enumerate(("pid", "pd", "p")):
                cp[lk.C_GAINS + 3 * i : lk.C_GAINS + 3 * i + 3] = controller.gains[mode]
            cp[lk.C_MEM_GAIN] = controller.memory_gain
            cp[lk.C_MEM_DECAY] = controller.memory_decay
            cp[lk.C_INHIBIT] = controller.inhibit_samples
    else:
        return None
    cp[lk.C_KP], cp[lk.C_KI], cp[lk.C_KD] = controller.kp, controller.ki, controller.kd
    cp[lk.C_DT], cp[lk.C_UMAX] = controller.dt, controller.u_max
    cs = np.zeros(lk.CS_SIZE)
    lk.ctrl_reset(cp, cs)
    return cp, cs


def _controller_back(controller: Controller, cs: Array) -> None:
    """Leave ``controller`` in the state the kernel's run ended in (its peaks' list aside)."""
    c = controller
    c.u = float(cs[lk.S_U])  # type: ignore[attr-defined]
    c.e_prev = float(cs[lk.S_EPREV])  # type: ignore[attr-defined]
    c.integral = float(cs[lk.S_INT])  # type: ignore[attr-defined]
    c._mode = lk.MODE_NAMES[int(cs[lk.S_MODE])]  # type: ignore[attr-defined]
    c._faults = int(cs[lk.S_FAULTS])  # type: ignore[attr-defined]
    if isinstance(c, PID):
        c.d_term = float(cs[lk.S_DTERM])
    if isinstance(c, HSIC):
        c.de_prev = float(cs[lk.S_DEPREV])
        c.n = int(cs[lk.S_N])
    if isinstance(c, ExtendedHSIC):
        c.memory = float(cs[lk.S_MEM])
        c.growing = bool(cs[lk.S_GROW])
        c.inhibit_left = int(cs[lk.S_INHIB])


def _track_arrays(track: Track) -> tuple[Array, Array, Array]:
    p = track.params
    tp = np.array(
        [
            p.initial_slope_sigma * p.initial_slope_sigma, p.q, p.sigma_floor, p.gate, p.reset_after,
            p.reset_span, p.min_spacing, p.max_rate, p.max_step, p.limit, track._alpha, track.dt,
        ]
    )  # fmt: skip
    ts = np.zeros(lk.TS_SIZE)
    ts[lk.V_VAL], ts[lk.V_SLOPE] = track.value, track.slope
    ts[lk.V_P00], ts[lk.V_P01], ts[lk.V_P11] = track.p00, track.p01, track.p11
    ts[lk.V_SLAST], ts[lk.V_OUT], ts[lk.V_HAVE] = track.s_last, track.output, float(track.have)
    ts[lk.V_ACC], ts[lk.V_REJ], ts[lk.V_RESETS] = track.accepted, track.rejected, track.resets
    ts[lk.V_SEST] = math.nan if track._s_estimate is None else track._s_estimate
    return tp, ts, np.zeros((p.reset_after + 1, 3))


def run_compiled(p: _Pass) -> LoopRaw | None:
    """Run the pass ``p`` on the compiled kernel; None if its controller has no port there."""
    from polishbot.sim.closed_loop import LoopRaw

    ctrl = controller_arrays(p.force.controller)
    if ctrl is None:
        return None
    cp, cs = ctrl
    fast = p.plant.fast
    if not isinstance(fast, CompiledRHS):  # the kernel steps a compiled plant
        return None
    fast._check(p.y0, (0.0, 0.0, 0.0), p.dt, p.substeps)  # the plant's own refusals, before any work
    robot, approach, retract, deputy, sense = p.robot, p.approach, p.retract, p.deputy, p.sense
    n_traj = len(p.s)
    plan = np.ascontiguousarray(
        np.column_stack([p.pts, p.nrm, p.gam, p.s, p.qd, p.qdd, p.trajectory.v]), dtype=np.float64
    )
    force = p.force
    K = np.zeros(lk.K_SIZE)
    K[lk.K_DT], K[lk.K_R], K[lk.K_L1] = p.dt, robot.r, robot.l1
    K[lk.K_STIFF], K[lk.K_FD], K[lk.K_FGAIN] = p.plant.contact.stiffness, p.desired_force, force.gain
    K[lk.K_SUBSTEPS], K[lk.K_NTRAJ], K[lk.K_KMAX] = p.substeps, n_traj, n_traj + 10**7
    K[lk.K_RESYNC] = RESYNC_EVERY
    if approach is not None:  # (the start, its standoff included, is in S)
        K[lk.K_VMAX : lk.K_OVERRUN + 1] = (
            approach.max_speed, approach.touch_speed, approach.gain, approach.accel,
            approach.touch_force, approach.ramp_s, approach.max_landing_s, approach.overrun,
        )  # fmt: skip
    if retract is not None:
        K[lk.K_HAS_RETRACT], K[lk.K_RACCEL] = 1.0, retract.accel
    K[lk.K_NRETRACT] = len(p.retract_pos)
    if sense is not None:
        from polishbot.sim.closed_loop import TOUCH_SIGMA_ANGLE, TOUCH_SIGMA_OFFSET

        K[lk.K_HAS_SENSE], K[lk.K_CORRECT] = 1.0, float(sense.s.correct_distance)
        K[lk.K_EVERY], K[lk.K_LOOK] = sense.s.estimate_every, sense.look
        K[lk.K_GEO_A], K[lk.K_GEO_L0] = sense.geo.a, sense.geo.l0
        K[lk.K_SIG_OFF], K[lk.K_SIG_ANG] = TOUCH_SIGMA_OFFSET, TOUCH_SIGMA_ANGLE
    else:
        K[lk.K_EVERY] = 1.0
    sup = p.supervisor
    K[lk.K_HAS_SUP] = float(sup is not None)
    K[lk.K_JMODE] = p.joints._mode
    K[lk.K_HAS_PROFILE] = float(force.profile is not None)
    profile = np.asarray(force.profile if force.profile is not None else [0.0], dtype=np.float64)
    dref = np.zeros((1, 3))
    if deputy is not None:
        K[lk.K_HAS_DEPUTY] = 1.0
        K[lk.K_DJ], K[lk.K_DB] = deputy.p.inertia_kg_m2, deputy.p.friction_N_m_s
        K[lk.K_DTMAX], K[lk.K_DKP], K[lk.K_DKD] = deputy.p.torque_max_N_m, deputy.kp, deputy.kd
        K[lk.K_RUNOUT], K[lk.K_RPHASE] = deputy.runout, deputy.runout_phase
        dref = np.ascontiguousarray(np.column_stack([np.asarray(r, dtype=np.float64) for r in deputy.ref]))

    S = np.zeros(lk.S_SIZE)
    S[lk.Y0 : lk.Y0 + 8] = p.y0
    r = robot.r
    S[lk.A_CX], S[lk.A_CY] = p.start[0] + r * p.n0[0], p.start[1] + r * p.n0[1]
    S[lk.TOUCHED] = float(approach is None)
    S[lk.G_TOOL] = p.g0
    S[lk.QL0 : lk.QL0 + 3] = p.y0[:3]
    S[lk.PHASE] = lk.APPROACH if approach is not None else lk.POLISH
    if deputy is not None:
        S[lk.D_ANGLE], S[lk.D_RATE] = deputy.angle, deputy.rate
    S[lk.F_BASE], S[lk.F_F0], S[lk.F_RAMP], S[lk.F_ELAPSED] = force.base, force.f0, force.ramp, force.elapsed
    S[lk.F_FD], S[lk.F_USED] = force.fd, force.used
    S[lk.TOUCHED_AT] = -1e9
    S[lk.J_REF2], S[lk.J_REF3] = p.joints.ref2, p.joints.ref3
    S[lk.J_INT : lk.J_INT + 3] = p.joints.integ
    S[lk.J_SAT] = float(p.joints.saturated)
    S[lk.OBSERVED] = fast._observed
    if sup is not None:
        lim, hist, st = sup._lim, sup._hist, sup._st
    else:
        lim, hist, st = np.zeros(21), np.zeros(1), np.zeros(5)
    if sense is not None:
        tp0, ts0, h0 = _track_arrays(sense.offset)
        tp1, ts1, h1 = _track_arrays(sense.angle)
        rows_held = max(len(h0), len(h1))
        held = np.zeros((2, rows_held, 3))
        tp, ts = np.stack([tp0, tp1]), np.stack([ts0, ts1])
    else:
        tp, ts, held = np.zeros((2, lk.TP_SIZE)), np.zeros((2, lk.TS_SIZE)), np.zeros((2, 1, 3))
    rangefinders = _array_arrays(p, S)
    queue, rbuf, ev = rangefinders[5:]
    estimator = _estimator_arrays(p, K)
    E = np.zeros(lk.E_SIZE)
    E[lk.E_K] = -1.0
    A = np.zeros(lk.A_SIZE)
    # The log: the kernel fills CHUNK_ROWS rows of it per call (every column of each row), in
    # place; room for the plan, the retract and an approach, and more when that takes longer.
    log = np.empty((n_traj + len(p.retract_pos) + SPARE_ROWS, lk.ROW))
    done = 0  # its rows filled
    rows = log[:CHUNK_ROWS]
    qrows = np.zeros((CHUNK_ROWS + 1, 7))
    aims = np.ascontiguousarray(plan[:, :2])
    rpos = np.asarray(p.retract_pos, dtype=np.float64)
    jc, jg, geo = (np.asarray(x, dtype=np.float64) for x in (p.joints._c, p.joints._g, p.joints._geo))
    args = [
        K, S, plan, aims, profile, dref, rpos, fast._P, fast._V, fast._T, fast._hint, jc, jg, geo,
        np.asarray(lim, dtype=np.float64), hist, st, cp, cs, tp, ts, held, E, rows, qrows, A,
        *rangefinders, *estimator,
    ]  # fmt: skip
    rows_arg = next(i for i, x in enumerate(args) if x is rows)
    in_kernel = K[lk.K_EST] != 0.0
    args += ek.loop_functions(in_kernel)

    queries: list[Array] = []
    readings: list[Array] = []
    while True:
        code = lk.run(*args)  # type: ignore[arg-type]
        if sense is not None:
            readings.append(_readings_log(S, rbuf, ev))
            if not in_kernel:
                _replay(p, S, rbuf, ev)
            S[lk.NREAD] = S[lk.NEV] = S[lk.EV_DONE] = 0.0
        if code == lk.SENSE:
            _query(p, S, ts, E, plan)
            continue
        if code == lk.FLUSH:
            continue
        done += int(S[lk.NROWS])
        queries.append(qrows[: int(S[lk.NQ])].copy())
        S[lk.NROWS] = S[lk.NQ] = 0.0
        if code == lk.FAULT:
            raise non_finite(p.dt / p.substeps)
        if code == lk.DONE:
            break
        if done + CHUNK_ROWS > len(log):  # a long approach: a quarter more room
            log = np.concatenate([log[:done], np.empty((len(log) // 4 + CHUNK_ROWS, lk.ROW))])
        args[rows_arg] = log[done : done + CHUNK_ROWS]
        if p.progress is not None:
            p.progress(int(S[lk.NOW]))
    fast._observed = int(S[lk.OBSERVED])
    if sense is not None:
        _array_back(p, S, queue)
    if deputy is not None:
        deputy.angle, deputy.rate = float(S[lk.D_ANGLE]), float(S[lk.D_RATE])
        deputy.torque, deputy.saturated = float(S[lk.D_TORQUE]), bool(S[lk.D_SAT])
    _controller_back(force.controller, cs)
    a = log[:done]
    q = np.concatenate(queries)
    modes = tuple(np.array(lk.MODE_NAMES)[a[:, 39].astype(np.int64)].tolist())
    faults: dict[str, int] = {}
    if sense is not None:
        if in_kernel:
            X = estimator[0]
            sense.s.estimator.faults = {name: int(X[ek.X_FAULTS + i]) for i, name in enumerate(FAULT_KINDS)}
        faults = {
            **sense.s.estimator.faults,
            "estimate_rejected": int(ts[0, lk.V_REJ] + ts[1, lk.V_REJ]),
            "track_reset": int(ts[0, lk.V_RESETS] + ts[1, lk.V_RESETS]),
        }
    est = np.column_stack([q[:, 1] != 0.0, q[:, 2] != 0.0, q[:, 3:6]])  # (bool() of each flag, as 0/1)
    return LoopRaw(
        a,  # its first 38 columns are the reference's (then the mount angle and the mode)
        modes,
        q[:, 0].astype(np.int64).tolist(),
        est,
        q[:, 6] > 0.5,
        faults,
        np.concatenate(readings) if sense is not None else None,
        a[:, 38].copy() if sense is not None else None,
        _reason(p, S, A),
        float(st[0]) if sup is not None else float(a[:, 10].max(initial=0.0)),
    )


def _array_arrays(p: _Pass, S: Array) -> tuple[Any, ...]:
    """Return the rangefinders' arrays for the kernel (see _loop_kernel.run), their clocks in S:
    the wall they see, the sensors' specs, the geometry, the blackouts, the generator (numpy's
    own: the kernel draws the same numbers from it), the queue, the log and the updates."""
    if p.sense is None:
        dummy = (np.zeros((2, 2)), np.zeros((3, 11)), np.zeros(5), np.zeros((0, 2)))
        return (*dummy, np.random.default_rng(0), np.zeros((1, lk.Q_SIZE)), np.zeros((1, lk.Q_SIZE)),
                np.zeros((1, lk.EV_SIZE)))  # fmt: skip
    arr = p.sense.s.array
    assert not arr.queue  # the block reset it
    spec = np.array(
        [
            [x.min_range, x.max_range, x.beam_half_angle, x.rate_hz, x.latency, x.noise_std, x.quantization,
             x.dropout, x.spike, x.spike_min, x.spike_max]
            for x in arr.sensors
        ]
    )  # fmt: skip
    g = arr.geometry
    ageo = np.array([g.a, g.l0, g.b, g.psi, g.sensor1_x])
    blk = np.array(arr.blackouts, dtype=np.float64).reshape(-1, 2)
    S[lk.NEXT_T : lk.NEXT_T + 3] = arr.next_time
    S[lk.ARR_K] = -1.0
    pending = sum(math.ceil(x.latency * x.rate_hz) + 2 for x in arr.sensors)
    # Room for a chunk of rows (the kernel returns every CHUNK_ROWS samples at the latest).
    queue = np.zeros((pending, lk.Q_SIZE))
    rbuf = np.zeros((pending + 3 * CHUNK_ROWS + 64, lk.Q_SIZE))
    ev = np.zeros((CHUNK_ROWS + 64, lk.EV_SIZE))
    vertices = np.ascontiguousarray(arr.surface.vertices, dtype=np.float64)
    return vertices, spec, ageo, blk, arr.rng, queue, rbuf, ev


def _reading(row: list[float]) -> Reading:
    """Return the reading of a row of the kernel's."""
    i = int(row[lk.Q_SENSOR])
    face, axis = (row[lk.Q_FX], row[lk.Q_FY]), (row[lk.Q_AX], row[lk.Q_AY])
    status = row[lk.Q_STATUS]
    value = row[lk.Q_RANGE] if status == 0.0 else None
    return Reading(i, row[lk.Q_TAKEN], face, axis, value, STATUS_NAMES[int(status)])  # type: ignore[arg-type]


def _readings_log(S: Array, rbuf: Array, ev: Array) -> Array:
    """Return the log's rows (SensingBlock's READING_COLUMNS) of the readings the kernel
    delivered since its last return, in the order of its updates."""
    evs = ev[: int(S[lk.NEV])]
    counts = evs[:, 3].astype(np.int64)
    total = int(counts.sum())
    if total == 0:
        return np.zeros((0, 9))
    before = np.repeat(np.cumsum(counts) - counts, counts)
    rows = rbuf[np.repeat(evs[:, 2].astype(np.int64), counts) + np.arange(total) - before]
    status = rows[:, lk.Q_STATUS]
    value = np.where(status == 0.0, rows[:, lk.Q_RANGE], math.inf)
    return np.column_stack(
        [rows[:, lk.Q_TAKEN], np.repeat(evs[:, 1], counts), rows[:, lk.Q_SENSOR : lk.Q_AY + 1], value, status]
    )


def _replay(p: _Pass, S: Array, rbuf: Array, ev: Array) -> None:
    """Run the estimator's updates the kernel recorded on the readings it delivered, in order
    (SensingBlock.step's update), where the estimator is not the kernel's."""
    sense = p.sense
    assert sense is not None
    estimator = sense.s.estimator
    rows = rbuf[: int(S[lk.NREAD])].tolist()
    for _, t, first, count in ev[: int(S[lk.NEV])].tolist():
        estimator.update([_reading(row) for row in rows[int(first) : int(first + count)]], t)


def _estimator_arrays(p: _Pass, K: Array) -> tuple[Any, ...]:
    """Return the kernel's estimator (sensing._estimator_kernel) as the block left it (reset),
    and set K_EST where it can run there: a WallEstimator with its compiled refit."""
    sense = p.sense
    est = sense.s.estimator if sense is not None else None
    run_here = est is not None and type(est) is WallEstimator and est.compiled and est.model is None
    K[lk.K_EST] = float(run_here)
    cap = 8
    X = np.zeros(ek.X_SIZE)
    cfg_v = np.zeros(ek.CFG_SIZE)
    settings = np.zeros(7)
    if run_here:
        assert est is not None and sense is not None
        c = est.config
        arr = sense.s.array
        cap = c.max_points + sum(math.ceil(x.latency * x.rate_hz) + 2 for x in arr.sensors) + 8
        cfg_v[:] = (
            c.noise_std, c.window_time, c.max_points, c.min_points, c.refit_every, c.stale_after,
            c.gamma_growth, c.distance_growth, c.bandwidth, c.iterations, c.max_sigma_gamma,
            c.max_extrapolation, _top_order(c), est.half_angle, COLD_START_EXTRA, RESTART_AFTER,
        )  # fmt: skip
        settings[:] = _kernel_settings(c, None)[3]
        X[ek.X_INORDER] = 1.0
        X[ek.X_ACCEPT], X[ek.X_NOW] = est.last_accept, est.now
        X[ek.X_HINT] = math.nan if est.gamma_hint is None else est.gamma_hint
        X[ek.X_TRIM] = est._last_trim
    buffers = (np.zeros((cap, 2)), np.zeros((cap, 2)), np.zeros(cap), np.zeros(cap), np.zeros((cap, 2)))
    flagged = np.zeros(cap, dtype=np.bool_)
    models = (np.zeros(ek.M_SIZE), np.zeros(4), np.zeros((4, 4)), np.zeros(ek.M_SIZE), np.zeros(4),
              np.zeros((4, 4)))  # fmt: skip
    return (X, cfg_v, settings, *buffers, flagged, *models, np.zeros(5), np.zeros(ek.A_SIZE))


def _query(p: _Pass, S: Array, ts: Array, E: Array, plan: Array) -> None:
    """Answer the kernel's query at its sample: the estimate where the drawing's normal through
    the planned point, corrected so far, meets the wall (SensingBlock.step's query)."""
    sense = p.sense
    assert sense is not None
    k = int(S[lk.NOW])
    j = int(S[lk.J])
    px, py, nx, ny = plan[j, 0], plan[j, 1], plan[j, 2], plan[j, 3]
    off = float(ts[0, lk.V_OUT])
    qx, qy = px - off * nx, py - off * ny
    est = sense.s.estimator.estimate((qx + 0.1 * nx, qy + 0.1 * ny), (-nx, -ny))
    ok = est.valid and not est.stale
    E[lk.E_OK], E[lk.E_STALE] = float(est.valid), float(est.stale)
    E[lk.E_X], E[lk.E_Y] = (est.point[0], est.point[1]) if ok else (0.0, 0.0)
    E[lk.E_GAMMA] = est.gamma if ok else 0.0
    E[lk.E_SG], E[lk.E_SD] = est.sigma_gamma, est.sigma_distance
    E[lk.E_K] = k


def _array_back(p: _Pass, S: Array, queue: Array) -> None:
    """Leave the array as the kernel's run ended: its clocks, its queue, the wall's last shift."""
    arr = p.sense.s.array  # type: ignore[union-attr]
    arr.next_time = [float(x) for x in S[lk.NEXT_T : lk.NEXT_T + 3]]
    arr.queue.clear()
    for row in queue[: int(S[lk.NQUEUE])].tolist():
        arr.queue.append((row[lk.Q_DELIV], _reading(row)))
    if p.deputy is not None:
        angle = p.deputy.angle + p.deputy.runout_phase
        arr.wall_shift_y = p.deputy.runout * math.cos(angle)


def _reason(p: _Pass, S: Array, A: Array) -> AbortReason | None:
    """Return the abort the kernel recorded (its code in S, its values in A), in the words of the
    interpreter's blocks."""
    code = int(S[lk.REASON])
    if code == 0:
        return None
    t, cx, cy, s = (float(x) for x in A[1:5])
    if code == lk.NO_CONTACT:
        assert p.approach is not None
        overrun = p.approach.overrun
        return AbortReason(
            "no_contact", f"no contact {overrun * 1e3:.3g} mm past where the wall was expected", t, cx, cy, s
        )
    if code == lk.UNREACHABLE:
        x, y, g, ref2, ref3 = (float(v) for v in A[5:10])
        try:
            inverse_kinematics_s(p.robot, x, y, g, ref2, ref3)
        except UnreachableError as exc:
            return AbortReason("workspace", f"the target left the workspace ({exc})", t, cx, cy, s)
        raise AssertionError("the compiled inverse kinematics refused a target the reference reaches")
    assert p.supervisor is not None
    rise, q1, q2, q3, fn, pen, angle, phase_t, lost = (float(v) for v in A[5:14])
    message = p.supervisor._message(code, rise, (q1, q2, q3), fn, pen, angle, cx, cy, phase_t, lost)
    reason = AbortReason(CODES.get(code, "joint_limit"), message, t, cx, cy, s)
    p.supervisor.reason = reason
    return reason
