"""The continuous plant of the closed loop: the arm's dynamics, the tool–wall contact and the
wall's flexible mode, integrated by fixed-step RK4 between control samples.

State y (:data:`Y`) = (d1, θ2, θ3, ḋ1, θ̇2, θ̇3, w_1..w_3, ẇ_1..ẇ_3) [m, rad, m/s, rad/s; w_j the
wall's oscillators (:mod:`polishbot.sim.plant.wall`), m].
Input: the motor forces u = (F1, u2, u3) of the relative joints [N, N·m], held over each control
period (zero-order hold), and the deputy body's inputs (:data:`INPUTS`: the shell's rate, the
runout's shift of the wall). The contact force F on the tool's centre enters the arm as Jᵀ F (J
the Jacobian of the tool centre, rows x and y), the friction's moment about the centre on the
wrist's link (θ3's generalized force): friction is taken at the contact point
(:mod:`polishbot.sim.plant.contact`), the normal force from the scenario's contact law.

Per evaluation: the tool centre and its Jacobian from four sines and cosines, the wall's nearest
point by a walk that starts at the previous one (the tool moves a fraction of a millimetre per
step; every ``RESYNC_EVERY`` observations, every observation on a wall sharper than the tool
(:func:`resync_every`), or after a walk longer than ``MAX_WALK`` segments, from the nearest
vertex by brute force), the contact and wall-mode forces, and the generated
``forward_terms`` (:mod:`polishbot.robot._dynamics_generated`) with a closed-form 3×3 solve.

Distance: d is the projection (c − q)·n̂ of the centre on the normal interpolated at its nearest
wall point q, the signed distance where q lies inside a segment (the walls are 1 mm polylines;
elsewhere the two differ within the chords' sagitta, micrometres).

The kernels here are the plant's one source: the compiled loop runs them compiled,
:class:`ArmPlant` compiled or (``compiled=False``) in the interpreter. Their oracles are other
methods: Pinocchio for the arm's dynamics, SciPy's DOP853 for the integration
(``tests/sim/test_plant.py``, ``test_replay.py``), the contact's formulas written out in the
tests. Overflow gives inf or NaN (numpy's error model), which the caller turns into
:class:`IntegrationError`.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import numpy.typing as npt

from polishbot import plugins
from polishbot.environment import Surface
from polishbot.errors import PolishbotError
from polishbot.kernels import Bound, Fn, call, kernel
from polishbot.layout import Field, layout, new, spec, unpack
from polishbot.robot import RobotParams, kinetic_energy, potential_energy
from polishbot.robot import _dynamics_generated as gen
from polishbot.robot._sym3 import solve_sym3
from polishbot.sim.plant.actuators import ActuatorsConfig
from polishbot.sim.plant.contact import ContactParams
from polishbot.sim.plant.wall import N_WALL, WallModeParams, WallModes

__all__ = [
    "ARM",
    "INPUTS",
    "MAX_WALK",
    "N_Y",
    "OBS",
    "RESYNC_EVERY",
    "WALL",
    "WORK_ROWS",
    "ArmPlant",
    "IntegrationError",
    "Y",
    "advance",
    "contact_at",
    "non_finite",
    "observe",
    "plant_state",
    "resync_every",
    "wall_table",
]  # fmt: skip

Array = npt.NDArray[np.float64]
#: Longest walk along the wall's segments from the previous nearest one before the brute force.
MAX_WALK = 64
#: Observations (control samples) between two restarts of the walk from the nearest vertex.
RESYNC_EVERY = 10


def resync_every(vertices: Array, tangents: Array, r: float) -> int:
    """Return the observations between two searches of the nearest wall point afresh: every one
    on a wall that bends anywhere more sharply than the tool (a curvature above 1/r, as at a weld
    bead, a nub or a dent narrower than the tool): there a stretch of wall other than the one the
    walk follows can come nearer within a sample, and found late, its penetration would enter the
    force as a jump. :data:`RESYNC_EVERY` on a smoother wall."""
    gamma = np.unwrap(np.arctan2(tangents[:, 1], tangents[:, 0]))
    ds = np.hypot(*np.diff(vertices, axis=0).T)
    kappa = np.abs(np.diff(gamma)) / np.maximum(ds, 1e-12)
    return 1 if kappa.size and float(kappa.max()) > 1.0 / r else RESYNC_EVERY


#: The rows of :func:`advance`'s scratch: the four stages' derivatives, the stage's state, the
#: stage's motor forces as the actuators deliver them, the joints' friction over the step.
WORK_ROWS = 7

Y = layout(
    "plant state",
    Field("d1", "m", "the big arm's travel"),
    Field("theta2", "rad", "the forearm's angle from x"),
    Field("theta3", "rad", "the wrist's (tool axis's) angle from x"),
    Field("d1_rate", "m/s", "ḋ1"),
    Field("theta2_rate", "rad/s", "θ̇2"),
    Field("theta3_rate", "rad/s", "θ̇3"),
    Field("w", "m", "the wall's oscillators' deflections along its normal (w: their sum)", length=N_WALL),
    Field("w_rate", "m/s", "ẇ_j", length=N_WALL),
)
#: The state's size (a constant the compiled loops over it are unrolled by).
N_Y = spec(Y).size
ARM = layout(
    "plant parameters",
    Field("l1", "m", "the big arm's length"),
    Field("l2", "m", "the forearm's length"),
    Field("l3", "m", "the wrist's length"),
    Field("r", "m", "the tool's radius"),
    Field("mu", "", "the friction coefficient μ"),
    Field("v_eps", "m/s", "the friction's regularizing speed v_ε"),
    Field("spindle", "rad/s", "the tool's spin about its axis ω_s"),
    Field("consts", "", "the dynamics constants (m1, m2, m3, l1, l2, l3, c1, c2, c3, g)", length=10),
    Field("actuated", "", "the actuators are not ideal (the fields below apply)", "bool"),
    Field("torque_rate", "1/s", "each current loop's 2π·bandwidth (0: instantaneous)", length=3),
    Field("ripple", "", "each motor's torque ripple, a fraction of its force", length=3),
    Field("ripple_k", "1/m, 1/rad, 1/rad", "2π over the ripple's period in its joint", length=3),
    Field("coulomb", "N, N·m, N·m", "each joint's Coulomb friction", length=3),
    Field("static", "N, N·m, N·m", "each joint's static (breakaway) friction", length=3),
    Field("stribeck_v", "m/s, rad/s, rad/s", "the Stribeck velocity", length=3),
    Field(
        "curvature_slot", "", "where the contact law takes the relative curvatures (−1: it does not)", "i8"
    ),
)
#: The wall's oscillators at a place (:class:`~polishbot.sim.plant.wall.WallModes`), one run of
#: fields in the wall's table and in the observation alike: :func:`tool_contact` interpolates
#: the run from the one into the other.
WALL_OSCILLATORS = (
    Field("compliance", "m/N", "each wall oscillator's compliance a_j (0: it does not move)", length=N_WALL),
    Field("omega", "rad/s", "each oscillator's angular frequency ω_j", length=N_WALL),
    Field("zeta", "", "each oscillator's damping ratio ζ_j", length=N_WALL),
    Field("hz", "Hz", "the frequency of the shell's dominant mode there (reported)"),
)
#: The wall's table, a row per vertex of the wall: the unit tangent, the wall's oscillators there
#: (the shell's at that place, :mod:`polishbot.shell`, or the constant ``[wall_mode]``), and its
#: curvatures.
WALL = layout(
    "wall table",
    Field("tx", "", "the wall's unit tangent, x"),
    Field("ty", "", "the wall's unit tangent, y"),
    *WALL_OSCILLATORS,
    Field("km", "1/m", "the wall's meridian curvature, positive where it is concave toward the tool"),
    Field("kh", "1/m", "the wall's hoop curvature about the x axis, positive where concave toward the tool"),
)
INPUTS = layout(
    "plant inputs",
    Field("shell_rate", "rad/s", "the deputy body's φ̇ turning the shell about x, held over a period"),
    Field("shift", "m", "the wall moved along y (the runout) at the period's start"),
    Field("shift_rate", "m/s", "its rate through the period"),
    Field("torque", "N, N·m, N·m", "the motors' delivered forces at the period's start", length=3),
    Field("torque_set", "", "the delivered forces are set (else they start at the command)", "bool"),
)
OBS = layout(
    "plant observation",
    Field("fn", "N", "the contact's normal force F_n"),
    Field("delta", "m", "the penetration δ (negative: the gap)"),
    Field("slip", "m/s", "the contact point's sliding along the wall in the plane"),
    Field("nx", "", "the wall's normal at the contact, x"),
    Field("ny", "", "the wall's normal at the contact, y"),
    Field("px", "m", "the tool centre, x"),
    Field("py", "m", "the tool centre, y"),
    Field("fx", "N", "the wall's force on the tool, x (friction included)"),
    Field("fy", "N", "the wall's force on the tool, y"),
    Field("moment", "N·m", "the friction's moment about the tool centre"),
    Field("slip_z", "m/s", "the contact point's sliding out of the plane"),
    Field("force_z", "N", "the friction on the tool out of the plane"),
    Field("shell_torque", "N·m", "the torque its reaction puts on the shell about x"),
    *WALL_OSCILLATORS,  # at the nearest wall point
)
#: The slots of the run WALL_OSCILLATORS (a constant the compiled copy is unrolled by).
OSCILLATOR_SLOTS = sum(f.length for f in WALL_OSCILLATORS)


class IntegrationError(PolishbotError, FloatingPointError):
    """The plant's integration went unstable (a contact or a mode too stiff for the step): the
    message names the step (``simulation.substeps = "auto"`` keeps a validated scenario stable)."""


def non_finite(step: float) -> IntegrationError:
    """Return the error of a state turned non-finite in integration steps of ``step`` [s]."""
    return IntegrationError(
        f"the plant's state became non-finite at step {step:g} s (integration unstable;"
        ' simulation.substeps = "auto" chooses the steps from the plant\'s physics)'
    )


@kernel
def nearest_vertex(V: np.ndarray, px: float, py: float) -> int:
    """Return the index of the vertex nearest to (px, py) (the lowest on a tie)."""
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


@kernel(inline=True)
def nearest(
    V: np.ndarray, T: np.ndarray, px: float, py: float, hint: np.ndarray, exact: bool
) -> tuple[float, float, float, float, float]:
    """Return (qx, qy, n̂x, n̂y, u): the wall point nearest to (px, py), the normal there, and
    its place u ∈ [0, 1] along the segment ``hint[0]`` (updated) it lies on (T: :data:`WALL`).

    Walks from the previous nearest segment (``hint[0]``, updated) toward the one onto which the
    point projects inside, then checks the neighbours on both sides so that a vertex between two
    segments is found; a walk longer than ``MAX_WALK`` starts again from the nearest vertex. The
    walk finds the nearest point of its stretch of wall; on a wall rougher than the tool another
    stretch may be nearer, so with ``exact`` it starts from the nearest vertex instead.
    """
    last = V.shape[0] - 2
    i = hint[0]
    if i < 0 or exact:
        i = min(nearest_vertex(V, px, py), last)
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
            break  # inside, at an end, or at a convex vertex (the walk would turn back)
    if walked:
        i = min(nearest_vertex(V, px, py), last)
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
    tx = T[bi, WALL.tx] + bu * (T[bi + 1, WALL.tx] - T[bi, WALL.tx])
    ty = T[bi, WALL.ty] + bu * (T[bi + 1, WALL.ty] - T[bi, WALL.ty])
    norm = math.sqrt(tx * tx + ty * ty)  # not hypot, whose last bit differs between libms
    tx, ty = tx / norm, ty / norm
    return ax + bu * (bx - ax), ay + bu * (by - ay), ty, -tx, bu


@kernel(inline=True)
def tool_contact(
    px: float, py: float, vx: float, vy: float, th3d: float, s3: float, c3: float, w: float, wd: float,
    P: np.ndarray, inputs: np.ndarray, cp: np.ndarray, law: Any, V: np.ndarray, T: np.ndarray,
    hint: np.ndarray, exact: bool, tau: float, obs: np.ndarray,
) -> None:  # fmt: skip
    """Fill ``obs`` (:data:`OBS`) with the contact of the tool's sphere, centre (px, py) [m]
    moving at (vx, vy) [m/s] and turning at θ̇3 [rad/s], its axis at (cos θ3, sin θ3), with the
    wall moved by its oscillators (w = Σ w_j [m], ẇ [m/s]) and by the deputy body's inputs,
    ``tau`` [s] into the period; the normal force from the contact law ``law`` with its parameters ``cp``."""
    r = P[ARM.r]
    dy0, vyw = inputs[INPUTS.shift], inputs[INPUTS.shift_rate]
    dy = dy0 + vyw * tau
    qx, qy, nx, ny, bu = nearest(V, T, px, py - dy, hint, exact)
    qy += dy
    i = hint[0]
    a = WALL.compliance
    for j in range(OSCILLATOR_SLOTS):  # the run WALL_OSCILLATORS, the table's into the observation
        obs[OBS.compliance + j] = T[i, a + j] + bu * (T[i + 1, a + j] - T[i, a + j])
    dist = (px - qx) * nx + (py - qy) * ny - w
    delta = r - dist
    fx = fy = fn = slip = fz = vz = moment = 0.0
    pcy = 0.0
    if delta > 0.0:
        vn = vx * nx + (vy - vyw) * ny - wd
        slot = int(P[ARM.curvature_slot])
        if slot >= 0:  # the law reads the tool's sphere against the wall's curvatures here
            inv_r = 1.0 / r
            cp[slot] = inv_r - (T[i, WALL.km] + bu * (T[i + 1, WALL.km] - T[i, WALL.km]))
            cp[slot + 1] = inv_r - (T[i, WALL.kh] + bu * (T[i + 1, WALL.kh] - T[i, WALL.kh]))
        fn = law(cp, delta, -vn)
        tx, ty = -ny, nx
        # The contact point's sliding: the centre's less the tool's rotation (r θ̇3 along t̂);
        # out of the plane the spindle's surface, less the wall turning with the shell.
        slip = vx * tx + (vy - vyw) * ty - r * th3d
        pcy = py - r * ny
        vz = -inputs[INPUTS.shell_rate] * pcy
        if P[ARM.spindle] > 0.0:
            vz -= P[ARM.spindle] * r * (c3 * ny - s3 * nx)
        root = math.sqrt(slip * slip + vz * vz + P[ARM.v_eps] * P[ARM.v_eps])
        ft = -P[ARM.mu] * fn * slip / root
        fz = -P[ARM.mu] * fn * vz / root
        fx, fy = fn * nx + ft * tx, fn * ny + ft * ty
        moment = -r * ft
    obs[OBS.fn], obs[OBS.delta], obs[OBS.slip], obs[OBS.nx], obs[OBS.ny] = fn, delta, slip, nx, ny
    obs[OBS.px], obs[OBS.py], obs[OBS.fx], obs[OBS.fy], obs[OBS.moment] = px, py, fx, fy, moment
    obs[OBS.slip_z], obs[OBS.force_z], obs[OBS.shell_torque] = vz, fz, -pcy * fz


@kernel(inline=True)
def contact(
    y: np.ndarray, s2: float, c2: float, s3: float, c3: float, P: np.ndarray, inputs: np.ndarray,
    cp: np.ndarray, law: Any, V: np.ndarray, T: np.ndarray, hint: np.ndarray, exact: bool, tau: float,
    obs: np.ndarray,
) -> None:  # fmt: skip
    """Fill ``obs`` (:data:`OBS`) with the contact at the arm's state y (:func:`tool_contact` at
    its tool centre), ``tau`` [s] into the period."""
    th3d = y[Y.theta3_rate]
    w = wd = 0.0
    for j in range(N_WALL):
        w += y[Y.w + j]
        wd += y[Y.w_rate + j]
    d1d, th2d = y[Y.d1_rate], y[Y.theta2_rate]
    l2, l3 = P[ARM.l2], P[ARM.l3]
    px = y[Y.d1] + P[ARM.l1] + l2 * c2 + l3 * c3
    py = l2 * s2 + l3 * s3
    vx = d1d - l2 * s2 * th2d - l3 * s3 * th3d
    vy = l2 * c2 * th2d + l3 * c3 * th3d
    tool_contact(px, py, vx, vy, th3d, s3, c3, w, wd, P, inputs, cp, law, V, T, hint, exact, tau, obs)


@kernel(inline=True)
def rhs(
    y: np.ndarray, u: np.ndarray, P: np.ndarray, inputs: np.ndarray, cp: np.ndarray, law: Any,
    V: np.ndarray, T: np.ndarray, hint: np.ndarray, tau: float, obs: np.ndarray, out: np.ndarray,
) -> None:  # fmt: skip
    """Fill ``out`` with ẏ at state y and motor forces u, ``tau`` [s] into the period."""
    th2, th3 = y[Y.theta2], y[Y.theta3]
    l2, l3 = P[ARM.l2], P[ARM.l3]
    s2, c2, s3, c3 = math.sin(th2), math.cos(th2), math.sin(th3), math.cos(th3)
    contact(y, s2, c2, s3, c3, P, inputs, cp, law, V, T, hint, False, tau, obs)
    fx, fy, fn, moment = obs[OBS.fx], obs[OBS.fy], obs[OBS.fn], obs[OBS.moment]
    # Generalized forces: motors (relative joints) plus Jᵀ F of the contact at the tool's centre,
    # and the friction's moment about the centre on the wrist (θ3 absolute).
    t1 = u[0] + fx
    t2 = u[1] - u[2] + (-l2 * s2) * fx + (l2 * c2) * fy
    t3 = u[2] + (-l3 * s3) * fx + (l3 * c3) * fy + moment
    c = ARM.consts
    m11, m12, m13, m22, m23, m33, h1, h2, h3 = gen.forward_terms_s(
        P[c], P[c + 1], P[c + 2], P[c + 3], P[c + 4], P[c + 5], P[c + 6], P[c + 7], P[c + 8], P[c + 9],
        y[Y.d1], th2, th3, y[Y.d1_rate], y[Y.theta2_rate], y[Y.theta3_rate],
    )  # fmt: skip
    a1, a2, a3 = solve_sym3(m11, m12, m13, m22, m23, m33, t1 - h1, t2 - h2, t3 - h3)
    out[Y.d1], out[Y.theta2], out[Y.theta3] = y[Y.d1_rate], y[Y.theta2_rate], y[Y.theta3_rate]
    out[Y.d1_rate], out[Y.theta2_rate], out[Y.theta3_rate] = a1, a2, a3
    for j in range(N_WALL):  # each wall oscillator, driven by the contact force
        om, wj, wdj = obs[OBS.omega + j], y[Y.w + j], y[Y.w_rate + j]
        out[Y.w + j] = wdj
        out[Y.w_rate + j] = -om * (om * (wj + obs[OBS.compliance + j] * fn) + 2.0 * obs[OBS.zeta + j] * wdj)


@kernel
def observe(
    y: np.ndarray, P: np.ndarray, inputs: np.ndarray, cp: np.ndarray, law: Any, V: np.ndarray,
    T: np.ndarray, hint: np.ndarray, exact: bool, obs: np.ndarray,
) -> None:  # fmt: skip
    """Fill ``obs`` (:data:`OBS`) with the observation at state y, at the period's start."""
    th2, th3 = y[Y.theta2], y[Y.theta3]
    s2, c2, s3, c3 = math.sin(th2), math.cos(th2), math.sin(th3), math.cos(th3)
    contact(y, s2, c2, s3, c3, P, inputs, cp, law, V, T, hint, exact, 0.0, obs)


@kernel(inline=True)
def friction_bound(v: float, fc: float, fs: float, vs: float) -> float:
    """Return the most dry friction [N or N·m] a joint moving at ``v`` can feel:
    F_c + (F_s − F_c) e^(−(v/v_s)²), Coulomb's F_c, the static (breakaway) F_s, the Stribeck
    velocity v_s (the viscous part is the dynamics' c1–c3). At rest it is F_s."""
    x = v / vs
    return fc + (fs - fc) * math.exp(-x * x)


@kernel(inline=True)
def stick_friction(y: np.ndarray, k0: np.ndarray, h: float, P: np.ndarray, fr: np.ndarray) -> None:
    """Fill ``fr`` with each joint's dry friction [N, N·m, N·m] over the next RK4 step ``h`` [s]
    from the arm's state y, and take it out of the step's first stage ``k0`` (its accelerations,
    found without it).

    Time-stepping friction (Moreau, Stewart–Trinkle): the friction is the force that brings the
    joint to rest by the step's end, v + h (a − M⁻¹Eᵀf) = 0, where that force lies within its
    bound (:func:`friction_bound` at the joint's rate: sticking, exactly); else its bound against
    the motion (sliding). The three joints' motions (d1, θ2 and the wrist's relative θ3 − θ2, the
    rows of E) are coupled by the mass matrix M, so the friction is the box-constrained solution
    of A f = (v + h E a)/h, A = E M⁻¹ Eᵀ, by projected Gauss–Seidel (A is positive definite: it
    converges). Held over the step, it is unconditionally stable: no substeps for its stiffness."""
    b0 = friction_bound(y[Y.d1_rate], P[ARM.coulomb], P[ARM.static], P[ARM.stribeck_v])
    b1 = friction_bound(y[Y.theta2_rate], P[ARM.coulomb + 1], P[ARM.static + 1], P[ARM.stribeck_v + 1])
    v2 = y[Y.theta3_rate] - y[Y.theta2_rate]
    b2 = friction_bound(v2, P[ARM.coulomb + 2], P[ARM.static + 2], P[ARM.stribeck_v + 2])
    fr[0], fr[1], fr[2] = 0.0, 0.0, 0.0
    if b0 <= 0.0 and b1 <= 0.0 and b2 <= 0.0:
        return
    c = ARM.consts
    m11, m12, m13, m22, m23, m33, _, _, _ = gen.forward_terms_s(
        P[c], P[c + 1], P[c + 2], P[c + 3], P[c + 4], P[c + 5], P[c + 6], P[c + 7], P[c + 8], P[c + 9],
        y[Y.d1], y[Y.theta2], y[Y.theta3], y[Y.d1_rate], y[Y.theta2_rate], y[Y.theta3_rate],
    )  # fmt: skip
    # M⁻¹ Eᵀ, column by column (E's rows (1, 0, 0), (0, 1, 0), (0, −1, 1)); A = E M⁻¹ Eᵀ.
    p0, p1, p2 = solve_sym3(m11, m12, m13, m22, m23, m33, 1.0, 0.0, 0.0)
    q0, q1, q2 = solve_sym3(m11, m12, m13, m22, m23, m33, 0.0, 1.0, 0.0)
    s0, s1, s2 = solve_sym3(m11, m12, m13, m22, m23, m33, 0.0, -1.0, 1.0)
    a00, a01, a02 = p0, q0, s0
    a11, a12 = q1, s1
    a22 = s2 - s1
    # The joints' rates at the step's end without friction, over h: the right-hand side.
    a_rel2 = k0[Y.theta3_rate] - k0[Y.theta2_rate]
    r0 = (y[Y.d1_rate] + h * k0[Y.d1_rate]) / h
    r1 = (y[Y.theta2_rate] + h * k0[Y.theta2_rate]) / h
    r2 = (v2 + h * a_rel2) / h
    f0 = f1 = f2 = 0.0
    for _ in range(100):
        g0 = min(max(f0 + (r0 - a00 * f0 - a01 * f1 - a02 * f2) / a00, -b0), b0)
        g1 = min(max(f1 + (r1 - a01 * g0 - a11 * f1 - a12 * f2) / a11, -b1), b1)
        g2 = min(max(f2 + (r2 - a02 * g0 - a12 * g1 - a22 * f2) / a22, -b2), b2)
        change = abs(g0 - f0) + abs(g1 - f1) + abs(g2 - f2)
        f0, f1, f2 = g0, g1, g2
        if change <= 1e-13 * (1.0 + b0 + b1 + b2):
            break
    fr[0], fr[1], fr[2] = f0, f1, f2
    # The first stage's accelerations with the friction: less M⁻¹ Eᵀ f.
    k0[Y.d1_rate] -= p0 * f0 + q0 * f1 + s0 * f2
    k0[Y.theta2_rate] -= p1 * f0 + q1 * f1 + s1 * f2
    k0[Y.theta3_rate] -= p2 * f0 + q2 * f1 + s2 * f2


@kernel(inline=True)
def delivered(
    P: np.ndarray, inputs: np.ndarray, u: np.ndarray, y: np.ndarray, tau: float, fr: np.ndarray,
    out: np.ndarray,
) -> None:  # fmt: skip
    """Fill ``out`` with the motor forces (F1, u2, u3) the actuators deliver ``tau`` [s] into the
    period at the arm's state y under the command u (held): u itself where they are ideal, else
    each current loop's first-order lag from the period's start, e^(−ω tau), its ripple
    (1 + r sin(k q)) and less its joint's friction ``fr`` (the wrist's on its relative joint;
    :func:`stick_friction`)."""
    if P[ARM.actuated] == 0.0:
        out[0], out[1], out[2] = u[0], u[1], u[2]
        return
    for n in range(3):
        f = _lagged(P, inputs, u, n, tau)
        qn = y[Y.theta3] - y[Y.theta2] if n == 2 else y[n]
        f *= 1.0 + P[ARM.ripple + n] * math.sin(P[ARM.ripple_k + n] * qn)
        out[n] = f - fr[n]


@kernel(inline=True)
def _lagged(P: np.ndarray, inputs: np.ndarray, u: np.ndarray, n: int, tau: float) -> float:
    """Return motor n's delivered force ``tau`` [s] into the period: its current loop's
    first-order lag, u + (τ₀ − u) e^(−ω tau), from the force delivered at the period's start τ₀
    (the command itself before the first period; ω = 0: no lag)."""
    w = P[ARM.torque_rate + n]
    start = inputs[INPUTS.torque + n] if inputs[INPUTS.torque_set] != 0.0 else u[n]
    return float(u[n] if w <= 0.0 else u[n] + (start - u[n]) * math.exp(-w * tau))


@kernel(inline=True)
def _end_period(P: np.ndarray, inputs: np.ndarray, u: np.ndarray, dt: float) -> None:
    """Carry the current loops' delivered forces to the next period's start."""
    if P[ARM.actuated] == 0.0:
        return
    for n in range(3):
        inputs[INPUTS.torque + n] = _lagged(P, inputs, u, n, dt)
    inputs[INPUTS.torque_set] = 1.0


@kernel
def advance(
    y: np.ndarray, u: np.ndarray, dt: float, substeps: int, P: np.ndarray, inputs: np.ndarray,
    cp: np.ndarray, law: Any, V: np.ndarray, T: np.ndarray, hint: np.ndarray, W: np.ndarray,
    obs: np.ndarray,
) -> None:  # fmt: skip
    """Advance y in place by ``dt`` [s] of RK4 in ``substeps`` steps, u held; W (WORK_ROWS × N_Y)
    and ``obs`` are its scratch. (The four stages written out, each its own inlined right-hand
    side: a period takes 1.9 µs against 2.9 µs as a loop over the stages, benchmarks/bench_plant.py.)"""
    if P[ARM.actuated] != 0.0:
        _advance_driven(y, u, dt, substeps, P, inputs, cp, law, V, T, hint, W, obs)
        return
    h = dt / substeps
    tmp, k0, k1, k2, k3 = W[4], W[0], W[1], W[2], W[3]
    for i in range(substeps):
        t0 = i * h
        for n in range(N_Y):
            tmp[n] = y[n]
        rhs(tmp, u, P, inputs, cp, law, V, T, hint, t0, obs, k0)
        for n in range(N_Y):
            tmp[n] = y[n] + 0.5 * h * k0[n]
        rhs(tmp, u, P, inputs, cp, law, V, T, hint, t0 + 0.5 * h, obs, k1)
        for n in range(N_Y):
            tmp[n] = y[n] + 0.5 * h * k1[n]
        rhs(tmp, u, P, inputs, cp, law, V, T, hint, t0 + 0.5 * h, obs, k2)
        for n in range(N_Y):
            tmp[n] = y[n] + h * k2[n]
        rhs(tmp, u, P, inputs, cp, law, V, T, hint, t0 + h, obs, k3)
        for n in range(N_Y):
            y[n] = y[n] + (h / 6.0) * (k0[n] + 2.0 * k1[n] + 2.0 * k2[n] + k3[n])


@kernel
def _advance_driven(
    y: np.ndarray, u: np.ndarray, dt: float, substeps: int, P: np.ndarray, inputs: np.ndarray,
    cp: np.ndarray, law: Any, V: np.ndarray, T: np.ndarray, hint: np.ndarray, W: np.ndarray,
    obs: np.ndarray,
) -> None:  # fmt: skip
    """:func:`advance` with real drives: each stage's motor forces as :func:`delivered` gives
    them (W's row 5), the joints' friction found from each step's first stage
    (:func:`stick_friction`, W's row 6) and held over it, the current loops carried to the next
    period. (A kernel of its own, so
    that the ideal cell's period keeps its speed; its stages a loop, so that it compiles once.)"""
    h = dt / substeps
    tmp, ue, fr = W[4], W[5], W[6]
    for i in range(substeps):
        t0 = i * h
        for stage in range(4):  # one right-hand side, inlined once (compiled once: the rare case)
            w = 0.0 if stage == 0 else (h if stage == 3 else 0.5 * h)
            for n in range(N_Y):
                tmp[n] = y[n] if stage == 0 else y[n] + w * W[stage - 1, n]
            if stage == 0:
                fr[0], fr[1], fr[2] = 0.0, 0.0, 0.0
            delivered(P, inputs, u, tmp, t0 + w, fr, ue)
            rhs(tmp, ue, P, inputs, cp, law, V, T, hint, t0 + w, obs, W[stage])
            if stage == 0:  # the joints' friction for this step, from its first stage
                stick_friction(y, W[0], h, P, fr)
        for n in range(N_Y):
            y[n] = y[n] + (h / 6.0) * (W[0, n] + 2.0 * W[1, n] + 2.0 * W[2, n] + W[3, n])
    _end_period(P, inputs, u, dt)


def plant_state(
    q: npt.ArrayLike, qd: npt.ArrayLike = (0.0, 0.0, 0.0), w: float = 0.0, w_rate: float = 0.0
) -> Array:
    """Return the plant's state (:data:`Y`) at joints q, rates qd, with the wall moved by w [m] at
    ẇ [m/s] in its first oscillator (the constant ``[wall_mode]``'s one), the others at rest."""
    qq, rr = np.asarray(q, dtype=np.float64), np.asarray(qd, dtype=np.float64)
    return new(
        Y, d1=qq[0], theta2=qq[1], theta3=qq[2], d1_rate=rr[0], theta2_rate=rr[1], theta3_rate=rr[2],
        w=[w] + [0.0] * (N_WALL - 1), w_rate=[w_rate] + [0.0] * (N_WALL - 1),
    )  # fmt: skip


def wall_curvatures(surface: Surface) -> tuple[Array, Array]:
    """Return the wall's principal curvatures at each vertex [1/m], positive where the wall is
    concave toward the tool (on the tangent's right): along the meridian, −dγ/ds (central
    differences of the tangent's angle); about the x axis (the surface of revolution's hoop),
    t_x / y, the normal's part toward the axis over the radius (the meridian's on the axis)."""
    t = surface.tangents
    gamma = np.unwrap(np.arctan2(t[:, 1], t[:, 0]))
    s = surface.s
    km = -np.gradient(gamma, s) if s.size > 2 else np.zeros(s.size)
    y = surface.vertices[:, 1]
    scale = max(float(np.max(np.abs(y))), 1e-9)
    on_axis = np.abs(y) <= 1e-6 * scale
    kh = np.where(on_axis, km, t[:, 0] / np.where(on_axis, 1.0, y))
    return km, kh


def wall_table(surface: Surface, wall: WallModeParams | WallModes) -> Array:
    """Return the wall's table (:data:`WALL`, a row per vertex of ``surface``): its tangents and
    curvatures, and the wall's oscillators: ``wall`` is one constant mode, or the oscillators at
    each vertex (the shell's, :func:`polishbot.sim.job.wall.wall_modes`)."""
    n = surface.vertices.shape[0]
    modes = wall.modes(n) if isinstance(wall, WallModeParams) else wall
    if modes.hz.shape != (n,):
        raise ValueError(f"the wall's modes are given at {modes.hz.shape[0]} vertices, not the wall's {n}")
    T = np.zeros((n, spec(WALL).size))
    T[:, WALL.tx], T[:, WALL.ty] = surface.tangents[:, 0], surface.tangents[:, 1]
    T[:, WALL.km], T[:, WALL.kh] = wall_curvatures(surface)
    T[:, WALL.compliance : WALL.compliance + N_WALL] = modes.compliance
    T[:, WALL.omega : WALL.omega + N_WALL] = modes.omega
    T[:, WALL.zeta : WALL.zeta + N_WALL] = modes.zeta
    T[:, WALL.hz] = modes.hz
    return T


def contact_at(
    surface: Surface,
    centre: tuple[float, float],
    velocity: tuple[float, float],
    radius: float,
    contact: ContactParams | None = None,
    wall_offset: float = 0.0,
    wall_velocity: float = 0.0,
    tool_rate: float = 0.0,
    tool_angle: float | None = None,
    spindle: float = 0.0,
    shell_rate: float = 0.0,
    wall_shift: tuple[float, float] = (0.0, 0.0),
    compiled: bool = False,
) -> dict[str, Any]:
    """Return the contact (:data:`OBS`'s fields by name, the wall's oscillators' as arrays) of a
    tool's sphere of ``radius`` [m], centre [m] and velocity [m/s], with ``surface``
    (:func:`tool_contact`, the plant's own kernel; in the interpreter unless ``compiled``).
    ``wall_offset`` w [m] and ``wall_velocity`` ẇ [m/s] move the wall along its normal (the
    flexible mode; positive into the free side); ``tool_rate`` θ̇3 [rad/s] turns the tool about
    its centre; ``tool_angle`` θ3 [rad] is its axis's direction and ``spindle`` ω_s [rad/s] its
    spin about it (None angle: along −n̂, where the spin slides nothing); ``shell_rate`` φ̇
    [rad/s] turns the shell about x; ``wall_shift`` (Δy [m], its rate [m/s]) moves the whole wall
    along y (the runout)."""
    c = contact or ContactParams()
    law = plugins.contact_law(c.law)
    P = new(
        ARM,
        r=radius,
        mu=c.friction,
        v_eps=c.slip_velocity,
        spindle=spindle if tool_angle is not None else 0.0,
        curvature_slot=float(law.curvature_slot),
    )
    inputs = new(INPUTS, shell_rate=shell_rate, shift=wall_shift[0], shift_rate=wall_shift[1])
    cp = np.ascontiguousarray(law.build(c), dtype=np.float64)
    V = np.ascontiguousarray(surface.vertices, dtype=np.float64)
    T = wall_table(surface, WallModeParams())
    angle = 0.0 if tool_angle is None else float(tool_angle)
    obs = new(OBS)
    call(
        tool_contact, float(centre[0]), float(centre[1]), float(velocity[0]), float(velocity[1]),
        float(tool_rate), math.sin(angle), math.cos(angle), float(wall_offset), float(wall_velocity), P,
        inputs, cp, Fn(plugins.CONTACT_FORCE, law.force), V, T, np.array([-1], dtype=np.int64), True, 0.0,
        obs, compiled=compiled,
    )  # fmt: skip
    return {
        k: float(v) if np.ndim(v) == 0 else np.asarray(v, dtype=np.float64)
        for k, v in unpack(OBS, obs).items()
    }


class ArmPlant:
    """The arm on its wall, stepped by RK4 (:func:`advance`) and observed (:func:`observe`),
    compiled or (``compiled=False``) in the interpreter: the same kernels the loop runs.

    ``inputs`` (:data:`INPUTS`) holds the deputy body's inputs for the next step; ``obs`` the
    last observation (:data:`OBS`)."""

    def __init__(
        self,
        robot: RobotParams,
        surface: Surface,
        contact: ContactParams | None = None,
        wall_mode: WallModeParams | None = None,
        spindle_rpm: float = 0.0,
        compiled: bool = True,
        actuators: ActuatorsConfig | None = None,
        wall_modes: WallModes | None = None,
    ) -> None:
        self.robot = robot
        self.surface = surface
        self.contact = contact or ContactParams()
        self.wall_mode = wall_mode or WallModeParams()
        #: The tool's spin about its axis ω_s [rad/s] (``[tool] spindle_rpm``).
        self.spindle = float(spindle_rpm) * 2.0 * math.pi / 60.0
        self.compiled = compiled
        self.law = plugins.contact_law(self.contact.law)
        #: The actuators as built (``[actuators]``; None: ideal torque sources, no joint friction).
        self.actuators = actuators
        drives: dict[str, Any] = {}
        if actuators is not None and not actuators.ideal_drives:
            a = actuators
            drives = {
                "actuated": 1.0,
                "torque_rate": [2.0 * math.pi * f for f in a.torque_bandwidth_Hz],
                "ripple": list(a.torque_ripple),
                "ripple_k": [2.0 * math.pi / p if p > 0.0 else 0.0 for p in a.ripple_period],
                "coulomb": list(a.coulomb_friction),
                "static": list(a.static_friction),
                "stribeck_v": list(a.stribeck_velocity),
            }
        self.params = new(
            ARM, l1=robot.l1, l2=robot.l2, l3=robot.l3, r=robot.r, mu=self.contact.friction,
            v_eps=self.contact.slip_velocity, spindle=self.spindle, consts=robot.dynamics_constants, **drives,
        )  # fmt: skip
        self.law_params = np.ascontiguousarray(self.law.build(self.contact), dtype=np.float64)
        self.params[ARM.curvature_slot] = float(self.law.curvature_slot)
        self.inputs = new(INPUTS)
        self.vertices = np.ascontiguousarray(surface.vertices, dtype=np.float64)
        #: The wall's table (:data:`WALL`): its tangents and its oscillators at every vertex,
        #: the shell's (``wall_modes``) or ``wall_mode``'s.
        self.tangents = wall_table(surface, self.wall_mode if wall_modes is None else wall_modes)
        slot = self.law.curvature_slot
        if slot >= 0:  # before the first contact (the depth of the first bite): the first vertex's
            self.law_params[slot] = 1.0 / robot.r - self.tangents[0, WALL.km]
            self.law_params[slot + 1] = 1.0 / robot.r - self.tangents[0, WALL.kh]
        self.hint = np.array([-1], dtype=np.int64)
        self.resync = resync_every(self.vertices, self.tangents, robot.r)
        self.obs = new(OBS)
        self.observed = -1
        self._work = np.empty((WORK_ROWS, N_Y))
        self._scratch = new(OBS)
        # The kernels, their compiled entries found at the first call (on arguments of fixed types).
        self._observe, self._advance, self._rhs = (Bound(f, compiled) for f in (observe, advance, rhs))

    def depth(self, force: float) -> float:
        """Return the contact law's penetration holding ``force`` [N] at rest [m]."""
        return float(self.law.depth(self.law_params, float(force)))

    def _fn(self) -> Fn:
        return Fn(plugins.CONTACT_FORCE, self.law.force)

    @staticmethod
    def _state(y: Any) -> Array:
        arr = np.ascontiguousarray(y, dtype=np.float64)
        if arr.shape != (N_Y,):
            raise ValueError(f"the plant's state has {N_Y} entries, not {arr.size}")
        return arr.copy()

    def observe(self, y: Any) -> tuple[float, float, float, float, float]:
        """Return (F_n [N], n̂_x, n̂_y, tool centre x, y [m]) at state y; ``obs`` then holds the
        whole observation. Every ``resync`` calls (:func:`resync_every`) the nearest point is
        searched afresh."""
        self.observed += 1
        exact = self.observed % self.resync == 0
        self._observe(
            self._state(y), self.params, self.inputs, self.law_params, self._fn(), self.vertices,
            self.tangents, self.hint, exact, self.obs,
        )  # fmt: skip
        o = self.obs
        return float(o[OBS.fn]), float(o[OBS.nx]), float(o[OBS.ny]), float(o[OBS.px]), float(o[OBS.py])

    def outputs(self, y: Any) -> dict[str, Any]:
        """Return the observation at state y by field (:data:`OBS`; the wall's oscillators' fields
        arrays of :data:`~polishbot.sim.plant.wall.N_WALL`), the walk's state kept."""
        hint = self.hint.copy()
        obs = new(OBS)
        self._observe(
            self._state(y), self.params, self.inputs, self.law_params, self._fn(), self.vertices,
            self.tangents, hint, True, obs,
        )  # fmt: skip
        return unpack(OBS, obs)

    def derivative(self, y: Any, u: Any, tau: float = 0.0) -> Array:
        """Return ẏ at state y under the motor forces u, ``tau`` [s] into the period (:func:`rhs`,
        the right-hand side RK4 integrates: for another integrator, as the tests' DOP853)."""
        uu = np.ascontiguousarray(u, dtype=np.float64)
        if uu.shape != (3,):
            raise ValueError(f"the motor forces are 3, not {uu.size}")
        out = np.empty(N_Y)
        self._rhs(
            self._state(y), uu.copy(), self.params, self.inputs, self.law_params, self._fn(),
            self.vertices, self.tangents, self.hint.copy(), float(tau), new(OBS), out,
        )  # fmt: skip
        return out

    def step(self, y: Any, u: Any, dt: float, substeps: int = 4) -> Array:
        """Return the state after ``dt`` seconds of RK4 in ``substeps`` equal steps, u held;
        raise :class:`IntegrationError` if it turns non-finite."""
        if not (isinstance(substeps, int) and substeps >= 1) or not (math.isfinite(dt) and dt > 0.0):
            raise ValueError(
                f"dt = {dt!r} must be finite and > 0 and substeps = {substeps!r} an integer >= 1"
            )
        state = self._state(y)
        uu = np.ascontiguousarray(u, dtype=np.float64)
        if uu.shape != (3,):
            raise ValueError(f"the motor forces are 3, not {uu.size}")
        self._advance(
            state, uu.copy(), float(dt), int(substeps), self.params, self.inputs, self.law_params,
            self._fn(), self.vertices, self.tangents, self.hint, self._work, self._scratch,
        )  # fmt: skip
        if not np.isfinite(state).all():
            raise non_finite(dt / substeps)
        return state

    def energy(self, y: Any) -> float:
        """Return the mechanical energy: arm K + P, the contact's spring ½kδ² (the linear law's),
        the wall's oscillators' ½ w_j²/a_j + ½ ẇ_j²/(a_j ω_j²) [J]."""
        yy = self._state(y)
        q, qd = yy[0:3], yy[3:6]
        e = float(kinetic_energy(self.robot, q, qd)) + float(potential_energy(self.robot, q))
        delta = self.outputs(yy)["delta"]
        if delta > 0:
            e += 0.5 * self.contact.stiffness * delta * delta
        out = self.outputs(yy)
        for j in range(N_WALL):
            a, om = float(out["compliance"][j]), float(out["omega"][j])
            if a > 0.0:
                w, wd = float(yy[Y.w + j]), float(yy[Y.w_rate + j])
                e += 0.5 * w * w / a + 0.5 * wd * wd / (a * om * om)
        return e
