"""The force block: the outer loop from the contact force to the commanded bite.

The bite δ_c is how far the tool's target lies beyond the (corrected) wall along its normal:
δ_c = δ_0 + ``force_gain``·u, u the force controller's output (PID, HSIC or ExtendedHSIC) for
the error F_ref − F_n. At the handover from the approach the controller starts from rest and
δ_0 is the bite the tool has at that moment, so the command does not jump (a bumpless
transfer); the set point then ramps from the force at the touch to F_d over ``ramp_s``
(the landing). Without an approach, δ_0 = F_d / k and the set point is F_d from the start.
A force profile (the dwell plan's, :mod:`polishbot.sim.dwell`) gives F_d per plan sample instead.
"""

from __future__ import annotations

from collections.abc import Sequence

from polishbot.control.base import Controller

__all__ = ["ForceBlock"]


class ForceBlock:
    """State of the outer loop: the controller, the bite's base and the set point's ramp."""

    def __init__(
        self,
        controller: Controller,
        desired_force: float,
        force_gain: float,
        dt: float,
        profile: Sequence[float] | None = None,
    ) -> None:
        self.controller = controller
        self.profile = profile
        self.fd = desired_force if profile is None else float(profile[0])
        self.gain = force_gain
        self.dt = dt
        self.base = 0.0
        self.f0 = desired_force
        self.ramp = 0.0
        self.elapsed = 0.0
        self.active = False
        #: The set point of the last step [N] (F_d before the first).
        self.used = self.fd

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

    def step(self, fn: float, j: int = 0) -> float:
        """Return the commanded bite [m] for the contact force ``fn`` [N] of this sample, at plan
        sample ``j`` (the profile's F_d there)."""
        if self.profile is not None:
            self.fd = self.profile[j]
        self.used = self.set_point
        u = self.controller.update(self.used - fn)
        self.elapsed += self.dt
        return self.base + self.gain * u

    @property
    def mode(self) -> str:
        """Return the controller's last mode."""
        return self.controller.mode
