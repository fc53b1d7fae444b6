"""The deputy body's block: the rotary axis turning the shell during the spiral, in the loop.

Each sample it follows the spiral's reference (φ_ref, φ̇_ref, φ̈_ref) by computed torque with PD
feedback, τ = J (φ̈_ref + K_p e + K_d ė) + b φ̇_ref (the index moves' controller,
:mod:`polishbot.sim.deputy`), saturated at ±τ_max; the rotor then advances one period, exactly,
under the motor's torque and the load the tool's friction puts on the shell (the plant's
``shell_torque`` at the sample, held). The controller does not know the load: it is what the
PD's error rejects. The rate φ̇ is the plant's input for the next period, and so is the
shell's runout on the turning body, an eccentricity e at phase φ_e that moves the wall in the
arm's plane by Δy = e·cos(φ + φ_e) (the meridian passes' offset, here turning with the shell).
"""

from __future__ import annotations

import math

from polishbot.sim.deputy import DeputyParams, rotor_gains, rotor_step

__all__ = ["DeputyBlock"]


class DeputyBlock:
    """The rotor's state (φ [rad], φ̇ [rad/s]) and its controller; the reference per plan
    sample ``angle``, ``rate``, ``accel`` (sequences, SI)."""

    def __init__(
        self,
        params: DeputyParams,
        angle: list[float],
        rate: list[float],
        accel: list[float],
        dt: float,
        runout: float = 0.0,
        runout_phase: float = 0.0,
    ) -> None:
        self.p = params
        self.runout = float(runout)
        self.runout_phase = float(runout_phase)
        self.ref = (angle, rate, accel)
        self.dt = dt
        self.kp, self.kd = rotor_gains(params)
        self.angle = float(angle[0])
        self.rate = float(rate[0])
        #: The last sample's motor torque [N·m] and whether it saturated.
        self.torque = 0.0
        self.saturated = False

    @property
    def wall_shift(self) -> tuple[float, float]:
        """Return the runout's shift of the wall along y [m] and its rate [m/s] now."""
        a = self.angle + self.runout_phase
        return self.runout * math.cos(a), -self.runout * math.sin(a) * self.rate

    def step(self, j: int, load: float) -> tuple[float, float]:
        """Advance one period following plan sample ``j`` under the load torque ``load`` [N·m];
        return (φ_ref, φ) [rad] at the sample (before the step)."""
        p = self.p
        ref, ref_v, ref_a = self.ref[0][j], self.ref[1][j], self.ref[2][j]
        e, ed = ref - self.angle, ref_v - self.rate
        tau = p.inertia_kg_m2 * (ref_a + self.kp * e + self.kd * ed) + p.friction_N_m_s * ref_v
        lim = p.torque_max_N_m
        tau_s = min(max(tau, -lim), lim)
        self.torque, self.saturated = tau_s, tau_s != tau
        angle = self.angle
        self.angle, self.rate = rotor_step(p, self.angle, self.rate, tau_s + load, self.dt)
        return ref, angle
