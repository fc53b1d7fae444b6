"""The joint block: inverse kinematics of the tool's target, then the inner joint loops.

Inverse kinematics (:func:`~polishbot.robot.inverse_kinematics_s`, plain floats) puts the
tool's centre at its target with the tool's axis along the target's normal, θ2 and θ3 kept
nearest the last reference. The joint loops (``joint_control``):

* ``"computed-torque"`` (default): u = motor_forces(ID(q, q̇, q̈_ref + K_p e + K_d ė)), natural
  frequency ``bandwidth`` [Hz], damping 0.9;
* ``"pid"``: independent joint PID, gains per joint from the diagonal of M at the start, the same
  bandwidth and damping, an integral corner at a fifth of it, integration held while saturated;
* ``"pid+feedforward"``: the same plus the reference's inverse dynamics.

The motor forces are saturated at the actuator limits (flagged).
"""

from __future__ import annotations

import math

import numpy as np

from polishbot.robot import RobotParams, inverse_kinematics_s, mass_matrix
from polishbot.robot import _dynamics_generated as gen

__all__ = ["JOINT_CONTROL", "JointBlock"]

#: The inner joint loops (see the module).
JOINT_CONTROL = ("computed-torque", "pid", "pid+feedforward")


class JointBlock:
    """State of the inner loops: the last reference (IK's branch), PID integrals, saturation."""

    def __init__(
        self, robot: RobotParams, mode: str, bandwidth_hz: float, dt: float, q0: tuple[float, float, float]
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

    def reference(self, cx: float, cy: float, g_tool: float) -> tuple[float, float, float]:
        """Return q_ref putting the tool's centre at (cx, cy) [m], its axis along the normal of a
        wall of tangent angle ``g_tool`` [rad] (raises UnreachableError beyond the workspace)."""
        r = self.robot.r
        ntx, nty = math.sin(g_tool), -math.cos(g_tool)
        q = inverse_kinematics_s(self.robot, cx - r * ntx, cy - r * nty, g_tool, self.ref2, self.ref3)
        self.ref2, self.ref3 = q[1], q[2]
        return q

    def step(
        self, y: list[float], q_ref: tuple[float, float, float], qd: tuple[float, float, float] | list[float],
        qdd: tuple[float, float, float] | list[float],
    ) -> tuple[float, float, float, float, float, float]:  # fmt: skip
        """Return the saturated motor forces (F1, u2, u3) and the unsaturated ones for state y."""
        r1, r2, r3 = q_ref
        if self.mode == "computed-torque":
            kp, kd = self.kp, self.kd
            t1, t2, t3 = gen.inverse_dynamics_s(
                *self.consts, y[0], y[1], y[2], y[3], y[4], y[5],
                qdd[0] + kp * (r1 - y[0]) + kd * (qd[0] - y[3]),
                qdd[1] + kp * (r2 - y[1]) + kd * (qd[1] - y[4]),
                qdd[2] + kp * (r3 - y[2]) + kd * (qd[2] - y[5]),
            )  # fmt: skip
        else:
            e = (r1 - y[0], r2 - y[1], r3 - y[2])
            if not self.saturated:  # conditional integration: no windup at the limits
                self.integ = [self.integ[i] + e[i] * self.dt for i in range(3)]
            ff = (
                gen.inverse_dynamics_s(*self.consts, r1, r2, r3, qd[0], qd[1], qd[2], qdd[0], qdd[1], qdd[2])
                if self.mode == "pid+feedforward"
                else (0.0, 0.0, 0.0)
            )
            t1, t2, t3 = (
                ff[i] + self.kp_j[i] * e[i] + self.kd_j[i] * (qd[i] - y[3 + i]) + self.ki_j[i] * self.integ[i]
                for i in range(3)
            )
        u1, u2, u3 = t1, t2 + t3, t3  # motor forces of the relative joints
        l1, l2, l3 = self.lim
        s1 = min(max(u1, -l1), l1)
        s2 = min(max(u2, -l2), l2)
        s3 = min(max(u3, -l3), l3)
        self.saturated = s1 != u1 or s2 != u2 or s3 != u3
        return s1, s2, s3, u1, u2, u3
