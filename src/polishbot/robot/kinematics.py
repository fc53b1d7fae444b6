"""Kinematics of the d1-θ2-θ3 arm and its spherical polishing tool.

Geometry (the paper's chain, eqs. (2)-(4), with θ2 and θ3 absolute angles from the x axis)::

    r1 = (d1 + l1, 0)                        forearm joint (end of the big arm)
    r2 = r1 + l2 (cos θ2, sin θ2)            wrist joint
    r3 = r2 + l3 (cos θ3, sin θ3)            tool centre: centre of the tool's sphere, radius r

The wrist is the tool's axis: â = (cos θ3, sin θ3) points from the wrist joint toward the wall.

Surface convention: the wall's tangent t̂ = (cos γ, sin γ) is taken in the direction of travel,
with the tool on its right-hand side, so that the normal into the free side (toward the tool)
is n̂ = (sin γ, −cos γ). On the shell's inner wall above the axis (travelled in +x), n̂ points
down toward the axis. A sphere touching the wall at p has its centre at p + r n̂; the contact
point is therefore ``r3 − r n̂`` whatever the tool's tilt.

The tool angle β is the angle from the surface tangent to the tool axis such that β = π/2 puts
the axis along −n̂ (normal to the wall): θ3 = γ + π − β. The paper's ψ = γ + π/2 − β is then
ψ = θ3 − π/2, the axis's tilt from the y axis.

This differs from the paper's eq. (1) on purpose (ERRATA item 7): eq. (1) writes θ3 = θ2 − ψ
(a relative angle, while eqs. (2)-(13) need θ3 absolute), its terms l2(1 − cos θ2) and
l3(1 − cos ψ) describe a mirrored arm with d1 zeroed at the stretched pose, and its tool term
turns by 2ψ relative to the wrist. Fed back into the chain (2)-(4) its outputs miss the target
by up to metres; here FK and IK are exact inverses (tested to 1e-12).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np

from polishbot.errors import ParameterError, PolishbotError
from polishbot.kernels import kernel
from polishbot.layout import Field, layout, new
from polishbot.robot._state import Array, split
from polishbot.robot.params import RobotParams

__all__ = [
    "ForwardKinematics",
    "UnreachableError",
    "contact_point",
    "forward_kinematics",
    "inverse_kinematics",
    "inverse_kinematics_s",
    "jacobian",
    "jacobian_dot",
    "singularity_measure",
    "surface_normal",
    "tool_angle_beta",
]

Elbow = Literal["forward", "backward"]

#: Tolerance [rad or m] within which a joint bound still counts as reached.
RANGE_TOL = 1e-12


class UnreachableError(PolishbotError, ValueError):
    """A target the arm cannot reach; the message says which condition fails.

    Attributes
    ----------
    condition:
        ``"sin_theta2"`` (|sin θ2| > 1), ``"d1_stroke"``, ``"theta2_range"`` or ``"theta3_range"``.
    index:
        Index of the first failing target in a batch, or None for a single target.
    """

    def __init__(self, condition: str, message: str, index: int | None = None) -> None:
        self.condition = condition
        self.index = index
        where = f" (target {index})" if index is not None else ""
        super().__init__(f"unreachable{where}: {message}")


@dataclass(frozen=True)
class ForwardKinematics:
    """Points of the arm for one state (shape (2,)) or a batch (shape (N, 2)), SI.

    Attributes
    ----------
    forearm_joint, wrist_joint, tool_centre : ndarray
        r1, r2, r3 of eqs. (2)-(4) [m].
    tool_tip : ndarray
        r3 + r â, the point of the tool sphere on its axis [m]; the contact point when the
        tool is normal to the wall.
    tool_axis_angle : float or ndarray
        θ3, the direction of the tool axis from the x axis [rad].
    """

    forearm_joint: Array
    wrist_joint: Array
    tool_centre: Array
    tool_tip: Array
    tool_axis_angle: Array | float


def forward_kinematics(params: RobotParams, q: Any) -> ForwardKinematics:
    """Return the link ends, tool centre, tool tip and tool axis angle for q.

    Parameters
    ----------
    q : array_like, shape (3,) or (N, 3)
        (d1 [m], θ2 [rad], θ3 [rad]), θ2 and θ3 absolute.
    """
    split("q", q)
    qa = np.asarray(q, dtype=np.float64)
    d1, th2, th3 = qa[..., 0], qa[..., 1], qa[..., 2]
    p = params
    x1 = d1 + p.l1
    r1 = np.stack([x1, np.zeros_like(x1)], axis=-1)
    r2 = r1 + p.l2 * np.stack([np.cos(th2), np.sin(th2)], axis=-1)
    axis = np.stack([np.cos(th3), np.sin(th3)], axis=-1)
    r3 = r2 + p.l3 * axis
    angle: Array | float = th3 if qa.ndim == 2 else float(th3)
    return ForwardKinematics(r1, r2, r3, r3 + p.r * axis, angle)


def surface_normal(gamma: Any) -> Array:
    """Return n̂ = (sin γ, −cos γ), the wall's unit normal into the tool's side, shape (..., 2).

    ``gamma`` [rad] is the tangent's angle from the x axis, the tangent pointing along travel.
    """
    g = np.asarray(gamma, dtype=np.float64)
    return np.stack([np.sin(g), -np.cos(g)], axis=-1)


def contact_point(params: RobotParams, q: Any, gamma: Any) -> Array:
    """Return the point where the tool's sphere touches a wall of tangent angle γ [m].

    The sphere's point farthest along −n̂: r3 − r n̂(γ).
    """
    fk = forward_kinematics(params, q)
    return fk.tool_centre - params.r * surface_normal(gamma)


def tool_angle_beta(q: Any, gamma: Any) -> Array | float:
    """Return β = γ + π − θ3 wrapped to (−π, π] [rad]: π/2 means the tool is normal to the wall."""
    qa = np.asarray(q, dtype=np.float64)
    beta = np.asarray(gamma, dtype=np.float64) + math.pi - qa[..., 2]
    wrapped = math.pi - np.mod(math.pi - beta, 2.0 * math.pi)
    return float(wrapped) if np.ndim(wrapped) == 0 else wrapped


def _into_range(angle: Array, lo: float, hi: float, ref: Array | float | None) -> Array:
    """Shift ``angle`` by the multiple of 2π that brings it nearest ``ref`` (default: the middle
    of [lo, hi]), then by ±2π more if that lands outside [lo, hi] and the shift lands inside."""
    centre = 0.5 * (lo + hi) if ref is None else ref
    shifted = angle + 2.0 * math.pi * np.round((centre - angle) / (2.0 * math.pi))
    for step in (2.0 * math.pi, -2.0 * math.pi):
        alt = shifted + step
        outside = (shifted < lo - RANGE_TOL) | (shifted > hi + RANGE_TOL)
        inside = (alt >= lo - RANGE_TOL) & (alt <= hi + RANGE_TOL)
        shifted = np.where(outside & inside, alt, shifted)
    return shifted


def _first(mask: Array) -> int:
    return int(np.flatnonzero(mask)[0])


def inverse_kinematics(
    params: RobotParams,
    x: Any,
    y: Any,
    gamma: Any,
    beta: Any = math.pi / 2,
    elbow: Elbow = "forward",
    q_ref: Any = None,
) -> Array:
    """Return q = (d1, θ2, θ3) that puts the tool on the wall at (x, y), tilted by β.

    Parameters
    ----------
    params : RobotParams
        The arm, with its joint ranges.
    x, y : float or array_like
        Contact point on the wall [m].
    gamma : float or array_like
        Angle of the wall's tangent from the x axis [rad] (tangent along travel, tool on its
        right; see the module docstring).
    beta : float or array_like
        Angle from the tangent to the tool axis [rad]; π/2 (default) is normal to the wall.
        ψ = γ + π/2 − β is the paper's angle.
    elbow : {"forward", "backward"}
        Branch: "forward" takes cos θ2 >= 0 (the forearm leans toward +x), "backward" cos θ2 <= 0.
    q_ref : array_like, shape (3,) or (N, 3), optional
        Joint coordinates to stay near (e.g. the previous sample's): θ2 and θ3 are chosen among
        their 2π-equivalents nearest to it. Default: nearest the middle of each joint's range.

    Returns
    -------
    ndarray, shape (3,) or (N, 3)
        Joint coordinates [m, rad, rad], θ2 and θ3 shifted by multiples of 2π into their ranges
        (see ``q_ref``).

    Raises
    ------
    UnreachableError
        If |sin θ2| > 1 (the wall is beyond the forearm's reach), d1 is outside its stroke, or
        θ2 or θ3 is outside its range; the message names the condition and the values.
    ParameterError
        If an input is NaN or infinite, or ``elbow`` is not one of the two branches.
    """
    if elbow not in ("forward", "backward"):
        raise ParameterError("elbow", elbow, "must be 'forward' or 'backward'")
    xa, ya, ga, ba = np.broadcast_arrays(*(np.asarray(v, dtype=np.float64) for v in (x, y, gamma, beta)))
    for name, v in (("x", xa), ("y", ya), ("gamma", ga), ("beta", ba)):
        if not np.isfinite(v).all():
            raise ParameterError(name, v.tolist() if v.size < 8 else "array", "must be finite")
    batched = xa.ndim > 0
    p = params
    n = surface_normal(ga)
    cx = xa + p.r * n[..., 0]
    cy = ya + p.r * n[..., 1]
    th3 = ga + math.pi - ba
    wx = cx - p.l3 * np.cos(th3)
    wy = cy - p.l3 * np.sin(th3)
    s2 = wy / p.l2
    bad = np.abs(s2) > 1.0 + 1e-15
    if bad.any():
        i = _first(np.atleast_1d(bad))
        raise UnreachableError(
            "sin_theta2",
            f"|sin θ2| = {float(np.atleast_1d(np.abs(s2))[i]):.6g} > 1: "
            "the wrist joint would be at "
            f"y = {float(np.atleast_1d(wy)[i]):.6g} m, beyond the forearm's length l2 = {p.l2} m",
            i if batched else None,
        )
    base = np.arcsin(np.clip(s2, -1.0, 1.0))
    th2 = base if elbow == "forward" else math.pi - base
    ref = None if q_ref is None else np.asarray(q_ref, dtype=np.float64)
    th2 = _into_range(th2, *p.theta2_range, None if ref is None else ref[..., 1])
    th3 = _into_range(th3, *p.theta3_range, None if ref is None else ref[..., 2])
    d1 = wx - p.l1 - p.l2 * np.cos(th2)
    checks = (
        ("d1_stroke", "d1", d1, p.d1_range, "m"),
        ("theta2_range", "θ2", th2, p.theta2_range, "rad"),
        ("theta3_range", "θ3", th3, p.theta3_range, "rad"),
    )
    for condition, label, value, (lo, hi), unit in checks:
        out = (value < lo - RANGE_TOL) | (value > hi + RANGE_TOL)
        if out.any():
            i = _first(np.atleast_1d(out))
            found = float(np.atleast_1d(value)[i])
            raise UnreachableError(
                condition,
                f"{label} = {found:.6g} {unit} is outside its range [{lo:.6g}, {hi:.6g}] {unit}",
                i if batched else None,
            )
    return np.stack([d1, th2, th3], axis=-1)


@kernel
def _into_range_s(angle: float, lo: float, hi: float, ref: float) -> float:
    """:func:`_into_range` for one angle (plain floats)."""
    two_pi = 2.0 * math.pi
    shifted = angle + two_pi * round((ref - angle) / two_pi)
    for step in (two_pi, -two_pi):
        if shifted < lo - RANGE_TOL or shifted > hi + RANGE_TOL:
            alt = shifted + step
            if lo - RANGE_TOL <= alt <= hi + RANGE_TOL:
                shifted = alt
    return shifted


def inverse_kinematics_s(
    params: RobotParams, x: float, y: float, gamma: float, ref2: float, ref3: float, beta: float = math.pi / 2
) -> tuple[float, float, float]:
    """Return :func:`inverse_kinematics` of one target on the forward elbow, θ2 and θ3 nearest
    (ref2, ref3), in plain floats (about 20 times faster; for the control loop).

    Same arguments and units as :func:`inverse_kinematics`; a target it cannot reach, or a
    non-finite input, is handed to it, so that the same errors are raised.
    """
    ok, d1, th2, th3 = ik_core(ik_geometry(params), x, y, gamma, ref2, ref3, beta)
    if ok:
        return d1, th2, th3
    q = inverse_kinematics(params, x, y, gamma, beta, q_ref=np.array([0.0, ref2, ref3]))
    return float(q[0]), float(q[1]), float(q[2])


#: What :func:`ik_core` needs of the arm, by name.
IK_GEOMETRY = layout(
    "inverse kinematics geometry",
    Field("r", "m", "the tool's radius"),
    Field("l1", "m", "the big arm's length"),
    Field("l2", "m", "the forearm's length"),
    Field("l3", "m", "the wrist's length"),
    Field("d1_range", "m", "d1's range (low, high)", length=2),
    Field("theta2_range", "rad", "θ2's range (low, high)", length=2),
    Field("theta3_range", "rad", "θ3's range (low, high)", length=2),
)


def ik_geometry(params: RobotParams) -> Array:
    """Return what :func:`ik_core` needs of the arm (:data:`IK_GEOMETRY`)."""
    p = params
    return new(
        IK_GEOMETRY, r=p.r, l1=p.l1, l2=p.l2, l3=p.l3, d1_range=p.d1_range, theta2_range=p.theta2_range,
        theta3_range=p.theta3_range,
    )  # fmt: skip


@kernel
def ik_core(
    geo: Any, x: float, y: float, gamma: float, ref2: float, ref3: float, beta: float
) -> tuple[bool, float, float, float]:
    """Return (reached, d1, θ2, θ3): :func:`inverse_kinematics_s`'s arithmetic on plain floats,
    ``geo`` being :func:`ik_geometry`'s. Not reached (False, and zeros) where the wrist is out
    of the forearm's reach, a joint out of its range, or an input not finite."""
    G = IK_GEOMETRY
    r, l1, l2, l3 = geo[G.r], geo[G.l1], geo[G.l2], geo[G.l3]
    lo1, hi1 = geo[G.d1_range], geo[G.d1_range + 1]
    lo2, hi2 = geo[G.theta2_range], geo[G.theta2_range + 1]
    lo3, hi3 = geo[G.theta3_range], geo[G.theta3_range + 1]
    cx = x + r * math.sin(gamma)
    cy = y - r * math.cos(gamma)
    th3 = gamma + math.pi - beta
    wx = cx - l3 * math.cos(th3)
    wy = cy - l3 * math.sin(th3)
    s2 = wy / l2
    if abs(s2) <= 1.0:  # False for NaN too
        th2 = _into_range_s(math.asin(s2), lo2, hi2, ref2)
        th3 = _into_range_s(th3, lo3, hi3, ref3)
        d1 = wx - l1 - l2 * math.cos(th2)
        if (
            lo1 - RANGE_TOL <= d1 <= hi1 + RANGE_TOL
            and lo2 - RANGE_TOL <= th2 <= hi2 + RANGE_TOL
            and lo3 - RANGE_TOL <= th3 <= hi3 + RANGE_TOL
        ):
            return True, d1, th2, th3
    return False, 0.0, 0.0, 0.0


def jacobian(params: RobotParams, q: Any) -> Array:
    """Return J(q), shape (3, 3) or (N, 3, 3): (ẋ_c, ẏ_c, θ̇3) = J q̇ for the tool centre r3.

    The contact point on a wall of fixed γ moves with the tool centre, so J is also its
    Jacobian. Units: rows [m/s, m/s, rad/s] per (m/s, rad/s, rad/s).
    """
    batched, d1, th2, th3 = split("q", q)
    p = params
    s2, c2, s3, c3 = np.sin(th2), np.cos(th2), np.sin(th3), np.cos(th3)
    j = np.zeros((len(d1), 3, 3) if batched else (3, 3))
    j[..., 0, 0] = 1.0
    j[..., 0, 1] = -p.l2 * s2
    j[..., 0, 2] = -p.l3 * s3
    j[..., 1, 1] = p.l2 * c2
    j[..., 1, 2] = p.l3 * c3
    j[..., 2, 2] = 1.0
    return j


def jacobian_dot(params: RobotParams, q: Any, qd: Any) -> Array:
    """Return J̇(q, q̇), the time derivative of :func:`jacobian`, shape (3, 3) or (N, 3, 3)."""
    batched, d1, th2, th3 = split("q", q)
    _, _, w2, w3 = split("qd", qd)
    p = params
    jd = np.zeros((len(d1), 3, 3) if batched else (3, 3))
    jd[..., 0, 1] = -p.l2 * np.cos(th2) * w2
    jd[..., 0, 2] = -p.l3 * np.cos(th3) * w3
    jd[..., 1, 1] = -p.l2 * np.sin(th2) * w2
    jd[..., 1, 2] = -p.l3 * np.sin(th3) * w3
    return jd


def singularity_measure(params: RobotParams, q: Any) -> Array | float:
    """Return |det J| / l2 = |cos θ2| in [0, 1]: 0 where the tool cannot move along y.

    det J = l2 cos θ2: with the forearm upright (θ2 = ±π/2) the arm loses the y direction.
    """
    batched, _, th2, _ = split("q", q)
    value = np.abs(np.cos(th2))
    return value if batched else float(value)
