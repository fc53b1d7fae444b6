"""The joint block: inverse kinematics of the tool's target, then the inner joint loops.

Inverse kinematics (:func:`~polishbot.robot.kinematics.ik_core`, the float core of
:func:`~polishbot.robot.inverse_kinematics_s`, which raises for a target out of reach) puts the
tool's centre at its target with the tool's axis along the target's normal, θ2 and θ3 kept
nearest the last reference. The joint loops (``joint_control``; :func:`joint_law`):

* ``"computed-torque"`` (default): u = motor_forces(ID(q, q̇, q̈_ref + K_p e + K_d ė)), natural
  frequency ``bandwidth`` [Hz], damping 0.9;
* ``"pid"``: independent joint PID, gains per joint from the diagonal of M at the start, the same
  bandwidth and damping, an integral corner at a fifth of it, integration held while saturated;
* ``"pid+feedforward"``: the same plus the reference's inverse dynamics.

The motor forces are saturated at the actuator limits (flagged). Both functions are plain
floats: the interpreter runs them as the reference, numba compiles them for the job
(``JointBlock(compiled=True)``, the plant's ``compiled``).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numba import njit
from numba.extending import register_jitable

from polishbot.robot import RobotParams, inverse_kinematics_s, mass_matrix
from polishbot.robot import _dynamics_generated as gen
from polishbot.robot.kinematics import ik_core, ik_geometry

__all__ = ["JOINT_CONTROL", "JointBlock", "joint_law"]

#: The inner joint loops (see the module).
JOINT_CONTROL = ("computed-torque", "pid", "pid+feedforward")

register_jitable(gen.inverse_dynamics_s)


@register_jitable
def joint_law(
    mode: int, c: Any, g: Any, i1: float, i2: float, i3: float, saturated: bool,
    q1: float, q2: float, q3: float, w1: float, w2: float, w3: float,
    r1: float, r2: float, r3: float, v1: float, v2: float, v3: float, a1: float, a2: float, a3: float,
) -> tuple[float, float, float, float, float, float, float, float, float, bool]:  # fmt: skip
    """Return the inner loops' step: the saturated motor forces (F1, u2, u3), the unsaturated
    ones, the PID integrals after the step and whether the motors saturated.

    ``mode`` indexes :data:`JOINT_CONTROL`; ``c`` holds the 10 dynamics constants and ``g`` the
    gains (K_p, K_d, the three joints' k_p, k_d, k_i, dt, the three limits), as tuples where the
    interpreter runs this (the reference) or arrays where numba does (:class:`JointBlock`
    compiled); (i1, i2, i3) are the integrals before the step; q, w the state's coordinates and
    rates; r the reference; v, a the rates and accelerations fed forward.
    """
    kp, kd = g[0], g[1]
    if mode == 0:
        t1, t2, t3 = gen.inverse_dynamics_s(
            c[0], c[1], c[2], c[3], c[4], c[5], c[6], c[7], c[8], c[9], q1, q2, q3, w1, w2, w3,
            a1 + kp * (r1 - q1) + kd * (v1 - w1),
            a2 + kp * (r2 - q2) + kd * (v2 - w2),
            a3 + kp * (r3 - q3) + kd * (v3 - w3),
        )  # fmt: skip
    else:
        e1, e2, e3 = r1 - q1, r2 - q2, r3 - q3
        if not saturated:  # conditional integration: no windup at the limits
            dt = g[11]
            i1, i2, i3 = i1 + e1 * dt, i2 + e2 * dt, i3 + e3 * dt
        f1 = f2 = f3 = 0.0
        if mode == 2:
            f1, f2, f3 = gen.inverse_dynamics_s(
                c[0], c[1], c[2], c[3], c[4], c[5], c[6], c[7], c[8], c[9], r1, r2, r3, v1, v2, v3,
                a1, a2, a3,
            )  # fmt: skip
        t1 = f1 + g[2] * e1 + g[5] * (v1 - w1) + g[8] * i1
        t2 = f2 + g[3] * e2 + g[6] * (v2 - w2) + g[9] * i2
        t3 = f3 + g[4] * e3 + g[7] * (v3 - w3) + g[10] * i3
    u1, u2, u3 = t1, t2 + t3, t3  # motor forces of the relative joints
    l1, l2, l3 = g[12], g[13], g[14]
    s1 = min(max(u1, -l1), l1)
    s2 = min(max(u2, -l2), l2)
    s3 = min(max(u3, -l3), l3)
    return s1, s2, s3, u1, u2, u3, i1, i2, i3, (s1 != u1 or s2 != u2 or s3 != u3)


#: :func:`joint_law` and the inverse kinematics' float core compiled (numba, cached).
_joint_law_kernel = njit(cache=True, error_model="numpy")(joint_law)
_ik_kernel = njit(cache=True, error_model="numpy")(ik_core)


class JointBlock:
    """State of the inner loops: the last reference (IK's branch), PID integrals, saturation.

    ``compiled``: the inverse kinematics and :func:`joint_law` run compiled (numba), else in the
    interpreter, their reference; the same bits."""

    def __init__(
        self,
        robot: RobotParams,
        mode: str,
        bandwidth_hz: float,
        dt: float,
        q0: tuple[float, float, float],
        compiled: bool = False,
    ) -> None:
        self.robot = robot
        self.consts = robot.dynamics_constants
        self.dt = dt
        wn = 2.0 * math.pi * bandwidth_hz
        self.kp, self.kd = wn * wn, 2.0 * 0.9 * wn
        m_diag = np.diag(mass_matrix(robot, np.array(q0))).tolist()
        self.kp_j = [m * wn * wn for m in m_diag]
        self.kd_j = [m * 2.0 * 0.9 * wn for m in m_diag]
        self.ki_j = [k * wn / 5.0 for k in self.kp_j]
        self.integ = [0.0, 0.0, 0.0]
        self.mode = mode
        self.saturated = False
        self.ref2, self.ref3 = q0[1], q0[2]
        self.lim = (robot.f1_max, robot.tau2_max, robot.tau3_max)
        self._mode = JOINT_CONTROL.index(mode)
        gains = (self.kp, self.kd, *self.kp_j, *self.kd_j, *self.ki_j, dt, *self.lim)
        geo = ik_geometry(robot)
        # numba dispatches arrays in a fraction of the time tuples take; the interpreter reads
        # tuples faster.
        as_args = np.array if compiled else tuple
        self._c, self._g, self._geo = as_args(self.consts), as_args(gains), as_args(geo)
        self._law = _joint_law_kernel if compiled else joint_law
        self._ik = _ik_kernel if compiled else ik_core

    def reference(self, cx: float, cy: float, g_tool: float) -> tuple[float, float, float]:
        """Return q_ref putting the tool's centre at (cx, cy) [m], its axis along the normal of a
        wall of tangent angle ``g_tool`` [rad] (raises UnreachableError beyond the workspace)."""
        r = self.robot.r
        ntx, nty = math.sin(g_tool), -math.cos(g_tool)
        x, y = cx - r * ntx, cy - r * nty
        ok, d1, th2, th3 = self._ik(self._geo, x, y, g_tool, self.ref2, self.ref3, 0.5 * math.pi)
        q = (d1, th2, th3) if ok else inverse_kinematics_s(self.robot, x, y, g_tool, self.ref2, self.ref3)
        self.ref2, self.ref3 = q[1], q[2]
        return q

    def step(
        self, y: list[float], q_ref: tuple[float, float, float], qd: tuple[float, float, float] | list[float],
        qdd: tuple[float, float, float] | list[float],
    ) -> tuple[float, float, float, float, float, float]:  # fmt: skip
        """Return the saturated motor forces (F1, u2, u3) and the unsaturated ones for state y."""
        i1, i2, i3 = self.integ
        s1, s2, s3, u1, u2, u3, i1, i2, i3, sat = self._law(
            self._mode, self._c, self._g, i1, i2, i3, self.saturated, y[0], y[1], y[2], y[3], y[4],
            y[5], q_ref[0], q_ref[1], q_ref[2], qd[0], qd[1], qd[2], qdd[0], qdd[1], qdd[2],
        )  # fmt: skip
        self.integ = [i1, i2, i3]
        self.saturated = sat
        return s1, s2, s3, u1, u2, u3
