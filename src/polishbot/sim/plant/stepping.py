"""The plant's integration step from its physics: how many RK4 substeps per control period.

RK4 is stable for real eigenvalues down to h·λ = −2.785 and along the imaginary axis up to
|h·λ| = 2√2, and it damps an oscillation of frequency ω by about (hω)⁶/144 per step, an added
damping ratio of (hω)⁵/144. The stiffest parts of this plant, bounded over poses sampled along
the plan (M(q) from the arm's dynamics, the tool centre's Jacobian J):

* the contact spring against the arm's mass along the normal, m_n = 1/(n̂ᵀ J M⁻¹ Jᵀ n̂):
  ω_c = √(k/m_n), damping ratio ζ_c = c_n / (2√(k m_n)), k and c_n the contact law's tangent
  stiffness and damping under the force bound;
* each of the wall's oscillators with the contact spring on it (:mod:`polishbot.sim.plant.wall`:
  k_j = 1/a_j, m_j = 1/(a_j ω_j²)): ω_w = √((k_j + k)/m_j) = ω_j √(1 + k a_j),
  ζ_w = ζ_j ω_j / ω_w;
* the regularized friction near rest, a damper μF/v_ε on the contact point's sliding against the
  mass m_t = 1/(wᵀ M⁻¹ w) of that motion (w = Jᵀ t̂ − r e_θ3): a real eigenvalue −μF/(v_ε m_t),
  F the largest force before the supervisor stops the job (``force_bound``).

(The joints' dry friction, ``[actuators]``, needs none: it is found once a step as the force that
stops the joint or its bound, :func:`polishbot.sim.plant.arm.stick_friction`, which is stable at
any step.)

The substeps make every real eigenvalue h|λ| <= 2.5 (10 % inside RK4's limit: the friction near rest
is a mode that decays within a step, where only stability matters), every oscillation
h ω <= 1.25, and a lightly damped one's numerical damping at most 1 % of its physical damping:
(hω)⁵/144 <= 0.01 ζ.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from polishbot import plugins
from polishbot.robot import RobotParams, jacobian, mass_matrix
from polishbot.sim.plant.contact import ContactParams
from polishbot.sim.plant.wall import WallModeParams, WallModes

__all__ = ["StepChoice", "stable_substeps"]

#: At most this many substeps per control period (a scenario needing more is refused upstream).
MAX_SUBSTEPS = 64


@dataclass(frozen=True)
class StepChoice:
    """The substeps chosen and what set them: each bound's substeps and its rate [1/s]."""

    substeps: int
    bounds: dict[str, tuple[int, float]]


def stable_substeps(
    robot: RobotParams,
    contact: ContactParams,
    wall: WallModeParams | WallModes,
    dt: float,
    poses: Any,
    normals: Any,
    force_bound: float,
) -> StepChoice:
    """Return the RK4 substeps per control period ``dt`` [s] for the plant at ``poses`` ((n, 3)
    joint coordinates along the plan) with the walls' normals there ((n, 2)), the contact force
    at most ``force_bound`` [N] (see the module). ``wall`` is one mode, or the wall's
    oscillators from place to place."""
    q = np.atleast_2d(np.asarray(poses, dtype=np.float64))
    n_hat = np.atleast_2d(np.asarray(normals, dtype=np.float64))
    m_inv = np.linalg.inv(mass_matrix(robot, q))
    jac = jacobian(robot, q)[:, :2, :]  # the tool centre's translation
    jn = np.einsum("nij,ni->nj", jac, n_hat)  # n̂ᵀ J
    m_n = 1.0 / np.einsum("ni,nij,nj->n", jn, m_inv, jn)
    t_hat = np.column_stack([-n_hat[:, 1], n_hat[:, 0]])
    w = np.einsum("nij,ni->nj", jac, t_hat)
    w[:, 2] -= robot.r
    m_t = 1.0 / np.einsum("ni,nij,nj->n", w, m_inv, w)
    law = plugins.contact_law(contact.law)
    k, c = law.tangent(law.build(contact), force_bound)
    m_lo = float(np.min(m_n))
    w_c = math.sqrt(k / m_lo)
    z_c = c / (2.0 * math.sqrt(k * m_lo))
    modes = wall.modes(1) if isinstance(wall, WallModeParams) else wall
    # (the shell's wall differs from place to place: its stiffest, lightest oscillator bounds it)
    moving = np.asarray(modes.compliance) > 0.0
    a, om, zeta = (np.asarray(x)[moving] for x in (modes.compliance, modes.omega, modes.zeta))
    omegas = om * np.sqrt(1.0 + k * a)
    i = int(np.argmax(omegas))
    w_w = float(omegas[i])
    z_w = float(zeta[i] * om[i] / w_w)
    lam_f = contact.friction * force_bound / (contact.slip_velocity * float(np.min(m_t)))

    def oscillation(omega: float, zeta: float) -> int:
        limit = min(1.25, float((144.0 * 0.01 * max(zeta, 1e-6)) ** 0.2))
        return max(1, math.ceil(omega * dt / limit))

    bounds = {
        "contact": (oscillation(w_c, z_c), w_c),
        "wall_mode": (oscillation(w_w, z_w), w_w),
        "friction": (max(1, math.ceil(lam_f * dt / 2.5)), lam_f),
    }
    return StepChoice(min(max(b[0] for b in bounds.values()), MAX_SUBSTEPS), bounds)
