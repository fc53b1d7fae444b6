"""The plant's step compiled with numba: the same right-hand side as
:class:`polishbot.sim.fast.FastRHS`, statement for statement, in machine code.

:class:`~polishbot.sim.fast.FastRHS` (plain Python floats) stays the reference: the tests hold
this kernel against it to 1e-12 on the step and the observation (``tests/sim/test_kernel.py``),
and the job's metrics against it over seeds. The k-d tree the reference restarts its walk from
is a brute-force search for the nearest vertex here (the same vertex: both are exact).

numba compiles on the first call after an install and caches the machine code beside this file
(``__pycache__``), or, where that folder is not writable, in ``NUMBA_CACHE_DIR`` (numba's own
rule: it falls back to a folder under the user's cache directory).

The step's functions, which neither allocate nor return arrays, are compiled without numba's
reference counting (:func:`polishbot._borrowing.borrowing`). The right-hand side, the contact and
the nearest-point walk are inlined (``forceinline``), the right-hand side once: RK4's four stages
are one loop around it.

The parameters travel as one float array ``P`` (see :func:`pack`); the state of the walk (the
hint) as a one-element integer array. Overflow gives inf or NaN (numpy's error model), which the
caller turns into :class:`~polishbot.sim.plant.IntegrationError`.
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt
from numba import njit

from polishbot._borrowing import borrowing
from polishbot.robot import _dynamics_generated as gen
from polishbot.robot._sym3 import solve_sym3

__all__ = ["OBS_SIZE", "WORK_ROWS", "advance", "observe", "observe_into", "pack", "step"]

#: Longest walk along the wall's segments before the brute-force restart (as the reference).
MAX_WALK = 64
#: The observation's entries: F_n, δ, slip, n̂x, n̂y, px, py, F_x, F_y, moment, v_z, F_z, shell torque.
OBS_SIZE = 13
#: The rows of :func:`advance`'s scratch: the four stages' derivatives, then the stage's state.
WORK_ROWS = 5

# The slots of P.
_L1, _L2, _L3, _R, _K, _CN, _MU, _VEPS, _KS, _CS, _MS, _WS, _RATE, _DY, _VY = range(15)
_CONSTS = 15  # then the 10 dynamics constants (m1, m2, m3, l1, l2, l3, c1, c2, c3, g)


def pack(
    l123r: tuple[float, float, float, float],
    contact: tuple[float, float, float, float],
    wall: tuple[float, float, float],
    spindle: float,
    consts: tuple[float, ...],
) -> npt.NDArray[np.float64]:
    """Return the parameter array P; the shell's rate and the wall's shift (slots 12–14) are
    inputs the caller sets before each step."""
    return np.array([*l123r, *contact, *wall, spindle, 0.0, 0.0, 0.0, *consts], dtype=np.float64)


@borrowing()
def _nearest_vertex(V: np.ndarray, px: float, py: float) -> int:
    best = math.inf
    bi = 0
    for i in range(V.shape[0]):
        dx = px - V[i, 0]
        dy = py - V[i, 1]
        d = dx * dx + dy * dy
        if d < best:
            best = d
            bi = i
    return bi


# The signatures of _nearest and _contact are given: they are called with a literal False as
# well, which numba would otherwise compile as a second specialization (seconds of compilation).
@borrowing(
    "UniTuple(float64, 4)(float64[:, ::1], float64[:, ::1], float64, float64, int64[::1], boolean)",
    forceinline=True,
)
def _nearest(
    V: np.ndarray, T: np.ndarray, px: float, py: float, hint: np.ndarray, exact: bool
) -> tuple[float, float, float, float]:
    last = V.shape[0] - 2
    i = hint[0]
    if i < 0 or exact:
        i = min(_nearest_vertex(V, px, py), last)
    came = 0
    walked = True
    for _ in range(MAX_WALK):
        ax, ay = V[i, 0], V[i, 1]
        bx, by = V[i + 1, 0], V[i + 1, 1]
        ex, ey = bx - ax, by - ay
        u = ((px - ax) * ex + (py - ay) * ey) / (ex * ex + ey * ey)
        if u < 0.0 and i > 0 and came != 1:
            i, came = i - 1, -1
        elif u > 1.0 and i < last and came != -1:
            i, came = i + 1, 1
        else:
            walked = False
            break
    if walked:
        i = min(_nearest_vertex(V, px, py), last)
    best = math.inf
    bi, bu = i, 0.0
    for j in range(max(i - 1, 0), min(i + 1, last) + 1):
        ax, ay = V[j, 0], V[j, 1]
        bx, by = V[j + 1, 0], V[j + 1, 1]
        ex, ey = bx - ax, by - ay
        u = ((px - ax) * ex + (py - ay) * ey) / (ex * ex + ey * ey)
        u = 0.0 if u < 0.0 else (1.0 if u > 1.0 else u)
        dx, dy = px - ax - u * ex, py - ay - u * ey
        d = dx * dx + dy * dy
        if d < best:
            best, bi, bu = d, j, u
    hint[0] = bi
    ax, ay = V[bi, 0], V[bi, 1]
    bx, by = V[bi + 1, 0], V[bi + 1, 1]
    tx = T[bi, 0] + bu * (T[bi + 1, 0] - T[bi, 0])
    ty = T[bi, 1] + bu * (T[bi + 1, 1] - T[bi, 1])
    norm = math.sqrt(tx * tx + ty * ty)  # as the reference: hypot's last bit differs between libms
    tx, ty = tx / norm, ty / norm
    return ax + bu * (bx - ax), ay + bu * (by - ay), ty, -tx


@borrowing(
    "void(float64[::1], float64, float64, float64, float64, float64[::1], float64[:, ::1], float64[:, ::1],"
    " int64[::1], boolean, float64, float64[::1])",
    forceinline=True,
)
def _contact(
    y: np.ndarray, s2: float, c2: float, s3: float, c3: float, P: np.ndarray, V: np.ndarray,
    T: np.ndarray, hint: np.ndarray, exact: bool, tau: float, obs: np.ndarray,
) -> None:  # fmt: skip
    """Fill ``obs`` (see OBS_SIZE) with the contact at state y, ``tau`` into the step."""
    d1, th3d, w, wd = y[0], y[5], y[6], y[7]
    d1d, th2d = y[3], y[4]
    l2, l3, r = P[_L2], P[_L3], P[_R]
    px = d1 + P[_L1] + l2 * c2 + l3 * c3
    py = l2 * s2 + l3 * s3
    vx = d1d - l2 * s2 * th2d - l3 * s3 * th3d
    vy = l2 * c2 * th2d + l3 * c3 * th3d
    dy0, vyw = P[_DY], P[_VY]
    dy = dy0 + vyw * tau
    qx, qy, nx, ny = _nearest(V, T, px, py - dy, hint, exact)
    qy += dy
    dist = (px - qx) * nx + (py - qy) * ny - w
    delta = r - dist
    fx = fy = fn = slip = fz = vz = moment = 0.0
    pcy = 0.0
    if delta > 0.0:
        vn = vx * nx + (vy - vyw) * ny - wd
        fn = P[_K] * delta - P[_CN] * vn
        if fn < 0.0:
            fn = 0.0
        tx, ty = -ny, nx
        slip = vx * tx + (vy - vyw) * ty - r * th3d
        pcy = py - r * ny
        vz = -P[_RATE] * pcy
        if P[_WS] > 0.0:
            vz -= P[_WS] * r * (c3 * ny - s3 * nx)
        root = math.sqrt(slip * slip + vz * vz + P[_VEPS] * P[_VEPS])
        ft = -P[_MU] * fn * slip / root
        fz = -P[_MU] * fn * vz / root
        fx, fy = fn * nx + ft * tx, fn * ny + ft * ty
        moment = -r * ft
    obs[0], obs[1], obs[2], obs[3], obs[4], obs[5], obs[6] = fn, delta, slip, nx, ny, px, py
    obs[7], obs[8], obs[9] = fx, fy, moment
    obs[10], obs[11], obs[12] = vz, fz, -pcy * fz


#: The generated ``forward_terms_s`` (polishbot.robot._dynamics_generated) and the reference's
#: 3×3 solve (polishbot.robot._sym3.solve_sym3), compiled as they are.
_forward_terms_s = njit(cache=True, error_model="numpy")(gen.forward_terms_s)
_solve_sym3 = njit(cache=True, error_model="numpy")(solve_sym3)


@borrowing(forceinline=True)
def _rhs(
    y: np.ndarray, u: np.ndarray, P: np.ndarray, V: np.ndarray, T: np.ndarray, hint: np.ndarray,
    tau: float, obs: np.ndarray, out: np.ndarray,
) -> None:  # fmt: skip
    """Fill ``out`` with ẏ at state y and motor forces u (FastRHS.__call__)."""
    th2, th3 = y[1], y[2]
    l2, l3 = P[_L2], P[_L3]
    s2, c2, s3, c3 = math.sin(th2), math.cos(th2), math.sin(th3), math.cos(th3)
    _contact(y, s2, c2, s3, c3, P, V, T, hint, False, tau, obs)
    fx, fy, fn, moment = obs[7], obs[8], obs[0], obs[9]
    t1 = u[0] + fx
    t2 = u[1] - u[2] + (-l2 * s2) * fx + (l2 * c2) * fy
    t3 = u[2] + (-l3 * s3) * fx + (l3 * c3) * fy + moment
    c = _CONSTS
    m11, m12, m13, m22, m23, m33, h1, h2, h3 = _forward_terms_s(
        P[c], P[c + 1], P[c + 2], P[c + 3], P[c + 4], P[c + 5], P[c + 6], P[c + 7], P[c + 8], P[c + 9],
        y[0], th2, th3, y[3], y[4], y[5],
    )  # fmt: skip
    a1, a2, a3 = _solve_sym3(m11, m12, m13, m22, m23, m33, t1 - h1, t2 - h2, t3 - h3)
    out[0], out[1], out[2] = y[3], y[4], y[5]
    out[3], out[4], out[5] = a1, a2, a3
    out[6] = y[7]
    out[7] = (-P[_KS] * y[6] - P[_CS] * y[7] - fn) / P[_MS]


@borrowing()
def observe_into(
    y: np.ndarray, P: np.ndarray, V: np.ndarray, T: np.ndarray, hint: np.ndarray, exact: bool,
    obs: np.ndarray,
) -> None:  # fmt: skip
    """Fill ``obs`` (see OBS_SIZE) with the observation at state y, at the step's start."""
    th2, th3 = y[1], y[2]
    _contact(y, math.sin(th2), math.cos(th2), math.sin(th3), math.cos(th3), P, V, T, hint, exact, 0.0, obs)


@njit(cache=True, error_model="numpy")
def observe(
    y: np.ndarray, P: np.ndarray, V: np.ndarray, T: np.ndarray, hint: np.ndarray, exact: bool
) -> np.ndarray:
    """Return the observation (see OBS_SIZE) at state y, at the step's start."""
    obs = np.zeros(OBS_SIZE)
    observe_into(y, P, V, T, hint, exact, obs)
    return obs


@borrowing()
def advance(
    y: np.ndarray, u: np.ndarray, dt: float, substeps: int, P: np.ndarray, V: np.ndarray,
    T: np.ndarray, hint: np.ndarray, W: np.ndarray, obs: np.ndarray,
) -> None:  # fmt: skip
    """Advance y in place by ``dt`` of RK4 in ``substeps`` steps, u held (FastRHS.step); W
    (WORK_ROWS × 8) and ``obs`` (OBS_SIZE) are its scratch."""
    h = dt / substeps
    tmp = W[4]
    for i in range(substeps):
        t0 = i * h
        for stage in range(4):  # one call of the right-hand side, inlined once
            if stage == 0:
                tau = t0
                for n in range(8):
                    tmp[n] = y[n]
            else:
                w = h if stage == 3 else 0.5 * h
                for n in range(8):
                    tmp[n] = y[n] + w * W[stage - 1, n]
                tau = t0 + w
            _rhs(tmp, u, P, V, T, hint, tau, obs, W[stage])
        for n in range(8):
            y[n] = y[n] + (h / 6.0) * (W[0, n] + 2.0 * W[1, n] + 2.0 * W[2, n] + W[3, n])


@njit(cache=True, error_model="numpy")
def step(
    y: np.ndarray, u: np.ndarray, dt: float, substeps: int, P: np.ndarray, V: np.ndarray,
    T: np.ndarray, hint: np.ndarray,
) -> np.ndarray:  # fmt: skip
    """Return the state after ``dt`` of RK4 in ``substeps`` steps, u held (FastRHS.step)."""
    y = y.copy()
    advance(y, u, dt, substeps, P, V, T, hint, np.empty((WORK_ROWS, 8)), np.zeros(OBS_SIZE))
    return y
