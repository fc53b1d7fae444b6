"""The closed loop's 1 kHz samples compiled with numba, resumable from arrays.

One call of :func:`run` advances the loop of :func:`polishbot.sim.closed_loop.run_closed_loop`
sample by sample: the deputy body, the plant's observation, the tracks of the sensed wall, the
phases, the force loop (PID, HSIC or ExtendedHSIC), the inverse kinematics and joint loops, the
supervisor, the row of the log and the plant's RK4 step, the rangefinders (their clocks, cone
ranges, noise and delivery) and the wall estimator (:mod:`polishbot.sensing._estimator_kernel`).
It returns to Python:

* with the numpy refit (K_EST 0), ``SENSE`` at a sample where the estimator is queried: Python
  runs the updates recorded since the last query, then the query, puts the answer in ``E`` and
  calls again (``FLUSH``: the buffers of readings are full, the updates only);
* ``CHUNK`` when the row buffer is full (Python keeps the rows; the progress callback runs);
* ``FAULT`` when the plant's state turns non-finite;
* ``DONE`` at the loop's end.

Each block is a function of its own arrays here, a statement-for-statement port of its Python
class (:mod:`polishbot.sim.blocks`, :mod:`polishbot.control`), which stays the reference:
``tests/sim/test_loop_kernel.py`` holds the whole log of this kernel's run against the
interpreter's, bit for bit, for every controller, joint law, phase, abort and the deputy body.
(A σ is squared as σ·σ on both sides: CPython's ``σ ** 2`` calls ``pow``, which differs from the
product in the last bit once in about a thousand values, and LLVM folds ``pow(σ, 2)`` to it.)
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numba import njit

from polishbot._borrowing import borrowing
from polishbot._jitmath import remainder
from polishbot.robot.kinematics import ik_core
from polishbot.sensing._cone_kernel import cone_range_kernel
from polishbot.sensing._estimator_kernel import (
    A_GAMMA,
    A_SD,
    A_SG,
    A_STALE,
    A_VALID,
    A_X,
    A_Y,
)
from polishbot.sensing.array import COARSE
from polishbot.sim import _plant_kernel as plant
from polishbot.sim.blocks.joints import joint_law
from polishbot.sim.blocks.supervisor import supervise
from polishbot.sim.closed_loop import _retract_start, _touch_measurement
from polishbot.sim.deputy import rotor_advance

__all__ = ["run"]

# The inverse kinematics, the joint block's law and the supervisor's checks: their one source (the
# reference's too) compiled for the loop without reference counting, as its own blocks are.
_ik_core = borrowing()(ik_core)
_joint_law = borrowing()(joint_law)
_supervise = borrowing()(supervise)

# What run returns.
DONE, CHUNK, SENSE, FAULT, FLUSH = range(5)

# The phases (closed_loop.PHASES).
APPROACH, LANDING, POLISH, RETRACT = range(4)

#: The modes logged per sample by code: the force controller's, then the phases without it.
MODE_NAMES = ("pid", "bang-bang", "pd", "p", "hold", "fault-hold", "inhibit", "approach", "retract")
M_PID, M_BANG, M_PD, M_P, M_HOLD, M_FAULT, M_INHIBIT, M_APPROACH, M_RETRACT = range(9)

# The row of the log: closed_loop's 38 columns, then the mount angle and the mode's code.
ROW = 40

# ---- the controller: parameters cp, state cs -----------------------------------------------------
# cp: kind (0 PID, 1 HSIC, 2 ExtendedHSIC), kp, ki, kd, dt, u_max, e1..e4, ė1..ė4, rate scale,
# D scale, integrate always, clamp all, first difference zero, incremental, PID anti-windup, PID
# derivative filter (NaN: none), the extension's gains (pid, pd, p: kp, ki, kd), memory gain,
# memory decay, inhibit samples, derivative per second.
C_KIND, C_KP, C_KI, C_KD, C_DT, C_UMAX = range(6)
C_E, C_DE = 6, 10
C_RATE, C_DSCALE, C_INTEG, C_CLAMP, C_FIRST0, C_INCR, C_AW, C_TF = range(14, 22)
C_GAINS = 22  # 9 values
C_MEM_GAIN, C_MEM_DECAY, C_INHIBIT, C_PERSEC = range(31, 35)
CP_SIZE = 35
# cs: e_prev, de_prev, integral, u, n, mode, faults, d_term, memory, growing, inhibit_left, peaks.
S_EPREV, S_DEPREV, S_INT, S_U, S_N, S_MODE, S_FAULTS, S_DTERM, S_MEM, S_GROW, S_INHIB, S_PEAKS = range(12)
CS_SIZE = 12


@borrowing()
def ctrl_reset(cp: np.ndarray, cs: np.ndarray) -> None:
    for i in range(CS_SIZE):
        cs[i] = 0.0
    cs[S_MODE] = M_PID if cp[C_KIND] == 0.0 else M_HOLD


@borrowing()
def _hold_on_fault(cs: np.ndarray) -> float:
    """Count a non-finite error and return the last output, held (SampledController's)."""
    cs[S_FAULTS] += 1.0
    cs[S_MODE] = M_FAULT
    return float(cs[S_U])


@borrowing()
def _pid(cp: np.ndarray, cs: np.ndarray, e: float) -> float:
    if not math.isfinite(e):
        return _hold_on_fault(cs)
    dt, kd = cp[C_DT], cp[C_KD]
    de = e - cs[S_EPREV]
    if math.isnan(cp[C_TF]):
        d = kd * de / dt
    else:
        tf = cp[C_TF]
        d = (tf * cs[S_DTERM] + kd * de) / (tf + dt)
    integral = cs[S_INT] + e * dt
    u = cp[C_KP] * e + cp[C_KI] * integral + d
    lim = cp[C_UMAX]
    clamped = min(max(u, -lim), lim)
    if cp[C_AW] != 0.0 and clamped != u and (u > 0) == (e > 0):
        integral = cs[S_INT]
        clamped = min(max(cp[C_KP] * e + cp[C_KI] * integral + d, -lim), lim)
    cs[S_INT] = integral
    cs[S_DTERM] = d
    cs[S_EPREV] = e
    cs[S_U] = clamped
    cs[S_MODE] = M_PID
    return float(clamped)


@borrowing()
def _hsic(cp: np.ndarray, cs: np.ndarray, e: float) -> float:
    if e - e != 0.0:  # NaN or ±inf
        return _hold_on_fault(cs)
    de = e - cs[S_EPREV]
    if cs[S_N] == 0.0 and cp[C_FIRST0] != 0.0:
        de = 0.0
    cs[S_N] += 1.0
    r = de * cp[C_RATE]
    ae = e if e >= 0.0 else -e
    ar = r if r >= 0.0 else -r
    q1 = e * de <= 0.0
    q2, q3, q4, q5 = ae >= cp[C_E], ae >= cp[C_E + 1], ae >= cp[C_E + 2], ae >= cp[C_E + 3]
    q6, q7, q8, q9 = ar >= cp[C_DE], ar >= cp[C_DE + 1], ar >= cp[C_DE + 2], ar >= cp[C_DE + 3]
    if q2:
        mode = M_BANG
    elif not q1:
        mode = M_PID
    elif (q5 and not q8) or (q4 and not q7 and q8) or (q3 and not q6 and q7):
        mode = M_P
    elif (q3 and q6) or (not q3 and q7) or (not q4 and not q7 and q8) or (not q5 and not q8 and q9):
        mode = M_PD
    else:
        mode = M_HOLD
    dt, kp, ki = cp[C_DT], cp[C_KP], cp[C_KI]
    if cp[C_INTEG] != 0.0 or mode == M_PID:
        cs[S_INT] += e * dt
    if mode == M_BANG:
        umax = cp[C_UMAX]
        u = umax if e > 0.0 else (-umax if e < 0.0 else 0.0)
    elif cp[C_INCR] != 0.0:
        u = cs[S_U]
        if mode != M_HOLD:
            u += kp * de
            if mode != M_P:
                u += cp[C_DSCALE] * (de - cs[S_DEPREV])
            if mode == M_PID:
                u += ki * e * dt
    elif mode == M_PID:
        u = kp * e + cp[C_DSCALE] * de + ki * cs[S_INT]
    elif mode == M_PD:
        u = kp * e + cp[C_DSCALE] * de
    elif mode == M_P:
        u = kp * e
    else:
        u = cs[S_U]
    if cp[C_CLAMP] != 0.0:
        lim = cp[C_UMAX]
        u = lim if u > lim else (-lim if u < -lim else u)
    cs[S_EPREV] = e
    cs[S_DEPREV] = de
    cs[S_U] = u
    cs[S_MODE] = mode
    return u


@borrowing()
def _extended(cp: np.ndarray, cs: np.ndarray, e: float) -> float:
    if e - e != 0.0:  # NaN or ±inf
        return _hold_on_fault(cs)
    e_prev = cs[S_EPREV]
    u_prev = cs[S_U]
    u_rule = _hsic(cp, cs, e)
    mode = int(cs[S_MODE])
    de = e - e_prev
    growing = e * de > 0.0
    if cs[S_GROW] != 0.0 and not growing and e_prev != 0.0:
        cs[S_PEAKS] += 1.0
        cs[S_MEM] = cp[C_MEM_DECAY] * cs[S_MEM] + e_prev
        cs[S_INHIB] = cp[C_INHIBIT]
    cs[S_GROW] = 1.0 if growing else 0.0
    if mode in (M_PID, M_PD, M_P):
        g = C_GAINS + 3 * (0 if mode == M_PID else (1 if mode == M_PD else 2))
        kp, ki, kd = cp[g], cp[g + 1], cp[g + 2]
        d = kd / cp[C_DT] if cp[C_PERSEC] != 0.0 else kd
        if mode == M_PID:
            u = kp * e + d * de + ki * cs[S_INT]
        elif mode == M_PD:
            u = kp * e + d * de
        else:
            u = kp * e
        u += cp[C_MEM_GAIN] * kp * cs[S_MEM]
        if cs[S_INHIB] > 0.0 and mode != M_PID:
            cs[S_INHIB] -= 1.0
            u = u_prev
            mode = M_INHIBIT
    else:
        u = u_rule
    if cp[C_CLAMP] != 0.0:
        lim = cp[C_UMAX]
        u = lim if u > lim else (-lim if u < -lim else u)
    cs[S_U] = u
    cs[S_MODE] = mode
    return float(u)


@borrowing()
def ctrl_update(cp: np.ndarray, cs: np.ndarray, e: float) -> float:
    kind = cp[C_KIND]
    if kind == 0.0:
        return _pid(cp, cs, e)
    if kind == 1.0:
        return _hsic(cp, cs, e)
    return _extended(cp, cs, e)


# ---- a track (blocks.tracker.Track): parameters tp[i], state ts[i], the held estimates -------------
# tp: initial_slope_sigma², q, sigma_floor, gate, reset_after, reset_span, min_spacing, max_rate,
# max_step, limit, alpha, dt.
T_SLOPE_VAR, T_Q, T_FLOOR, T_GATE, T_AFTER, T_SPAN, T_SPACING, T_RATE, T_STEP, T_LIMIT, T_ALPHA, T_DT = range(
    12
)
TP_SIZE = 12
# ts: value, slope, p00, p01, p11, s_last, output, have, accepted, rejected, resets, s of the last
# estimate (NaN: none), estimates held.
(V_VAL, V_SLOPE, V_P00, V_P01, V_P11, V_SLAST, V_OUT, V_HAVE, V_ACC, V_REJ, V_RESETS, V_SEST, V_HELD) = range(
    13
)
TS_SIZE = 13


# The signatures of track_update and _touch are given: they are called with a literal True and a
# literal False, which numba would otherwise compile as two specializations (a second each).
@borrowing(
    "boolean(float64[::1], float64[::1], float64[:, ::1], float64, float64, float64, boolean)",
)
def track_update(
    tp: np.ndarray, ts: np.ndarray, held: np.ndarray, s: float, z: float, sigma: float, authoritative: bool
) -> bool:
    """:meth:`Track.update` (``held``: the estimates held back, (reset_after + 1, 3) slots)."""
    ds = s - ts[V_SLAST]
    if not authoritative:
        if not math.isnan(ts[V_SEST]) and abs(s - ts[V_SEST]) < tp[T_SPACING]:
            return False
        ts[V_SEST] = s
    v = ts[V_VAL] + ts[V_SLOPE] * ds
    gate = tp[T_GATE]
    if authoritative and ts[V_HAVE] != 0.0:
        sg = max(sigma, 1e-12)
        s_var = ts[V_P00] + 2.0 * ds * ts[V_P01] + ds * ds * ts[V_P11] + sg * sg
        if (z - v) * (z - v) > gate * gate * s_var:
            ts[V_VAL], ts[V_P00], ts[V_P01] = z, sg * sg, 0.0
            ts[V_SLAST] = s
            ts[V_ACC] += 1.0
            ts[V_HELD] = 0.0
            return True
    a = abs(ds)
    q = tp[T_Q]
    p00 = ts[V_P00] + 2.0 * ds * ts[V_P01] + ds * ds * ts[V_P11] + q * a * a * a / 3.0
    p01 = ts[V_P01] + ds * ts[V_P11] + q * a * a / 2.0 * (1.0 if ds >= 0 else -1.0)
    p11 = ts[V_P11] + q * a
    sf = max(sigma, tp[T_FLOOR])
    r = sf * sf
    innov = z - v
    s_var = p00 + r
    if innov * innov > gate * gate * s_var:
        ts[V_REJ] += 1.0
        n = int(ts[V_HELD])
        held[n, 0], held[n, 1], held[n, 2] = s, z, r
        n += 1
        after = int(tp[T_AFTER])
        if n >= after:
            lo = n - after
            total = 0.0
            for i in range(lo, n):
                total += held[i, 1]
            mean = total / after
            spread = -math.inf
            top = -math.inf
            for i in range(lo, n):
                spread = max(spread, abs(held[i, 1] - mean))
                top = max(top, held[i, 2])
            span = abs(held[n - 1, 0] - held[lo, 0])
            if span >= tp[T_SPAN] and spread <= gate * math.sqrt(top):
                every = -math.inf
                for i in range(n):
                    every = max(every, held[i, 2])
                ts[V_VAL], ts[V_SLOPE] = mean, 0.0
                ts[V_P00], ts[V_P01], ts[V_P11] = every, 0.0, tp[T_SLOPE_VAR]
                ts[V_SLAST] = s
                ts[V_RESETS] += 1.0
                ts[V_HELD] = 0.0
                ts[V_HAVE] = 1.0
                return True
            for i in range(after):
                held[i, 0], held[i, 1], held[i, 2] = held[lo + i, 0], held[lo + i, 1], held[lo + i, 2]
            n = after
        ts[V_HELD] = n
        ts[V_VAL], ts[V_P00], ts[V_P01], ts[V_P11], ts[V_SLAST] = v, p00, p01, p11, s
        return False
    k0, k1 = p00 / s_var, p01 / s_var
    ts[V_VAL] = v + k0 * innov
    ts[V_SLOPE] += k1 * innov
    ts[V_P00] = (1.0 - k0) * p00
    ts[V_P01] = (1.0 - k0) * p01
    ts[V_P11] = p11 - k1 * p01
    ts[V_SLAST] = s
    ts[V_ACC] += 1.0
    ts[V_HAVE] = 1.0
    ts[V_HELD] = 0.0
    return True


@borrowing()
def track_snap(tp: np.ndarray, ts: np.ndarray, s: float, value: float, sigma: float) -> None:
    """:meth:`Track.snap`."""
    ts[V_VAL], ts[V_SLOPE] = value, 0.0
    ts[V_P00], ts[V_P01], ts[V_P11] = sigma * sigma, 0.0, tp[T_SLOPE_VAR]
    ts[V_SLAST] = s
    lim = tp[T_LIMIT]
    ts[V_OUT] = min(max(value, -lim), lim)
    ts[V_HAVE] = 1.0
    ts[V_ACC] += 1.0
    ts[V_HELD] = 0.0


@borrowing()
def track_step(tp: np.ndarray, ts: np.ndarray, s: float) -> float:
    """:meth:`Track.step`."""
    goal = ts[V_VAL] + ts[V_SLOPE] * (s - ts[V_SLAST]) if ts[V_HAVE] != 0.0 else 0.0
    lim = tp[T_LIMIT]
    goal = min(max(goal, -lim), lim)
    move = tp[T_ALPHA] * (goal - ts[V_OUT])
    bound = min(tp[T_RATE] * tp[T_DT], tp[T_STEP])
    move = min(max(move, -bound), bound)
    ts[V_OUT] += move
    return float(ts[V_OUT])


# ---- the loop's settings K and state S -----------------------------------------------------------
(
    K_DT, K_R, K_L1, K_STIFF, K_FD, K_FGAIN, K_SUBSTEPS, K_NTRAJ, K_KMAX,
    K_VMAX, K_VTOUCH, K_AGAIN, K_AACCEL, K_FTOUCH, K_RAMP, K_MAXLAND, K_OVERRUN,
    K_HAS_RETRACT, K_RACCEL, K_NRETRACT,
    K_HAS_SENSE, K_CORRECT, K_EVERY, K_LOOK, K_GEO_A, K_GEO_L0, K_SIG_OFF, K_SIG_ANG,
    K_HAS_SUP, K_JMODE, K_HAS_PROFILE,
    K_HAS_DEPUTY, K_DJ, K_DB, K_DTMAX, K_DKP, K_DKD, K_RUNOUT, K_RPHASE,
    K_RESYNC, K_EST,
) = range(41)  # fmt: skip
K_SIZE = 41

(
    Y0, A_CX, A_CY, A_SPEED, PHASE_T, SETTLED, TOUCHED, RF0, R_K, REASON, J, G_TOOL, QL0, PHASE, NOW,
    D_ANGLE, D_RATE, D_TORQUE, D_SAT, F_BASE, F_F0, F_RAMP, F_ELAPSED, F_FD, F_USED, TOUCHED_AT,
    NROWS, NQ, J_REF2, J_REF3, J_INT, J_SAT, OBSERVED, NEXT_T, NQUEUE, NREAD, NEV, ARR_K, EV_DONE,
) = (
    0, 8, 9, 10, 11, 12, 13, 14, 19, 20, 21, 22, 23, 26, 27,
    28, 29, 30, 31, 32, 33, 34, 35, 36, 37, 38,
    39, 40, 41, 42, 43, 46, 47, 48, 51, 52, 53, 54, 55,
)  # fmt: skip
S_SIZE = 56

# The abort's record A: reason code (supervisor's 1-9; 10 no contact; 11 unreachable), t, cx, cy,
# s, and the supervisor's message values (rise, q1-q3, F_n, δ, angle error, phase time, lost since)
# or the inverse kinematics' target (x, y, γ, ref2, ref3).
NO_CONTACT, UNREACHABLE = 10, 11
A_SIZE = 15

# The estimate at a query (Python's at a SENSE sample, or the kernel's own estimator's): the
# sample it is for, valid, stale, the wall point (x, y), γ, σ_γ, σ_d.
E_K, E_OK, E_STALE, E_X, E_Y, E_GAMMA, E_SG, E_SD = range(8)
E_SIZE = 8


@borrowing(
    "void(float64[::1], float64[::1], float64[:, ::1], float64[:, ::1], float64[:, :, ::1], int64, float64,"
    " float64, float64, boolean)",
)
def _touch(
    K: np.ndarray, S: np.ndarray, tp: np.ndarray, ts: np.ndarray, held: np.ndarray, k: int, s: float,
    offset: float, angle: float, first: bool,
) -> None:  # fmt: skip
    """:meth:`SensingBlock.touch` (track 0 the offset, 1 the angle)."""
    S[TOUCHED_AT] = k
    so, sa = K[K_SIG_OFF], K[K_SIG_ANG]
    if first:
        if K[K_CORRECT] != 0.0:
            track_snap(tp[0], ts[0], s, offset, so)
        track_snap(tp[1], ts[1], s, angle, sa)
        return
    if K[K_CORRECT] != 0.0:
        track_update(tp[0], ts[0], held[0], s, offset, so, True)
    track_update(tp[1], ts[1], held[1], s, angle, sa, True)


# ---- the rangefinders (sensing.array.RangefinderArray) -------------------------------------------
# spec, a row per sensor: min_range, max_range, half-angle, rate, latency, noise σ, quantization,
# dropout, spike, spike_min, spike_max. ageo: a, l0, b, ψ, x1.
R_MIN, R_MAX, R_HALF, R_RATE, R_LAT, R_NOISE, R_QUANT, R_DROP, R_SPIKE, R_SPMIN, R_SPMAX = range(11)
G_A, G_L0, G_B, G_PSI, G_X1 = range(5)
# A reading's row (in the queue, then in the log): delivered at (the sample's time, in the log),
# taken at, the sensor, its face (x, y) and axis (x, y), the range (inf: none), the status (0 ok,
# 1 dropout, 2 out of range).
Q_DELIV, Q_TAKEN, Q_SENSOR, Q_FX, Q_FY, Q_AX, Q_AY, Q_RANGE, Q_STATUS = range(9)
Q_SIZE = 9
# An update of the estimator (the readings delivered at a sample, or a query's): the sample, its
# time, the first of its readings in the log and how many.
EV_SIZE = 4


@borrowing()
def _measure(
    i: int, t: float, fx: float, fy: float, ax: float, ay: float, shift: float, spec: np.ndarray,
    blk: np.ndarray, AV: np.ndarray, rng: np.random.Generator, row: np.ndarray,
) -> None:  # fmt: skip
    """:meth:`RangefinderArray.measure` of sensor i into ``row`` (its reading, less the delivery)."""
    sx, sy = fx, fy
    if shift != 0.0:  # a wall shifted by Δy is the given one seen from a face shifted by −Δy
        sx, sy = fx - 0.0, fy - shift
    status, dist, _, _ = cone_range_kernel(AV, sx, sy, ax, ay, spec[i, R_HALF], spec[i, R_MAX], COARSE)
    u_drop, u_spike, extra, noise = rng.random(), rng.random(), rng.random(), rng.standard_normal()
    row[Q_TAKEN], row[Q_SENSOR] = t, i
    row[Q_FX], row[Q_FY], row[Q_AX], row[Q_AY] = fx, fy, ax, ay
    row[Q_RANGE] = math.inf
    if status == 0 or dist < spec[i, R_MIN]:
        row[Q_STATUS] = 2.0
        return
    dark = False
    for b in range(blk.shape[0]):
        if blk[b, 0] <= t < blk[b, 1]:
            dark = True
    if u_drop < spec[i, R_DROP] or dark:
        row[Q_STATUS] = 1.0
        return
    r = dist
    if u_spike < spec[i, R_SPIKE]:
        r += spec[i, R_SPMIN] + extra * (spec[i, R_SPMAX] - spec[i, R_SPMIN])
    r += spec[i, R_NOISE] * noise
    q = spec[i, R_QUANT]
    if q > 0:
        r = round(r / q) * q
    if r > spec[i, R_MAX] or r < spec[i, R_MIN]:
        row[Q_STATUS] = 2.0
        return
    row[Q_RANGE], row[Q_STATUS] = r, 0.0


@borrowing()
def _array_step(
    k: int, t: float, jx: float, mount: float, shift: float, every: int, S: np.ndarray,
    spec: np.ndarray, ageo: np.ndarray, blk: np.ndarray, AV: np.ndarray, rng: np.random.Generator,
    queue: np.ndarray, rbuf: np.ndarray, ev: np.ndarray, f: np.ndarray, a: np.ndarray,
) -> None:  # fmt: skip
    """:meth:`RangefinderArray.step` at sample k: the readings due taken into the queue, those
    whose latency has passed moved to the log ``rbuf``, and the estimator's update recorded in
    ``ev`` (if any reading came, or the estimator is queried at k); f and a receive the faces and
    axes."""
    psi, b = ageo[G_PSI], ageo[G_B]
    computed = False
    for i in range(3):
        if t + 1e-12 >= S[NEXT_T + i]:
            if not computed:  # sensing.array.sensor_poses, the joint at y = 0
                computed = True
                a[0, 0], a[0, 1] = 0.0, 1.0
                a[1, 0], a[1, 1] = math.cos(mount + 0.5 * psi), math.sin(mount + 0.5 * psi)
                a[2, 0], a[2, 1] = math.cos(mount - 0.5 * psi), math.sin(mount - 0.5 * psi)
                f[0, 0], f[0, 1] = (jx + ageo[G_X1]) + b * a[0, 0], 0.0 + b * a[0, 1]
                for m in range(1, 3):
                    f[m, 0], f[m, 1] = (jx + ageo[G_L0]) + b * a[m, 0], (0.0 + ageo[G_A]) + b * a[m, 1]
            n = int(S[NQUEUE])
            _measure(i, t, f[i, 0], f[i, 1], a[i, 0], a[i, 1], shift, spec, blk, AV, rng, queue[n])
            queue[n, Q_DELIV] = t + spec[i, R_LAT]
            S[NQUEUE] = n + 1
            S[NEXT_T + i] += 1.0 / spec[i, R_RATE]
            if S[NEXT_T + i] <= t:  # fell behind (large steps): resynchronize
                S[NEXT_T + i] = t + 1.0 / spec[i, R_RATE]
    first = int(S[NREAD])
    count = 0
    nq = int(S[NQUEUE])
    while nq > 0 and queue[0, Q_DELIV] <= t + 1e-12:
        out = rbuf[first + count]
        for c in range(Q_SIZE):
            out[c] = queue[0, c]
        out[Q_DELIV] = t
        for m in range(1, nq):
            for c in range(Q_SIZE):
                queue[m - 1, c] = queue[m, c]
        nq -= 1
        count += 1
    # Different latencies can deliver out of order: keep the queue sorted (stably).
    for m in range(1, nq):
        j = m
        while j > 0 and queue[j - 1, Q_DELIV] > queue[j, Q_DELIV]:
            for c in range(Q_SIZE):
                queue[j - 1, c], queue[j, c] = queue[j, c], queue[j - 1, c]
            j -= 1
    S[NQUEUE] = nq
    S[NREAD] = first + count
    if count > 0 or k % every == 0:
        e = int(S[NEV])
        ev[e, 0], ev[e, 1], ev[e, 2], ev[e, 3] = k, t, first, count
        S[NEV] = e + 1


@njit(cache=True, error_model="numpy")
def run(
    K: np.ndarray, S: np.ndarray, plan: np.ndarray, aims: np.ndarray, profile: np.ndarray,
    dref: np.ndarray, rpos: np.ndarray, P: np.ndarray, V: np.ndarray, T: np.ndarray, hint: np.ndarray,
    jc: np.ndarray, jg: np.ndarray, geo: np.ndarray, lim: np.ndarray, hist: np.ndarray, st: np.ndarray,
    cp: np.ndarray, cs: np.ndarray, tp: np.ndarray, ts: np.ndarray, held: np.ndarray, E: np.ndarray,
    rows: np.ndarray, qrows: np.ndarray, A: np.ndarray, AV: np.ndarray, spec: np.ndarray,
    ageo: np.ndarray, blk: np.ndarray, rng: np.random.Generator, queue: np.ndarray, rbuf: np.ndarray,
    ev: np.ndarray, X: np.ndarray, ecfg: np.ndarray, esettings: np.ndarray, bf: np.ndarray,
    ba: np.ndarray, br: np.ndarray, bt: np.ndarray, bp: np.ndarray, bfl: np.ndarray, mf: np.ndarray,
    mc: np.ndarray, mv: np.ndarray, cf: np.ndarray, cc: np.ndarray, cv: np.ndarray, elast: np.ndarray,
    eout: np.ndarray, update: Any, query: Any,
) -> int:  # fmt: skip
    """Advance the loop from sample S[NOW] until it must return (see the module); the return code.

    ``plan`` holds per plan sample: x, y, n̂x, n̂y, γ, s, q̇ (3), q̈ (3), the feed; ``aims`` the
    mount's targets (x, y); ``profile`` F_d per plan sample; ``dref`` the deputy's φ, φ̇, φ̈ per plan
    sample; ``rpos`` the retract's distance per sample; P, V, T, hint the plant's; jc, jg, geo the
    joint block's; lim, hist, st the supervisor's; cp, cs the force controller's; tp, ts, held the
    two tracks' (the offset, the angle). ``rows`` and ``qrows`` receive the log and the queries
    (sample, valid, stale, x, y, γ, taken). AV, spec, ageo, blk, rng and queue are the
    rangefinders' (the wall they see, the sensors, where they sit, the blackouts, the noise's
    generator, the readings on their way); ``rbuf`` and ``ev`` receive the readings delivered
    and the estimator's updates for Python to replay (FLUSH: make room; SENSE: and answer the
    query in E). With K_EST the kernel runs the estimator itself (sensing._estimator_kernel, on
    X ... eout) through ``update`` and ``query``, its est_update and est_query as first-class
    functions (:func:`polishbot.sensing._estimator_kernel.loop_functions`): this kernel compiles
    without the estimator's code.
    """
    dt, r, stiffness = K[K_DT], K[K_R], K[K_STIFF]
    n_traj = int(K[K_NTRAJ])
    substeps = int(K[K_SUBSTEPS])
    every = int(K[K_EVERY])
    has_sense = K[K_HAS_SENSE] != 0.0
    has_dep = K[K_HAS_DEPUTY] != 0.0
    n_rows = rows.shape[0]
    u = np.zeros(3)
    faces, axes = np.empty((3, 2)), np.empty((3, 2))
    y = np.empty(8)
    for i in range(8):
        y[i] = S[Y0 + i]
    obs, work, scratch = np.zeros(plant.OBS_SIZE), np.empty((plant.WORK_ROWS, 8)), np.zeros(plant.OBS_SIZE)
    while True:
        for i in range(8):
            S[Y0 + i] = y[i]
        k = int(S[NOW])
        if k >= int(K[K_KMAX]):
            return DONE
        t = k * dt
        j = int(S[J])
        phase = int(S[PHASE])
        shift0 = shift1 = 0.0
        if has_dep:
            a = S[D_ANGLE] + K[K_RPHASE]
            shift0, shift1 = K[K_RUNOUT] * math.cos(a), -K[K_RUNOUT] * math.sin(a) * S[D_RATE]
        mount = 0.0
        if has_sense:
            ai = min(j + int(K[K_LOOK]), aims.shape[0] - 1)
            jx = y[0] + K[K_L1]
            mount = math.atan2(aims[ai, 1] - K[K_GEO_A], aims[ai, 0] - jx - K[K_GEO_L0])
            if S[ARR_K] != k:
                if S[NREAD] + queue.shape[0] + 3 > rbuf.shape[0] or S[NEV] + 2 > ev.shape[0]:
                    return FLUSH
                _array_step(
                    k, t, jx, mount, shift0, every, S, spec, ageo, blk, AV, rng, queue, rbuf, ev, faces, axes
                )
                S[ARR_K] = k
            if K[K_EST] == 0.0:
                if k % every == 0 and E[E_K] != k:
                    return SENSE
            else:
                while S[EV_DONE] < S[NEV]:  # the estimator's updates, in order
                    e = int(S[EV_DONE])
                    first, count = int(ev[e, 2]), int(ev[e, 3])
                    update(X, ecfg, bf, ba, br, bt, bp, bfl, rbuf, first, count, ev[e, 1])
                    S[EV_DONE] = e + 1
                if k % every == 0 and E[E_K] != k:
                    # The query from the point corrected so far, along the drawing's normal.
                    off_q = ts[0, V_OUT]
                    qnx, qny = plan[j, 2], plan[j, 3]
                    qx, qy = plan[j, 0] - off_q * qnx, plan[j, 1] - off_q * qny
                    query(
                        X, ecfg, esettings, bf, ba, br, bp, bfl, mf, mc, mv, cf, cc, cv, elast,
                        qx + 0.1 * qnx, qy + 0.1 * qny, -qnx, -qny, eout,
                    )  # fmt: skip
                    ok_q = eout[A_VALID] != 0.0 and eout[A_STALE] == 0.0
                    E[E_OK], E[E_STALE] = eout[A_VALID], eout[A_STALE]
                    E[E_X], E[E_Y] = (eout[A_X], eout[A_Y]) if ok_q else (0.0, 0.0)
                    E[E_GAMMA] = eout[A_GAMMA] if ok_q else 0.0
                    E[E_SG], E[E_SD] = eout[A_SG], eout[A_SD]
                    E[E_K] = k
        # 0. The deputy body: its rate and the runout's shift are the plant's inputs.
        if has_dep:
            P[12] = S[D_RATE]
            P[13], P[14] = shift0, shift1
        S[OBSERVED] += 1.0
        plant.observe_into(y, P, V, T, hint, int(S[OBSERVED]) % int(K[K_RESYNC]) == 0, obs)
        fn, penetration, slip_in, nxc, nyc, cx, cy = obs[0], obs[1], obs[2], obs[3], obs[4], obs[5], obs[6]
        load = obs[12]
        d_phi = d_ref = d_rate = 0.0
        if has_dep:
            d_rate = S[D_RATE]
            ref, ref_v, ref_a = dref[j, 0], dref[j, 1], dref[j, 2]
            e, ed = ref - S[D_ANGLE], ref_v - S[D_RATE]
            tau = K[K_DJ] * (ref_a + K[K_DKP] * e + K[K_DKD] * ed) + K[K_DB] * ref_v
            tmax = K[K_DTMAX]
            tau_s = min(max(tau, -tmax), tmax)
            S[D_TORQUE], S[D_SAT] = tau_s, 1.0 if tau_s != tau else 0.0
            d_phi, d_ref = S[D_ANGLE], ref
            jj, b = K[K_DJ], K[K_DB]
            S[D_ANGLE], S[D_RATE] = rotor_advance(jj, b, S[D_ANGLE], S[D_RATE], tau_s + load, dt)
        px, py, nx, ny, gamma, s = plan[j, 0], plan[j, 1], plan[j, 2], plan[j, 3], plan[j, 4], plan[j, 5]
        # 1. Sensing: the query's answer offered to the tracks, then their outputs.
        corr_g = off = 0.0
        have = False
        if has_sense:
            if k % every == 0:
                ok = E[E_OK] != 0.0 and E[E_STALE] == 0.0
                taken = False
                in_contact = k - S[TOUCHED_AT] <= every
                if ok and not in_contact:
                    d_gamma = remainder(E[E_GAMMA] - gamma, 2.0 * math.pi)
                    d_wall = (px - E[E_X]) * nx + (py - E[E_Y]) * ny
                    took_a = track_update(tp[1], ts[1], held[1], s, d_gamma, E[E_SG], False)
                    took_d = True
                    if K[K_CORRECT] != 0.0:
                        took_d = track_update(tp[0], ts[0], held[0], s, d_wall, E[E_SD], False)
                    taken = took_a and took_d
                nq = int(S[NQ])
                qrows[nq, 0], qrows[nq, 1], qrows[nq, 2] = k, 1.0 if ok else 0.0, E[E_STALE]
                if ok:
                    qrows[nq, 3], qrows[nq, 4], qrows[nq, 5] = E[E_X], E[E_Y], E[E_GAMMA]
                else:
                    qrows[nq, 3] = qrows[nq, 4] = qrows[nq, 5] = 0.0
                qrows[nq, 6] = 1.0 if taken else 0.0
                S[NQ] = nq + 1
            corr_g = track_step(tp[1], ts[1], s)
            off = track_step(tp[0], ts[0], s) if K[K_CORRECT] != 0.0 else 0.0
            have = ts[0, V_HAVE] != 0.0 or ts[1, V_HAVE] != 0.0
        pcx, pcy = px - off * nx, py - off * ny
        bite = 0.0
        qd1 = qd2 = qd3 = qdd1 = qdd2 = qdd3 = 0.0
        cx_ref = cy_ref = 0.0
        g_tool = S[G_TOOL]
        if phase == APPROACH:
            g_tool = gamma
            gap_drawn = (S[A_CX] - px) * nx + (S[A_CY] - py) * ny - r
            gap_sensed = gap_drawn + off
            gap = min(gap_drawn, gap_sensed)
            goal = min(max(K[K_AGAIN] * gap, K[K_VTOUCH]), K[K_VMAX])
            dv = K[K_AACCEL] * dt
            S[A_SPEED] += min(max(goal - S[A_SPEED], -dv), dv)
            S[A_CX] -= S[A_SPEED] * dt * nx
            S[A_CY] -= S[A_SPEED] * dt * ny
            cx_ref, cy_ref = S[A_CX], S[A_CY]
            bite = -gap_sensed
            if fn >= K[K_FTOUCH]:
                phase, S[PHASE_T], S[TOUCHED] = LANDING, 0.0, 1.0
                bite_now = -gap_drawn
                if has_sense:
                    wo, wa = _touch_measurement(fn, stiffness, r, cx, cy, nxc, nyc, px, py, nx, ny, gamma)
                    _touch(K, S, tp, ts, held, k, s, wo, wa, True)
                    corr_g, off = ts[1, V_OUT], ts[0, V_OUT]
                    pcx, pcy = px - off * nx, py - off * ny
                    bite_now = -((S[A_CX] - pcx) * nx + (S[A_CY] - pcy) * ny - r)
                # The force block's start (ForceBlock.start).
                ctrl_reset(cp, cs)
                S[F_BASE], S[F_F0], S[F_RAMP], S[F_ELAPSED] = bite_now, fn, K[K_RAMP], 0.0
            elif max(gap_drawn, gap_sensed) < -K[K_OVERRUN] and S[REASON] == 0.0:
                S[REASON] = NO_CONTACT
                A[1], A[2], A[3], A[4] = t, cx, cy, s
        if phase in (LANDING, POLISH):
            if has_sense and fn > 0.0 and k % every == 0:
                wo, wa = _touch_measurement(fn, stiffness, r, cx, cy, nxc, nyc, px, py, nx, ny, gamma)
                _touch(K, S, tp, ts, held, k, s, wo, wa, False)
            g_tool = gamma + corr_g
            # The force block's step (ForceBlock.step).
            if K[K_HAS_PROFILE] != 0.0:
                S[F_FD] = profile[j]
            ramp, elapsed = S[F_RAMP], S[F_ELAPSED]
            if ramp <= 0.0 or elapsed >= ramp:
                S[F_USED] = S[F_FD]
            else:
                S[F_USED] = S[F_F0] + (S[F_FD] - S[F_F0]) * elapsed / ramp
            uc = ctrl_update(cp, cs, S[F_USED] - fn)
            S[F_ELAPSED] += dt
            bite = S[F_BASE] + K[K_FGAIN] * uc
            ntx, nty = math.sin(g_tool), -math.cos(g_tool)
            cx_ref, cy_ref = pcx + (r - bite) * ntx, pcy + (r - bite) * nty
            if phase == POLISH:
                qd1, qd2, qd3 = plan[j, 6], plan[j, 7], plan[j, 8]
                qdd1, qdd2, qdd3 = plan[j, 9], plan[j, 10], plan[j, 11]
            else:
                fd = K[K_FD]
                ok = abs(fn - fd) < 0.05 * fd and S[PHASE_T] >= K[K_RAMP]
                S[SETTLED] = S[SETTLED] + 1.0 if ok else 0.0
                if S[SETTLED] * dt >= 0.02 or S[PHASE_T] >= K[K_MAXLAND]:
                    phase, S[PHASE_T] = POLISH, -dt
        if phase == RETRACT:
            s0, v0, d0, g_off, g_corr = S[RF0], S[RF0 + 1], S[RF0 + 2], S[RF0 + 3], S[RF0 + 4]
            r_k = int(S[R_K])
            tau_r = r_k * dt
            racc = K[K_RACCEL]
            t_stop = v0 / racc
            s_t = s0 + (v0 * tau_r - 0.5 * racc * tau_r * tau_r if tau_r < t_stop else 0.5 * v0 * t_stop)
            jr = j
            if v0 > 0.0:  # bisect_right on the plan's arc length
                lo, hi = 0, n_traj
                while lo < hi:
                    mid = (lo + hi) // 2
                    if s_t < plan[mid, 5]:
                        hi = mid
                    else:
                        lo = mid + 1
                jr = min(lo - 1, n_traj - 1)
                if jr < 0:
                    jr += n_traj
            px, py, nx, ny = plan[jr, 0], plan[jr, 1], plan[jr, 2], plan[jr, 3]
            g_tool = plan[jr, 4] + g_corr
            ntx, nty = math.sin(g_tool), -math.cos(g_tool)
            d = d0 + rpos[min(r_k, rpos.shape[0] - 1)]
            cx_ref, cy_ref = px - g_off * nx + d * ntx, py - g_off * ny + d * nty
            S[R_K] = r_k + 1
        # 2. The joint block: the inverse kinematics, then the inner loops.
        ntx, nty = math.sin(g_tool), -math.cos(g_tool)
        ok_ik, q1r, q2r, q3r = _ik_core(
            geo, cx_ref - r * ntx, cy_ref - r * nty, g_tool, S[J_REF2], S[J_REF3], 0.5 * math.pi
        )
        if ok_ik:
            S[J_REF2], S[J_REF3] = q2r, q3r
        else:
            q1r, q2r, q3r = S[QL0], S[QL0 + 1], S[QL0 + 2]
            if phase != RETRACT and S[REASON] == 0.0:
                S[REASON] = UNREACHABLE
                A[1], A[2], A[3], A[4] = t, cx, cy, s
                A[5], A[6], A[7] = cx_ref - r * ntx, cy_ref - r * nty, g_tool
                A[8], A[9] = S[J_REF2], S[J_REF3]
        S[QL0], S[QL0 + 1], S[QL0 + 2] = q1r, q2r, q3r
        s1, s2, s3, _, _, _, i1, i2, i3, sat = _joint_law(
            int(K[K_JMODE]), jc, jg, S[J_INT], S[J_INT + 1], S[J_INT + 2], S[J_SAT] != 0.0,
            y[0], y[1], y[2], y[3], y[4], y[5], q1r, q2r, q3r, qd1, qd2, qd3, qdd1, qdd2, qdd3,
        )  # fmt: skip
        S[J_INT], S[J_INT + 1], S[J_INT + 2], S[J_SAT] = i1, i2, i3, 1.0 if sat else 0.0
        # 3. The supervisor.
        if K[K_HAS_SUP] != 0.0:
            gamma_c = math.atan2(nxc, -nyc)
            angle_err = remainder(y[2] - gamma_c - 0.5 * math.pi, 2.0 * math.pi)
            sup_phase = 0 if phase == APPROACH else (2 if phase in (LANDING, POLISH) else 3)
            code, rise = _supervise(
                lim, hist, st, t, sup_phase, y[0], y[1], y[2], fn, penetration, angle_err, cx, cy,
                S[TOUCHED] != 0.0 and phase == POLISH, S[PHASE_T],
            )  # fmt: skip
            lost = st[1]  # unchanged by the sample that reports the loss
            if code != 0 and S[REASON] == 0.0:
                S[REASON] = code
                A[1], A[2], A[3], A[4] = t, cx, cy, s
                A[5], A[6], A[7], A[8] = rise, y[0], y[1], y[2]
                A[9], A[10], A[11], A[12], A[13] = fn, penetration, angle_err, S[PHASE_T], lost
        # 4. The log's row.
        n = int(S[NROWS])
        row = rows[n]
        row[0], row[1], row[2], row[3] = t, y[0], y[1], y[2]
        row[4], row[5], row[6] = q1r, q2r, q3r
        row[7], row[8], row[9] = s1, s2, s3
        row[10], row[11], row[12], row[13], row[14], row[15] = fn, bite, y[6], cx, cy, g_tool
        row[16], row[17], row[18] = off, S[J_SAT], 1.0 if have else 0.0
        row[19], row[20], row[21], row[22], row[23], row[24] = phase, j, y[3], y[4], y[5], y[7]
        row[25], row[26], row[27], row[28], row[29] = obs[7], obs[8], obs[9], slip_in, obs[10]
        if has_dep:
            row[30], row[31], row[32], row[33] = d_phi, d_ref, d_rate, S[D_TORQUE]
            row[34], row[35], row[36] = load, S[D_SAT], shift0
        else:
            for i in range(30, 37):
                row[i] = 0.0
        row[37], row[38] = S[F_USED], mount
        if phase in (LANDING, POLISH):
            row[39] = cs[S_MODE]
        else:
            row[39] = M_APPROACH if phase == APPROACH else M_RETRACT
        S[NROWS] = n + 1
        S[G_TOOL] = g_tool
        # 5. The phases' ends.
        if S[REASON] != 0.0 and phase != RETRACT:
            if K[K_HAS_RETRACT] == 0.0:
                S[PHASE] = phase
                return DONE
            feed = plan[j, 12] if phase == POLISH else 0.0
            rs0, rs1, rs2, rs3, rs4 = _retract_start(cx, cy, s, feed, px, py, nx, ny, off, g_tool, gamma)
            S[RF0], S[RF0 + 1], S[RF0 + 2], S[RF0 + 3], S[RF0 + 4] = rs0, rs1, rs2, rs3, rs4
            S[R_K], phase, S[PHASE_T] = 0.0, RETRACT, 0.0
        S[PHASE_T] += dt
        if phase == POLISH:
            if j + 1 >= n_traj:
                if K[K_HAS_RETRACT] == 0.0:
                    S[PHASE] = phase
                    return DONE
                rs0, rs1, rs2, rs3, rs4 = _retract_start(cx, cy, s, 0.0, px, py, nx, ny, off, g_tool, gamma)
                S[RF0], S[RF0 + 1], S[RF0 + 2], S[RF0 + 3], S[RF0 + 4] = rs0, rs1, rs2, rs3, rs4
                S[R_K], phase, S[PHASE_T] = 0.0, RETRACT, 0.0
            else:
                S[J] = j + 1
        elif phase == RETRACT and int(S[R_K]) >= int(K[K_NRETRACT]):
            S[PHASE] = phase
            return DONE
        S[PHASE] = phase
        # 6. The plant: RK4 over the period.
        u[0], u[1], u[2] = s1, s2, s3
        plant.advance(y, u, dt, substeps, P, V, T, hint, work, scratch)
        S[NOW] = k + 1
        total = 0.0
        for i in range(8):
            S[Y0 + i] = y[i]
            total += y[i]
        if not math.isfinite(total):
            return FAULT
        if n + 1 >= n_rows:
            return CHUNK
