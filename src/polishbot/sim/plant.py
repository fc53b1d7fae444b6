"""The continuous plant of the closed loop: the arm's dynamics, the tool–wall contact and the
wall's flexible mode, integrated by fixed-step RK4 between control samples.

State y = (d1, θ2, θ3, ḋ1, θ̇2, θ̇3, w, ẇ) [m, rad, m/s, rad/s; w the wall mode, m]. Input: the
motor forces u = (F1, u2, u3) of the relative joints [N, N·m], held over each control period
(zero-order hold). The contact force F on the tool's centre enters the arm as Jᵀ F (J the
Jacobian of the tool centre, rows x and y).

The contact force acts at the tool's centre (Jᵀ F), and the friction's moment about the centre
on the wrist's link (θ3's generalized force): friction is taken at the contact point
(:mod:`polishbot.sim.contact`).

Accuracy (``tests/sim/test_plant.py``): RK4 at 4 substeps per 1 ms agrees with scipy's DOP853
(rtol 1e-11) to 1e-9 in q over 0.2 s of free motion; the energy balance holds through contact;
a logged run is replayed with DOP853 in contact (``tests/sim/test_replay.py``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from polishbot.environment import Surface
from polishbot.errors import PolishbotError
from polishbot.robot import (
    RobotParams,
    forward_dynamics,
    forward_kinematics,
    generalized_forces,
    jacobian,
    kinetic_energy,
    potential_energy,
)
from polishbot.sim.contact import ContactParams, ContactState, WallModeParams, contact_force
from polishbot.sim.fast import CompiledRHS, FastRHS

__all__ = ["ArmPlant", "IntegrationError", "PlantOutputs"]

Array = npt.NDArray[np.float64]


@dataclass(frozen=True)
class PlantOutputs:
    """What the plant shows at one instant: the contact and the tool centre [m, m/s]."""

    contact: ContactState
    tool_centre: tuple[float, float]
    tool_velocity: tuple[float, float]


class IntegrationError(PolishbotError, FloatingPointError):
    """The plant's integration went unstable (a contact or a mode too stiff for the step): the
    message names the step (``simulation.substeps = "auto"`` keeps a validated scenario stable)."""


def non_finite(step: float) -> IntegrationError:
    """Return the error of a state turned non-finite in integration steps of ``step`` [s]."""
    return IntegrationError(
        f"the plant's state became non-finite at step {step:g} s (integration unstable;"
        ' simulation.substeps = "auto" chooses the steps from the plant\'s physics)'
    )


class ArmPlant:
    """The arm on its wall: ``derivative(y, u)`` and ``step(y, u, dt, substeps)`` (RK4)."""

    def __init__(
        self,
        robot: RobotParams,
        surface: Surface,
        contact: ContactParams | None = None,
        wall_mode: WallModeParams | None = None,
        spindle_rpm: float = 0.0,
        compiled: bool = True,
    ) -> None:
        self.robot = robot
        self.surface = surface
        self.contact = contact or ContactParams()
        self.wall_mode = wall_mode or WallModeParams()
        #: The tool's spin about its axis ω_s [rad/s] (``[tool] spindle_rpm``).
        self.spindle = float(spindle_rpm) * 2.0 * math.pi / 60.0
        self._ks = self.wall_mode.stiffness
        self._cs = self.wall_mode.damping
        self._ms = self.wall_mode.modal_mass
        #: The right-hand side the loop steps: compiled (:class:`~polishbot.sim.fast.CompiledRHS`),
        #: or with ``compiled=False`` its plain-float reference (:class:`~polishbot.sim.fast.FastRHS`).
        rhs = CompiledRHS if compiled else FastRHS
        #: Whether the loop's joint block and supervisor run compiled as well.
        self.compiled = compiled
        self.fast = rhs(robot, surface, self.contact, self.wall_mode, self.spindle)

    @property
    def shell_rate(self) -> float:
        """The deputy body's rate φ̇ [rad/s] turning the shell about x (an input, held over each
        step; 0: the shell at rest)."""
        return self.fast.shell_rate

    @shell_rate.setter
    def shell_rate(self, value: float) -> None:
        self.fast.shell_rate = float(value)

    @property
    def wall_shift(self) -> tuple[float, float]:
        """The whole wall's shift along y, (Δy [m], its rate [m/s]) at the step's start (an
        input: the shell's runout on the turning deputy body; Δy grows at the rate through the
        step)."""
        return self.fast.wall_shift

    @wall_shift.setter
    def wall_shift(self, value: tuple[float, float]) -> None:
        self.fast.wall_shift = (float(value[0]), float(value[1]))

    def outputs(self, y: Array, elapsed: float = 0.0) -> PlantOutputs:
        """Return the contact and the tool centre's position and velocity for state y,
        ``elapsed`` [s] into the step (the wall's shift moves through it)."""
        q, qd = y[0:3], y[3:6]
        centre = forward_kinematics(self.robot, q).tool_centre
        j = jacobian(self.robot, q)
        v = j[:2] @ qd
        c = (float(centre[0]), float(centre[1]))
        vel = (float(v[0]), float(v[1]))
        w, wd, rate, angle = float(y[6]), float(y[7]), float(y[5]), float(y[2])
        dy, vy = self.fast.wall_shift
        state = contact_force(
            self.surface, c, vel, self.robot.r, self.contact, w, wd, rate, angle, self.spindle,
            self.fast.shell_rate, (dy + vy * elapsed, vy),
        )  # fmt: skip
        return PlantOutputs(state, c, vel)

    def observe(self, y: Array) -> tuple[float, float, float, float, float]:
        """Return (F_n [N], n̂_x, n̂_y, tool centre x, y [m]) fast (plain floats) at state y."""
        return self.fast.observe(list(map(float, y)))

    def derivative(self, y: Array, u: Array, elapsed: float = 0.0) -> Array:
        """Return ẏ for state y and motor forces u (held), ``elapsed`` [s] into the step."""
        q, qd = y[0:3], y[3:6]
        out = self.outputs(y, elapsed)
        j = jacobian(self.robot, q)
        f = np.array(out.contact.force)
        # The contact force at the tool's centre, and the friction's moment about it on the wrist's
        # link (θ3 is its absolute angle, so a moment on it is θ3's generalized force).
        tau = generalized_forces(u) + j[:2].T @ f + np.array([0.0, 0.0, out.contact.moment])
        qdd = forward_dynamics(self.robot, q, qd, tau)
        w, wd = float(y[6]), float(y[7])
        wdd = (-self._ks * w - self._cs * wd - out.contact.normal_force) / self._ms
        return np.concatenate([qd, qdd, [wd, wdd]])

    def step(self, y: Array, u: Array, dt: float, substeps: int = 4) -> Array:
        """Return the state after ``dt`` seconds of RK4 in ``substeps`` equal steps, u held.

        Runs on the compiled right-hand side (or its plain-float reference, ``compiled=False``),
        which ``tests/sim`` checks against :meth:`derivative`.
        """
        u3 = (float(u[0]), float(u[1]), float(u[2]))
        return np.array(self.step_floats(list(map(float, y)), u3, dt, substeps))

    def step_floats(
        self, y: list[float], u: tuple[float, float, float], dt: float, substeps: int = 4
    ) -> list[float]:
        """Return :meth:`step` on plain floats (the control loop's fast path); raise
        :class:`IntegrationError` if the integration overflows or the state turns non-finite."""
        try:
            out = self.fast.step(y, u, dt, substeps)
        except (OverflowError, ZeroDivisionError, ValueError) as exc:
            raise IntegrationError(
                f"the plant's integration is unstable at step {dt / substeps:g} s: {exc}"
                ' (simulation.substeps = "auto" chooses the steps from the plant\'s physics)'
            ) from None
        if not math.isfinite(sum(out)):
            raise non_finite(dt / substeps)
        return out

    def step_reference(self, y: Array, u: Array, dt: float, substeps: int = 4) -> Array:
        """Return the same step as :meth:`step`, on the numpy right-hand side (slow; for tests)."""
        h = dt / substeps
        for i in range(substeps):
            t0 = i * h
            k1 = self.derivative(y, u, t0)
            k2 = self.derivative(y + 0.5 * h * k1, u, t0 + 0.5 * h)
            k3 = self.derivative(y + 0.5 * h * k2, u, t0 + 0.5 * h)
            k4 = self.derivative(y + h * k3, u, t0 + h)
            y = y + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        return y

    def energy(self, y: Array) -> float:
        """Return the mechanical energy: arm K + P, contact spring ½kδ², wall mode [J]."""
        q, qd = y[0:3], y[3:6]
        e = float(kinetic_energy(self.robot, q, qd)) + float(potential_energy(self.robot, q))
        delta = self.outputs(y).contact.penetration
        if delta > 0:
            e += 0.5 * self.contact.stiffness * delta * delta
        w, wd = float(y[6]), float(y[7])
        e += 0.5 * self._ks * w * w + 0.5 * self._ms * wd * wd
        return e
