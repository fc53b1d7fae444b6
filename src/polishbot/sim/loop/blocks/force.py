"""The force block: the outer loop from the contact force to the commanded bite.

The bite δ_c is how far the tool's target lies beyond the (corrected) wall along its normal:
δ_c = δ_0 + ``force_gain``·u, u the force controller's output (any registered controller,
:mod:`polishbot.plugins`) for the error F_ref − F_n. At the handover from the approach the
controller starts from rest and δ_0 is the bite the tool has at that moment, so the command does
not jump (a bumpless transfer); the set point then ramps from the force at the touch to F_d over
``ramp_s`` (the landing). Without an approach, δ_0 is the contact law's depth at F_d and the set
point is F_d from the start. A force profile (the dwell plan's, :mod:`polishbot.sim.coverage.dwell`)
gives F_d per plan sample instead.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from polishbot.kernels import kernel
from polishbot.layout import Field, layout

__all__ = ["FORCE", "force_start", "force_step"]

FORCE = layout(
    "force block state",
    Field("base", "m", "δ_0, the bite the controller's output adds to"),
    Field("f0", "N", "the force at the handover, where the set point's ramp starts"),
    Field("ramp", "s", "the set point's ramp time (0: F_d at once)"),
    Field("elapsed", "s", "time since the handover"),
    Field("fd", "N", "F_d now (the profile's at the plan's sample)"),
    Field("used", "N", "F_ref, the set point of the last step"),
)


@kernel
def force_start(
    fs: np.ndarray, cp: np.ndarray, cs: np.ndarray, reset: Any, bite: float, force: float, ramp: float
) -> None:
    """Take over at bite ``bite`` [m] and contact force ``force`` [N]: the controller (``reset``,
    its parameters ``cp`` and state ``cs``) from rest, the set point ramping to F_d over
    ``ramp`` [s]."""
    reset(cp, cs)
    fs[FORCE.base], fs[FORCE.f0], fs[FORCE.ramp], fs[FORCE.elapsed] = bite, force, ramp, 0.0


@kernel
def force_step(
    fs: np.ndarray, cp: np.ndarray, cs: np.ndarray, update: Any, gain: float, dt: float, fn: float,
    profile: np.ndarray, has_profile: bool, j: int,
) -> float:  # fmt: skip
    """Return the commanded bite [m] for the contact force ``fn`` [N] of this sample, at plan
    sample ``j`` (the profile's F_d there)."""
    if has_profile:
        fs[FORCE.fd] = profile[j]
    ramp, elapsed = fs[FORCE.ramp], fs[FORCE.elapsed]
    if ramp <= 0.0 or elapsed >= ramp:
        fs[FORCE.used] = fs[FORCE.fd]
    else:
        fs[FORCE.used] = fs[FORCE.f0] + (fs[FORCE.fd] - fs[FORCE.f0]) * elapsed / ramp
    u = update(cp, cs, fs[FORCE.used] - fn)
    fs[FORCE.elapsed] += dt
    return float(fs[FORCE.base] + gain * u)
