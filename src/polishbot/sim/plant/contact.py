"""The tool–wall contact: its scenario keys, and the contact laws of the normal force.

Normal force (the ``linear`` law, Kelvin-Voigt, never pulling): with the sphere of radius r
centred at c, the penetration is δ = r − d(c), d the signed distance of c from the wall
(positive on the free side), and

    F_n = max(0, k·δ + c_n·δ̇)   for δ > 0,   0 otherwise,

along the wall's normal n̂ into the free side. Its static inverse, the depth that holds F at
rest, is δ = F/k. A contact law is one module and one registration
(:class:`polishbot.plugins.ContactLaw`): ``[contact] law`` chooses it.

Friction acts at the contact point p = c − r n̂ and opposes its sliding, regularized Coulomb
(:mod:`polishbot.sim.plant.arm`): the contact point of the rigid tool moves at v_c − r θ̇3 t̂, so
the in-plane sliding speed is v_t = v_c·t̂ − r θ̇3; a spindle spinning the tool about its axis â
at ω_s adds, at a contact r·sin φ off the axis (φ the angle between â and −n̂), the surface
velocity −ω_s r (â × n̂)·ẑ out of the arm's plane; the deputy body turning the shell about x at φ̇
moves the wall's contact point out of the plane at φ̇·p_y. The out-of-plane sliding is
v_z = −ω_s r (â × n̂)·ẑ − φ̇ p_y, and F_t = −μ F_n · v_t / sqrt(v_t² + v_z² + v_ε²) along t̂,
F_z = −μ F_n · v_z / sqrt(...) along ẑ. The arm is planar: its dynamics see F_n n̂ + F_t t̂; F_z
is borne by the arm's structure (its joints' bearings), and its reaction −F_z at the contact
point loads the deputy body with the torque −p_y F_z about x. Taken at the contact point, the
friction puts the moment (p − c) × F_t t̂ = −r F_t on the tool, the wrist's link. The elastic
part is conservative (potential ½kδ²), the damping, the clamp at zero and the friction only
remove energy (tested).

Defaults (documented assumptions): k = 5e4 N/m (a compliant polishing pad), c_n = 50 N·s/m,
μ = 0.3, v_ε = 1 mm/s.
"""

from __future__ import annotations

from typing import Literal

import numpy as np
from pydantic import Field as Key

from polishbot import plugins
from polishbot._model import FrozenModel
from polishbot.kernels import kernel
from polishbot.layout import Field, layout, new

__all__ = ["LINEAR", "ContactParams", "LinearParams", "depth", "force"]


class ContactParams(FrozenModel):
    """Tool–wall contact (SI). The bounds are the validated range (tests/sim)."""

    law: str = Key("linear", min_length=1, description="the normal force's law (polishbot.plugins)")
    stiffness: float = Key(5.0e4, ge=1e3, le=1e7, allow_inf_nan=False, description="k [N/m]")
    damping: float = Key(50.0, ge=0, le=1e4, allow_inf_nan=False, description="c_n [N·s/m]")
    friction: float = Key(0.3, ge=0, le=1.5, allow_inf_nan=False, description="μ")
    slip_velocity: float = Key(1e-3, ge=1e-5, le=0.1, allow_inf_nan=False, description="v_ε [m/s]")


LinearParams = layout(
    "linear contact parameters",
    Field("k", "N/m", "the pad's stiffness"),
    Field("c", "N·s/m", "the pad's damping"),
)


@kernel
def force(p: np.ndarray, delta: float, rate: float) -> float:
    """Return F_n = max(0, k·δ + c·δ̇) [N] at the penetration δ [m] (> 0) and its rate δ̇ [m/s]."""
    fn = p[LinearParams.k] * delta + p[LinearParams.c] * rate
    return 0.0 if fn < 0.0 else fn


@kernel
def depth(p: np.ndarray, fn: float) -> float:
    """Return the penetration δ = F/k [m] that holds the force F [N] at rest."""
    return fn / float(p[LinearParams.k])


def _build(contact: ContactParams) -> np.ndarray:
    return new(LinearParams, k=contact.stiffness, c=contact.damping)


def _tangent(p: np.ndarray, fn: float) -> tuple[float, float]:
    return float(p[LinearParams.k]), float(p[LinearParams.c])


LINEAR = plugins.ContactLaw(
    name="linear",
    params=LinearParams,
    build=_build,
    force=force,
    depth=depth,
    tangent=_tangent,
    doc="Kelvin-Voigt: F = max(0, k·δ + c·δ̇)",
)
plugins.register(LINEAR)

#: The names a scenario's ``[contact] law`` may take are the registry's; this is the default.
DEFAULT_LAW: Literal["linear"] = "linear"
