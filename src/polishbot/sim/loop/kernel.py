"""The closed loop's samples, one kernel: the blocks wired at the control period.

Every 1 kHz sample k, at t_k = k·dt, from the state measured at t_k:

0. **deputy** (:mod:`~polishbot.sim.loop.blocks.deputy`; the spiral) — its rate and the runout's
   shift of the wall are the plant's inputs for the period; it advances under its motor and the
   load the contact's friction put on the shell at t_k;
1. **sensing** (:mod:`~polishbot.sim.loop.blocks.sensing`) — the rangefinders' readings that fall
   due (:func:`polishbot.sensing.array.array_step`), the estimator's update and, every
   ``estimate_every`` samples, its query (:mod:`polishbot.sensing.estimator`), offered to the
   tracks of the wall's difference from the drawing: the corrected wall point and tool angle;
2. **phase** (:mod:`~polishbot.sim.loop.phases`) — approach, landing, polish or retract, and the
   tool centre's target in it;
3. **force** (:mod:`~polishbot.sim.loop.blocks.force`) — the bite from the measured force (the
   force sensor's reading, :mod:`~polishbot.sim.loop.blocks.force_sensor`; without one, the
   contact's normal force) through the force controller, bumpless from the approach;
4. **joints** (:mod:`~polishbot.sim.loop.blocks.joints`) — inverse kinematics of the target, then
   the inner loops and the actuators' saturation;
5. **supervisor** (:mod:`~polishbot.sim.loop.blocks.supervisor`) — the limits; a violation starts
   the retract and ends the job as aborted;
6. **log** — the row of sample k (:data:`~polishbot.sim.loop.log.LOG`);
7. **plant** (:mod:`polishbot.sim.plant.arm`) — the arm, the contact and the wall mode advance one
   period by RK4 to t_k+1.

:func:`run` advances from the sample its state holds until the log's chunk is full (``CHUNK``),
the pass ends (``DONE``) or the plant's state turns non-finite (``FAULT``), and can be called
again to go on. The force controller, the contact law and the limits are first-class functions
(:mod:`polishbot.plugins`). :func:`polishbot.sim.loop.run.run_closed_loop` builds the arguments
and runs it, compiled or in the interpreter: the same function.
"""

from __future__ import annotations

import math
from typing import Any, NamedTuple

import numpy as np

from polishbot._jitmath import remainder
from polishbot.kernels import kernel
from polishbot.layout import Field, layout, spec
from polishbot.robot.kinematics import ik_core
from polishbot.sensing.array import ARRAY, array_step
from polishbot.sensing.estimator import ANSWER
from polishbot.sim.loop.blocks.deputy import PARAMS as DEP_P
from polishbot.sim.loop.blocks.deputy import STATE as DEP_S
from polishbot.sim.loop.blocks.deputy import deputy_step, wall_shift
from polishbot.sim.loop.blocks.encoders import STATE as ENC
from polishbot.sim.loop.blocks.encoders import read_encoders
from polishbot.sim.loop.blocks.force import FORCE, force_start, force_step
from polishbot.sim.loop.blocks.force_sensor import sense_force
from polishbot.sim.loop.blocks.joints import joint_law
from polishbot.sim.loop.blocks.sensing import ANGLE, OFFSET, mount_angle, offer, touch
from polishbot.sim.loop.blocks.supervisor import INPUTS, supervise
from polishbot.sim.loop.blocks.tracker import STATE as TRACK
from polishbot.sim.loop.blocks.tracker import track_step
from polishbot.sim.loop.log import DEPUTY_LOG as DL
from polishbot.sim.loop.log import LOG, QUERY, WRENCH
from polishbot.sim.loop.phases import APPROACH, LANDING, POLISH, RETRACT, retract_start, touch_measurement
from polishbot.sim.plant.arm import ARM, OBS, Y, advance, observe
from polishbot.sim.plant.arm import INPUTS as PLANT_INPUTS
from polishbot.sim.plant.wall import N_WALL

#: The slots of the deputy body's part of a log row.
DEPUTY_SIZE = spec(DL).size

__all__ = [
    "ABORT", "CHUNK", "CONFIG", "DONE", "FAULT", "LOOP", "PLAN", "Control", "Encoders", "Estimator",
    "ForceSensor", "Joints", "Logs", "Plan", "Plant", "Sensors", "Supervision", "Tracks", "run",
]  # fmt: skip

#: What :func:`run` returns.
DONE, CHUNK, FAULT = range(3)
#: Why the loop stopped early (:data:`ABORT`'s ``source``).
NO_ABORT, SUPERVISOR, OVERRUN, UNREACHABLE = range(4)

CONFIG = layout(
    "loop settings",
    Field("dt", "s", "the control period"),
    Field("r", "m", "the tool's radius"),
    Field("l1", "m", "the big arm's length"),
    Field("fd", "N", "the desired force F_d"),
    Field("force_gain", "m", "the bite per unit of the force controller's output"),
    Field("substeps", "", "RK4 steps per control period", "i8"),
    Field("n_traj", "", "the plan's samples", "i8"),
    Field("k_max", "", "a bound on the samples (a loop without end is a fault)", "i8"),
    Field("v_max", "m/s", "the approach's top speed"),
    Field("v_touch", "m/s", "its speed at the touch"),
    Field("approach_gain", "1/s", "its speed per metre of gap"),
    Field("approach_accel", "m/s²", "its largest change of speed"),
    Field("f_touch", "N", "the force that ends it"),
    Field("f_contact", "N", "a force reading above this is contact (0: any positive reading)"),
    Field("ramp", "s", "the landing's set point ramp"),
    Field("max_landing", "s", "the longest landing"),
    Field("overrun", "m", "how far past the expected wall the approach looks"),
    Field("has_retract", "", "a retract ends the pass", "bool"),
    Field("retract_accel", "m/s²", "the feed's deceleration in an abort's retract"),
    Field("n_retract", "", "the retract's samples", "i8"),
    Field("has_sense", "", "the sensors are in the loop", "bool"),
    Field("correct", "", "the sensed offset moves the planned point", "bool"),
    Field("every", "", "control samples between the estimator's queries", "i8"),
    Field("look", "", "plan samples the mount aims ahead", "i8"),
    Field("mount_a", "m", "the mount's swing centre above the big arm"),
    Field("mount_l0", "m", "the mount's swing centre ahead of the forearm joint"),
    Field("sigma_offset", "m", "the contact's measurement's σ of the wall's offset"),
    Field("sigma_angle", "rad", "the contact's measurement's σ of the wall's angle"),
    Field("has_supervisor", "", "the supervisor watches", "bool"),
    Field("joint_mode", "", "the joint loops (JOINT_CONTROL's index)", "i8"),
    Field("has_profile", "", "F_d follows a profile per plan sample", "bool"),
    Field("has_deputy", "", "the deputy body turns the shell", "bool"),
    Field(
        "deputy",
        ", ".join(f.unit for f in spec(DEP_P)),
        "its rotor and PD (DEPUTY_PARAMS)",
        length=spec(DEP_P).size,
    ),
    Field("runout", "m", "the shell's eccentricity on the deputy body"),
    Field("runout_phase", "rad", "its phase"),
    Field("resync", "", "observations between the nearest point's searches afresh", "i8"),
    Field("mode_slot", "", "the controller's state's slot of its mode", "i8"),
    Field("has_force_sensor", "", "the controller reads a force sensor (else F_n itself)", "bool"),
    Field("has_encoders", "", "the controller reads the joints' encoders (else the state itself)", "bool"),
    Field("n_modes", "", "the controller's modes (the phases' codes follow)", "i8"),
)
LOOP = layout(
    "loop state",
    Field("now", "", "the next sample k", "i8"),
    Field("phase", "", "the phase's code", "i8"),
    Field("phase_t", "s", "how long the phase has run"),
    Field("j", "", "the plan's sample in use", "i8"),
    Field("a_centre", "m", "the approach's reference of the tool centre (x, y)", length=2),
    Field("a_speed", "m/s", "the approach's speed"),
    Field("settled", "", "landing samples within 5 % of F_d in a row", "i8"),
    Field("touched", "", "the polishing has touched", "bool"),
    Field("touched_at", "", "the sample of the last contact measurement", "i8"),
    Field("retract_from", "m, m/s, m, m, rad", "the retract's start (retract_start)", length=5),
    Field("r_k", "", "samples into the retract", "i8"),
    Field("abort", "", "why the loop stops early (0: it does not)", "i8"),
    Field("g_tool", "rad", "the tool angle commanded"),
    Field("q_last", "m, rad, rad", "the last joint reference", length=3),
    Field("ref23", "rad", "the inverse kinematics' branch: θ2, θ3 last", length=2),
    Field("integ", "m·s, rad·s, rad·s", "the joint PIDs' integrals", length=3),
    Field("saturated", "", "the motors saturated at the last sample", "bool"),
    Field(
        "deputy",
        ", ".join(f.unit for f in spec(DEP_S)),
        "the deputy body's state (DEPUTY_STATE)",
        length=spec(DEP_S).size,
    ),
    Field("observed", "", "the plant's observations so far", "i8"),
    Field("n_rows", "", "rows in the log's chunk", "i8"),
    Field("n_queries", "", "rows in the queries' chunk", "i8"),
)
ABORT = layout(
    "loop abort",
    Field("t", "s", "when"),
    Field("centre", "m", "the tool centre then (x, y)", length=2),
    Field("s", "m", "the plan's arc length then"),
    Field("target", "m, m, rad", "the inverse kinematics' target that was out of reach (x, y, γ)", length=3),
    Field("ref23", "rad", "its branch (θ2, θ3)", length=2),
)
#: A row of the plan: the drawing's point and normal, γ, s, the rates and accelerations fed
#: forward, the feed.
PLAN = layout(
    "loop plan row",
    Field("x", "m", "the planned point, x"),
    Field("y", "m", "the planned point, y"),
    Field("nx", "", "the drawing's normal there, x"),
    Field("ny", "", "the drawing's normal there, y"),
    Field("gamma", "rad", "the drawing's tangent angle"),
    Field("s", "m", "the arc length"),
    Field("qd", "m/s, rad/s, rad/s", "the joint rates fed forward", length=3),
    Field("qdd", "m/s², rad/s², rad/s²", "the joint accelerations fed forward", length=3),
    Field("v", "m/s", "the feed"),
)


class Plan(NamedTuple):
    """The plan (:data:`PLAN` rows), F_d per plan sample, the deputy's reference (φ, φ̇, φ̈) per
    plan sample, the retract's distance per sample."""

    table: np.ndarray
    profile: np.ndarray
    deputy: np.ndarray
    retract: np.ndarray


class Plant(NamedTuple):
    """The plant's arrays (:mod:`polishbot.sim.plant.arm`): parameters, inputs, the contact
    law's parameters, the wall, the walk's hint, the state y, the RK4 scratch, the observation."""

    params: np.ndarray
    inputs: np.ndarray
    law_params: np.ndarray
    vertices: np.ndarray
    tangents: np.ndarray
    hint: np.ndarray
    y: np.ndarray
    work: np.ndarray
    scratch: np.ndarray
    obs: np.ndarray


class Joints(NamedTuple):
    """The dynamics constants, the joint loops' gains, the inverse kinematics' geometry."""

    consts: np.ndarray
    gains: np.ndarray
    geo: np.ndarray


class Control(NamedTuple):
    """The force controller's parameters and state, and the force block's state (:data:`FORCE`)."""

    params: np.ndarray
    state: np.ndarray
    force: np.ndarray


class Encoders(NamedTuple):
    """The joints' encoders' settings and state (:mod:`~polishbot.sim.loop.blocks.encoders`)."""

    params: np.ndarray
    state: np.ndarray


class ForceSensor(NamedTuple):
    """The force sensor's settings, state, samples in flight and noise's generator
    (:mod:`~polishbot.sim.loop.blocks.force_sensor`)."""

    params: np.ndarray
    state: np.ndarray
    ring: np.ndarray
    rng: np.random.Generator


class Tracks(NamedTuple):
    """The two tracks' parameters, state and held estimates (rows: OFFSET, ANGLE)."""

    params: np.ndarray
    state: np.ndarray
    held: np.ndarray


class Sensors(NamedTuple):
    """The rangefinders (:mod:`polishbot.sensing.array`): the wall they see, the sensors, their
    geometry, the blackouts, the noise's generator, the state, the queue, the log of readings,
    the sensors' faces and axes."""

    vertices: np.ndarray
    spec: np.ndarray
    geo: np.ndarray
    blackouts: np.ndarray
    rng: np.random.Generator
    state: np.ndarray
    queue: np.ndarray
    log: np.ndarray
    faces: np.ndarray
    axes: np.ndarray


class Estimator(NamedTuple):
    """The wall estimator's arrays (:mod:`polishbot.sensing.estimator`)."""

    state: np.ndarray
    cfg: np.ndarray
    faces: np.ndarray
    axes: np.ndarray
    ranges: np.ndarray
    times: np.ndarray
    points: np.ndarray
    flagged: np.ndarray
    model: np.ndarray
    cand: np.ndarray
    last: np.ndarray
    out: np.ndarray


class Supervision(NamedTuple):
    """The supervisor's inputs, state, the limits' parameters and state, and the trip's record."""

    x: np.ndarray
    state: np.ndarray
    lp: np.ndarray
    ls: np.ndarray
    x_at: np.ndarray
    s_at: np.ndarray


class Logs(NamedTuple):
    """The chunk of log rows (:data:`LOG`), of queries (:data:`QUERY`), and the abort's record."""

    rows: np.ndarray
    queries: np.ndarray
    abort: np.ndarray


@kernel
def run(
    K: np.ndarray, S: np.ndarray, plan: Plan, plant: Plant, joints: Joints, ctrl: Control,
    fts: ForceSensor, enc: Encoders, tracks: Tracks, sensors: Sensors, est: Estimator, sup: Supervision,
    logs: Logs, update: Any, reset: Any, law: Any, depth: Any, checks: Any, est_update: Any, est_query: Any,
) -> int:  # fmt: skip
    """Advance the loop (settings ``K``, :data:`CONFIG`; state ``S``, :data:`LOOP`) from sample
    ``S[LOOP.now]`` until it must return (see the module); return the code. The force
    controller's ``update`` and ``reset``, the contact law's ``law`` and ``depth``, the limits'
    ``checks`` and the estimator's ``est_update`` and ``est_query`` are first-class functions."""
    dt, r = K[CONFIG.dt], K[CONFIG.r]
    n_traj = int(K[CONFIG.n_traj])
    substeps = int(K[CONFIG.substeps])
    every = int(K[CONFIG.every])
    has_sense = K[CONFIG.has_sense] != 0.0
    has_dep = K[CONFIG.has_deputy] != 0.0
    has_ft = K[CONFIG.has_force_sensor] != 0.0
    has_enc = K[CONFIG.has_encoders] != 0.0
    l2, l3 = plant.params[ARM.l2], plant.params[ARM.l3]
    correct = K[CONFIG.correct] != 0.0
    P = PLAN
    tab = plan.table
    y = plant.y
    u = np.zeros(3)
    rows, queries, A = logs.rows, logs.queries, logs.abort
    n_rows = rows.shape[0]
    while True:
        k = int(S[LOOP.now])
        if k >= int(K[CONFIG.k_max]):
            return DONE
        if has_sense and sensors.state[ARRAY.logged] + sensors.queue.shape[0] + 3 > sensors.log.shape[0]:
            return CHUNK  # the readings' log is full: let the caller keep it, then go on
        t = k * dt
        j = int(S[LOOP.j])
        phase = int(S[LOOP.phase])
        # 0. The deputy body: its rate and the runout's shift are the plant's inputs.
        shift0 = shift1 = 0.0
        D = LOOP.deputy
        if has_dep:
            shift0, shift1 = wall_shift(
                K[CONFIG.runout], K[CONFIG.runout_phase], S[D + DEP_S.angle], S[D + DEP_S.rate]
            )
        # 1. Sensing: the readings due, the estimator's update and query.
        mount = 0.0
        if has_sense:
            ai = min(j + int(K[CONFIG.look]), n_traj - 1)
            jx = y[0] + K[CONFIG.l1]
            mount = mount_angle(tab[ai, P.x], tab[ai, P.y], jx, K[CONFIG.mount_a], K[CONFIG.mount_l0])
            first = int(sensors.state[ARRAY.logged])
            count = array_step(
                t, jx, 0.0, mount, shift0, sensors.state, sensors.spec, sensors.geo, sensors.blackouts,
                sensors.vertices, sensors.rng, sensors.queue, sensors.log, sensors.faces, sensors.axes,
            )  # fmt: skip
            if count > 0 or k % every == 0:
                est_update(
                    est.state, est.cfg, est.faces, est.axes, est.ranges, est.times, est.points, est.flagged,
                    sensors.log, first, count, t,
                )  # fmt: skip
            if k % every == 0:
                # The query from the point corrected so far, along the drawing's normal.
                off_q = tracks.state[OFFSET, TRACK.output]
                qnx, qny = tab[j, P.nx], tab[j, P.ny]
                qx, qy = tab[j, P.x] - off_q * qnx, tab[j, P.y] - off_q * qny
                est_query(
                    est.state, est.cfg, est.faces, est.axes, est.ranges, est.points, est.flagged, est.model,
                    est.cand, est.last, qx + 0.1 * qnx, qy + 0.1 * qny, -qnx, -qny, est.out,
                )  # fmt: skip
        if has_dep:
            plant.inputs[PLANT_INPUTS.shell_rate] = S[D + DEP_S.rate]
            plant.inputs[PLANT_INPUTS.shift], plant.inputs[PLANT_INPUTS.shift_rate] = shift0, shift1
        S[LOOP.observed] += 1.0
        exact = int(S[LOOP.observed]) % int(K[CONFIG.resync]) == 0
        obs = plant.obs
        observe(
            y, plant.params, plant.inputs, plant.law_params, law, plant.vertices, plant.tangents, plant.hint,
            exact, obs,
        )  # fmt: skip
        fn, penetration, slip_in = obs[OBS.fn], obs[OBS.delta], obs[OBS.slip]
        nxc, nyc, cx, cy = obs[OBS.nx], obs[OBS.ny], obs[OBS.px], obs[OBS.py]
        load = obs[OBS.shell_torque]
        # The joints as the controller knows them: the encoders' (the state itself without).
        jq1, jq2, jq3, jw1, jw2, jw3 = y[0], y[1], y[2], y[3], y[4], y[5]
        if has_enc:
            read_encoders(enc.params, enc.state, y[0], y[1], y[2], dt)
            es = enc.state
            jq1, jq2, jq3 = es[ENC.q], es[ENC.q + 1], es[ENC.q + 2]
            jw1, jw2, jw3 = es[ENC.qd], es[ENC.qd + 1], es[ENC.qd + 2]
        # The force the controller sees: the sensor's reading (the contact's F_n without one).
        fm = fn
        if has_ft:
            vxt = y[3] - l2 * math.sin(y[1]) * y[4] - l3 * math.sin(y[2]) * y[5]
            vyt = l2 * math.cos(y[1]) * y[4] + l3 * math.cos(y[2]) * y[5]
            fm = sense_force(
                fts.params, fts.state, fts.ring, fts.rng, t, obs[OBS.fx], obs[OBS.fy], y[2], jq3, vxt, vyt
            )
        d_phi = d_ref = d_rate = 0.0
        if has_dep:
            G = CONFIG.deputy
            d_rate = S[D + DEP_S.rate]
            d_phi, d_ref = S[D + DEP_S.angle], plan.deputy[j, 0]
            tau_s, sat, phi, phid = deputy_step(
                K[G + DEP_P.inertia], K[G + DEP_P.friction], K[G + DEP_P.torque_max], K[G + DEP_P.kp],
                K[G + DEP_P.kd], S[D + DEP_S.angle], S[D + DEP_S.rate], plan.deputy[j, 0], plan.deputy[j, 1],
                plan.deputy[j, 2], load, dt,
            )  # fmt: skip
            S[D + DEP_S.torque], S[D + DEP_S.saturated] = tau_s, 1.0 if sat else 0.0
            S[D + DEP_S.angle], S[D + DEP_S.rate] = phi, phid
        px, py, nx, ny = tab[j, P.x], tab[j, P.y], tab[j, P.nx], tab[j, P.ny]
        gamma, s = tab[j, P.gamma], tab[j, P.s]
        # The query's answer offered to the tracks, then their outputs.
        corr_g = off = 0.0
        have = False
        ts, tp, held = tracks.state, tracks.params, tracks.held
        if has_sense:
            if k % every == 0:
                o = est.out
                ok = o[ANSWER.valid] != 0.0 and o[ANSWER.stale] == 0.0
                taken = False
                in_contact = k - S[LOOP.touched_at] <= every
                if ok and not in_contact:
                    taken = offer(
                        tp, ts, held, correct, s, px, py, nx, ny, gamma, o[ANSWER.x], o[ANSWER.y],
                        o[ANSWER.gamma], o[ANSWER.sigma_gamma], o[ANSWER.sigma_distance],
                    )  # fmt: skip
                nq = int(S[LOOP.n_queries])
                row_q = queries[nq]
                row_q[QUERY.k], row_q[QUERY.valid], row_q[QUERY.stale] = (
                    k,
                    1.0 if ok else 0.0,
                    o[ANSWER.stale],
                )
                row_q[QUERY.point] = o[ANSWER.x] if ok else 0.0
                row_q[QUERY.point + 1] = o[ANSWER.y] if ok else 0.0
                row_q[QUERY.gamma] = o[ANSWER.gamma] if ok else 0.0
                row_q[QUERY.taken] = 1.0 if taken else 0.0
                S[LOOP.n_queries] = nq + 1
            corr_g = track_step(tp[ANGLE], ts[ANGLE], s)
            off = track_step(tp[OFFSET], ts[OFFSET], s) if correct else 0.0
            have = ts[OFFSET, TRACK.have] != 0.0 or ts[ANGLE, TRACK.have] != 0.0
        # 2. The phase: the tool centre's target, and the force block in contact.
        pcx, pcy = px - off * nx, py - off * ny
        bite = 0.0
        qd1 = qd2 = qd3 = qdd1 = qdd2 = qdd3 = 0.0
        cx_ref = cy_ref = 0.0
        g_tool = S[LOOP.g_tool]
        C = LOOP.a_centre
        if phase == APPROACH:
            g_tool = gamma
            gap_drawn = (S[C] - px) * nx + (S[C + 1] - py) * ny - r
            gap_sensed = gap_drawn + off
            gap = min(gap_drawn, gap_sensed)
            goal = min(max(K[CONFIG.approach_gain] * gap, K[CONFIG.v_touch]), K[CONFIG.v_max])
            dv = K[CONFIG.approach_accel] * dt
            S[LOOP.a_speed] += min(max(goal - S[LOOP.a_speed], -dv), dv)
            S[C] -= S[LOOP.a_speed] * dt * nx
            S[C + 1] -= S[LOOP.a_speed] * dt * ny
            cx_ref, cy_ref = S[C], S[C + 1]
            bite = -gap_sensed
            if fm >= K[CONFIG.f_touch]:
                phase, S[LOOP.phase_t], S[LOOP.touched] = LANDING, 0.0, 1.0
                bite_now = -gap_drawn
                if has_sense:
                    # The touch is where the wall is: the tracks start from it, and the bite is the
                    # tool's against it.
                    comp = depth(plant.law_params, fm)
                    wo, wa = touch_measurement(comp, r, cx, cy, nxc, nyc, px, py, nx, ny, gamma)
                    S[LOOP.touched_at] = k
                    touch(
                        tp, ts, held, correct, s, wo, wa, K[CONFIG.sigma_offset], K[CONFIG.sigma_angle], True
                    )
                    corr_g, off = ts[ANGLE, TRACK.output], ts[OFFSET, TRACK.output]
                    pcx, pcy = px - off * nx, py - off * ny
                    bite_now = -((S[C] - pcx) * nx + (S[C + 1] - pcy) * ny - r)
                force_start(ctrl.force, ctrl.params, ctrl.state, reset, bite_now, fm, K[CONFIG.ramp])
            elif max(gap_drawn, gap_sensed) < -K[CONFIG.overrun] and S[LOOP.abort] == 0.0:
                S[LOOP.abort] = OVERRUN
                A[ABORT.t], A[ABORT.centre], A[ABORT.centre + 1], A[ABORT.s] = t, cx, cy, s
        if phase == LANDING or phase == POLISH:  # noqa: SIM109  (numba: two compares, no tuple)
            if has_sense and fm > K[CONFIG.f_contact] and k % every == 0:
                # The contact measures the wall where the tool is.
                comp = depth(plant.law_params, fm)
                wo, wa = touch_measurement(comp, r, cx, cy, nxc, nyc, px, py, nx, ny, gamma)
                S[LOOP.touched_at] = k
                touch(tp, ts, held, correct, s, wo, wa, K[CONFIG.sigma_offset], K[CONFIG.sigma_angle], False)
            g_tool = gamma + corr_g
            bite = force_step(
                # (the gain as the supervisor leaves it: lowered while the chatter observer backs off)
                ctrl.force, ctrl.params, ctrl.state, update, K[CONFIG.force_gain] * sup.x[INPUTS.gain_scale],
                dt, fm, plan.profile,
                K[CONFIG.has_profile] != 0.0, j,
            )  # fmt: skip
            # The tool's centre stands off the corrected wall point along the wall's normal as
            # tracked (the drawing's where the sensors have nothing to say).
            ntx, nty = math.sin(g_tool), -math.cos(g_tool)
            cx_ref, cy_ref = pcx + (r - bite) * ntx, pcy + (r - bite) * nty
            if phase == POLISH:
                qd1, qd2, qd3 = tab[j, P.qd], tab[j, P.qd + 1], tab[j, P.qd + 2]
                qdd1, qdd2, qdd3 = tab[j, P.qdd], tab[j, P.qdd + 1], tab[j, P.qdd + 2]
            else:
                fd = K[CONFIG.fd]
                ok = abs(fm - fd) < 0.05 * fd and S[LOOP.phase_t] >= K[CONFIG.ramp]
                S[LOOP.settled] = S[LOOP.settled] + 1.0 if ok else 0.0
                if S[LOOP.settled] * dt >= 0.02 or S[LOOP.phase_t] >= K[CONFIG.max_landing]:
                    phase, S[LOOP.phase_t] = POLISH, -dt  # the feed starts at the next sample
        if phase == RETRACT:
            R = LOOP.retract_from
            s0, v0, d0, g_off, g_corr = S[R], S[R + 1], S[R + 2], S[R + 3], S[R + 4]
            r_k = int(S[LOOP.r_k])
            tau_r = r_k * dt
            racc = K[CONFIG.retract_accel]
            t_stop = v0 / racc
            s_t = s0 + (v0 * tau_r - 0.5 * racc * tau_r * tau_r if tau_r < t_stop else 0.5 * v0 * t_stop)
            jr = j
            if v0 > 0.0:  # bisect_right on the plan's arc length
                lo, hi = 0, n_traj
                while lo < hi:
                    mid = (lo + hi) // 2
                    if s_t < tab[mid, P.s]:
                        hi = mid
                    else:
                        lo = mid + 1
                jr = min(lo - 1, n_traj - 1)
                if jr < 0:
                    jr += n_traj
            px, py, nx, ny = tab[jr, P.x], tab[jr, P.y], tab[jr, P.nx], tab[jr, P.ny]
            g_tool = tab[jr, P.gamma] + g_corr
            ntx, nty = math.sin(g_tool), -math.cos(g_tool)
            d = d0 + plan.retract[min(r_k, plan.retract.shape[0] - 1)]
            cx_ref, cy_ref = px - g_off * nx + d * ntx, py - g_off * ny + d * nty
            S[LOOP.r_k] = r_k + 1
        # 4. The joint block: the inverse kinematics, then the inner loops.
        ntx, nty = math.sin(g_tool), -math.cos(g_tool)
        Q, B = LOOP.q_last, LOOP.ref23
        ok_ik, q1r, q2r, q3r = ik_core(
            joints.geo, cx_ref - r * ntx, cy_ref - r * nty, g_tool, S[B], S[B + 1], 0.5 * math.pi
        )  # fmt: skip
        if ok_ik:
            S[B], S[B + 1] = q2r, q3r
        else:
            q1r, q2r, q3r = S[Q], S[Q + 1], S[Q + 2]
            if phase != RETRACT and S[LOOP.abort] == 0.0:
                S[LOOP.abort] = UNREACHABLE
                A[ABORT.t], A[ABORT.centre], A[ABORT.centre + 1], A[ABORT.s] = t, cx, cy, s
                A[ABORT.target], A[ABORT.target + 1], A[ABORT.target + 2] = (
                    cx_ref - r * ntx,
                    cy_ref - r * nty,
                    g_tool,
                )
                A[ABORT.ref23], A[ABORT.ref23 + 1] = S[B], S[B + 1]
        S[Q], S[Q + 1], S[Q + 2] = q1r, q2r, q3r
        In = LOOP.integ
        s1, s2, s3, _, _, _, i1, i2, i3, sat = joint_law(
            int(K[CONFIG.joint_mode]), joints.consts, joints.gains, S[In], S[In + 1], S[In + 2],
            S[LOOP.saturated] != 0.0, jq1, jq2, jq3, jw1, jw2, jw3, q1r, q2r, q3r, qd1, qd2, qd3,
            qdd1, qdd2, qdd3,
        )  # fmt: skip
        S[In], S[In + 1], S[In + 2], S[LOOP.saturated] = i1, i2, i3, 1.0 if sat else 0.0
        # 5. The supervisor.
        if K[CONFIG.has_supervisor] != 0.0:
            x = sup.x
            gamma_c = math.atan2(nxc, -nyc)  # the contact normal's wall angle (n̂ = (sin γ, −cos γ))
            x[INPUTS.t], x[INPUTS.phase] = t, 0.0 if phase == APPROACH else (2.0 if phase <= POLISH else 3.0)
            x[INPUTS.q], x[INPUTS.q + 1], x[INPUTS.q + 2] = jq1, jq2, jq3
            x[INPUTS.qd], x[INPUTS.qd + 1], x[INPUTS.qd + 2] = jw1, jw2, jw3
            x[INPUTS.fn], x[INPUTS.penetration] = fm, penetration
            x[INPUTS.contact] = 1.0 if fm > K[CONFIG.f_contact] else 0.0
            x[INPUTS.angle_error] = remainder(y[2] - gamma_c - 0.5 * math.pi, 2.0 * math.pi)
            x[INPUTS.cx], x[INPUTS.cy], x[INPUTS.s] = cx, cy, s
            x[INPUTS.touched] = 1.0 if (S[LOOP.touched] != 0.0 and phase == POLISH) else 0.0
            x[INPUTS.phase_time] = S[LOOP.phase_t]
            if supervise(x, sup.state, sup.lp, sup.ls, sup.x_at, sup.s_at, checks) and S[LOOP.abort] == 0.0:
                S[LOOP.abort] = SUPERVISOR
        # 6. The log's row.
        n = int(S[LOOP.n_rows])
        row = rows[n]
        row[LOG.t], row[LOG.q], row[LOG.q + 1], row[LOG.q + 2] = t, y[0], y[1], y[2]
        row[LOG.q_ref], row[LOG.q_ref + 1], row[LOG.q_ref + 2] = q1r, q2r, q3r
        row[LOG.u], row[LOG.u + 1], row[LOG.u + 2] = s1, s2, s3
        wall = wall_rate = wall_c = 0.0
        for m in range(N_WALL):  # the wall moves by its oscillators' sum; its compliance is theirs
            wall += y[Y.w + m]
            wall_rate += y[Y.w_rate + m]
            wall_c += obs[OBS.compliance + m]
        row[LOG.normal_force], row[LOG.bite], row[LOG.wall_mode] = fn, bite, wall
        row[LOG.tool_centre], row[LOG.tool_centre + 1], row[LOG.gamma_cmd] = cx, cy, g_tool
        row[LOG.correction], row[LOG.saturated], row[LOG.sensed] = (
            off,
            S[LOOP.saturated],
            1.0 if have else 0.0,
        )
        row[LOG.phase], row[LOG.plan_index] = phase, j
        row[LOG.qd], row[LOG.qd + 1], row[LOG.qd + 2], row[LOG.wall_rate] = y[3], y[4], y[5], wall_rate
        row[LOG.wall_compliance] = wall_c
        row[LOG.wall_mode_hz] = obs[OBS.hz]
        row[LOG.gain_scale] = sup.x[INPUTS.gain_scale]
        W = LOG.contact_wrench
        row[W + WRENCH.fx], row[W + WRENCH.fy], row[W + WRENCH.moment] = (
            obs[OBS.fx],
            obs[OBS.fy],
            obs[OBS.moment],
        )
        row[LOG.slip], row[LOG.slip + 1] = slip_in, obs[OBS.slip_z]
        G = LOG.deputy
        if has_dep:
            row[G + DL.phi], row[G + DL.phi_ref], row[G + DL.rate] = d_phi, d_ref, d_rate
            row[G + DL.torque], row[G + DL.load] = S[D + DEP_S.torque], load
            row[G + DL.saturated], row[G + DL.shift] = S[D + DEP_S.saturated], shift0
        else:
            for i in range(DEPUTY_SIZE):
                row[G + i] = 0.0
        row[LOG.force_ref], row[LOG.mount_angle] = ctrl.force[FORCE.used], mount
        row[LOG.measured_force] = fm
        if phase == LANDING or phase == POLISH:  # noqa: SIM109  (numba: two compares, no tuple)
            row[LOG.mode] = ctrl.state[int(K[CONFIG.mode_slot])]
        else:
            row[LOG.mode] = K[CONFIG.n_modes] + (0.0 if phase == APPROACH else 1.0)
        S[LOOP.n_rows] = n + 1
        S[LOOP.g_tool] = g_tool
        # 7. The phases' ends.
        if S[LOOP.abort] != 0.0 and phase != RETRACT:
            if K[CONFIG.has_retract] == 0.0:
                S[LOOP.phase] = phase
                return DONE
            feed = tab[j, P.v] if phase == POLISH else 0.0
            _start_retract(S, cx, cy, s, feed, px, py, nx, ny, off, g_tool, gamma)
            phase = RETRACT
        S[LOOP.phase_t] += dt
        if phase == POLISH:
            if j + 1 >= n_traj:
                if K[CONFIG.has_retract] == 0.0:
                    S[LOOP.phase] = phase
                    return DONE
                _start_retract(S, cx, cy, s, 0.0, px, py, nx, ny, off, g_tool, gamma)
                phase = RETRACT
            else:
                S[LOOP.j] = j + 1
        elif phase == RETRACT and int(S[LOOP.r_k]) >= int(K[CONFIG.n_retract]):
            S[LOOP.phase] = phase
            return DONE
        S[LOOP.phase] = phase
        # 8. The plant: RK4 over the period.
        u[0], u[1], u[2] = s1, s2, s3
        advance(
            y, u, dt, substeps, plant.params, plant.inputs, plant.law_params, law, plant.vertices,
            plant.tangents, plant.hint, plant.work, plant.scratch,
        )  # fmt: skip
        S[LOOP.now] = k + 1
        total = 0.0
        for i in range(y.shape[0]):
            total += y[i]
        if not math.isfinite(total):
            return FAULT
        if n + 1 >= n_rows:
            return CHUNK


@kernel
def _start_retract(
    S: np.ndarray, cx: float, cy: float, s: float, feed: float, px: float, py: float, nx: float, ny: float,
    off: float, g_tool: float, gamma: float,
) -> None:  # fmt: skip
    """Start the retract from where the tool is (:func:`retract_start`)."""
    R = LOOP.retract_from
    rs0, rs1, rs2, rs3, rs4 = retract_start(cx, cy, s, feed, px, py, nx, ny, off, g_tool, gamma)
    S[R], S[R + 1], S[R + 2], S[R + 3], S[R + 4] = rs0, rs1, rs2, rs3, rs4
    S[LOOP.r_k], S[LOOP.phase_t] = 0.0, 0.0
