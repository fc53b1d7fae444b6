"""The force block: the outer loop from the contact force to the commanded bite.

The bite δ_c is how far the tool's target lies beyond the (corrected) wall along its normal:
δ_c = δ_0 + ``force_gain``·u, u the force controller's output (PID, HSIC or ExtendedHSIC) for
the error F_ref − F_n. At the handover from the approach the controller starts from rest and
δ_0 is the bite the tool has at that moment, so the command does not jump (a bumpless
transfer); the set point then ramps from the force at the touch to F_d over ``ramp_s``
(the landing). Without an approach, δ_0 = F_d / k and the set point is F_d from the start.
"""

from __future__ import annotations

from polishbot.control.base import Controller

__all__ = ["ForceBlock"]


class ForceBlock:
    """State of the outer loop: the controller, the bite's base and the set point's ramp."""

    def __init__(self, controller: Controller, desired_force: float, force_gain: float, dt: float) -> None:
        self.controller = controller
        self.fd = desired_force
        self.gain = force_gain
        self.dt = dt
        self.base = 0.0
        self.f0 = desired_force
        self.ramp = 0.0
        self.elapsed = 0.0
        self.active = False

    def start(self, bite: float, force: float, ramp_s: float) -> None:
        """Take over at bite ``bite`` [m] and contact force ``force`` [N]; ramp to F_d over
        ``ramp_s`` [s] (0: at once)."""
        self.controller.reset()
        self.base = bite
        self.f0 = force
        self.ramp = ramp_s
        self.elapsed = 0.0
        self.active = True

    @property
    def set_point(self) -> float:
        """Return F_ref [N] now."""
        if self.ramp <= 0.0 or self.elapsed >= self.ramp:
            return self.fd
        return self.f0 + (self.fd - self.f0) * self.elapsed / self.ramp

    def step(self, fn: float) -> float:
        """Return the commanded bite [m] for the contact force ``fn`` [N] of this sample."""
        u = self.controller.update(self.set_point - fn)
        self.elapsed += self.dt
        return self.base + self.gain * u

    @property
    def mode(self) -> str:
        """Return the controller's last mode."""
        return self.controller.mode
