"""The robot model: parameters, kinematics and Lagrangian dynamics of the d1-θ2-θ3 arm.

Equations map to the paper as follows (see ``docs/robot.md``):

=====================  ==========================================
name                   paper
=====================  ==========================================
``RobotParams``        Table 1 (missing; defaults are assumptions)
``forward_kinematics`` eqs. (2)-(4)
``inverse_kinematics`` eq. (1), re-derived (ERRATA item 7)
``mass_matrix``        eq. (8), corrected (ERRATA item 2)
``gravity``            eq. (9)
``damping_forces``     eq. (10)
``inverse_dynamics``   eq. (13), corrected (ERRATA items 3-5)
=====================  ==========================================
"""

from polishbot.robot.dynamics import (
    bias_forces,
    coriolis_matrix,
    damping_forces,
    forward_dynamics,
    generalized_forces,
    gravity,
    inverse_dynamics,
    kinetic_energy,
    mass_matrix,
    motor_forces,
    potential_energy,
)
from polishbot.robot.kinematics import (
    ForwardKinematics,
    UnreachableError,
    contact_point,
    forward_kinematics,
    inverse_kinematics,
    inverse_kinematics_s,
    jacobian,
    jacobian_dot,
    singularity_measure,
    surface_normal,
    tool_angle_beta,
)
from polishbot.robot.params import RobotParams

__all__ = [
    "ForwardKinematics",
    "RobotParams",
    "UnreachableError",
    "bias_forces",
    "contact_point",
    "coriolis_matrix",
    "damping_forces",
    "forward_dynamics",
    "forward_kinematics",
    "generalized_forces",
    "gravity",
    "inverse_dynamics",
    "inverse_kinematics",
    "inverse_kinematics_s",
    "jacobian",
    "jacobian_dot",
    "kinetic_energy",
    "mass_matrix",
    "motor_forces",
    "potential_energy",
    "singularity_measure",
    "surface_normal",
    "tool_angle_beta",
]
