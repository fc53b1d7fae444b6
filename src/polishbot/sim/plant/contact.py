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

import math
from typing import Literal

import numpy as np
import numpy.typing as npt
from pydantic import Field as Key

from polishbot import plugins
from polishbot._model import FrozenModel
from polishbot.kernels import kernel
from polishbot.layout import Field, layout, new
from polishbot.shell.material import MATERIALS

__all__ = [
    "HERTZ",
    "LINEAR",
    "ContactParams",
    "HertzParams",
    "LinearParams",
    "depth",
    "force",
    "hertz_depth",
    "hertz_footprint",
    "hertz_footprints",
    "hertz_force",
]


class ContactParams(FrozenModel):
    """Tool–wall contact (SI). The bounds are the validated range (tests/sim)."""

    law: str = Key("linear", min_length=1, description="the normal force's law (polishbot.plugins)")
    stiffness: float = Key(5.0e4, ge=1e3, le=1e7, allow_inf_nan=False, description="k [N/m]")
    damping: float = Key(50.0, ge=0, le=1e4, allow_inf_nan=False, description="c_n [N·s/m]")
    friction: float = Key(0.3, ge=0, le=1.5, allow_inf_nan=False, description="μ")
    slip_velocity: float = Key(1e-3, ge=1e-5, le=0.1, allow_inf_nan=False, description="v_ε [m/s]")
    # The hertz law: the tool's sphere (its surface's material) on the wall (the shell's).
    tool_modulus_Pa: float = Key(210e9, gt=0, le=1e13, allow_inf_nan=False, description="E_t [Pa]")
    tool_poisson_ratio: float = Key(0.3, gt=-1.0, lt=0.5, allow_inf_nan=False, description="ν_t")
    # None: the wall's own (the [shell] material's, polishbot.sim.job.wall.contact_on_wall),
    # steel's without a shell
    wall_modulus_Pa: float | None = Key(None, gt=0, le=1e13, allow_inf_nan=False, description="E_w [Pa]")
    wall_poisson_ratio: float | None = Key(None, gt=-1.0, lt=0.5, allow_inf_nan=False, description="ν_w")

    @property
    def contact_modulus(self) -> float:
        """Return Hertz's E* [Pa]: 1/E* = (1 − ν_t²)/E_t + (1 − ν_w²)/E_w (the wall steel where
        its E or ν is not given)."""
        steel = MATERIALS["steel"]
        e_w = steel.youngs_modulus if self.wall_modulus_Pa is None else self.wall_modulus_Pa
        nu_w = steel.poisson_ratio if self.wall_poisson_ratio is None else self.wall_poisson_ratio
        return 1.0 / ((1.0 - self.tool_poisson_ratio**2) / self.tool_modulus_Pa + (1.0 - nu_w**2) / e_w)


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

# ---- Hertz: the tool's sphere on the wall's curvatures, the pad in series -----------------------
HertzParams = layout(
    "hertz contact parameters",
    Field("k", "N/m", "the pad's stiffness, in series with the Hertz contact"),
    Field("c", "N·s/m", "the pad's damping"),
    Field("e_star", "Pa", "Hertz's contact modulus E*"),
    Field("a", "1/m", "the relative curvature along the meridian, 1/r − κ_m (the plant's, here)"),
    Field("b", "1/m", "the relative curvature about the axis, 1/r − κ_h (the plant's, here)"),
)
#: A relative curvature below this fraction of the larger is taken as it (a nearly conforming
#: contact, beyond Hertz's small-contact assumption, is not let grow without bound).
CONFORMING = 0.05


@kernel(inline=True)
def hertz_constant(p: np.ndarray) -> float:
    """Return K [N/m^1.5] of the rigid part's F = K δ^1.5: (4/3) E* √R_e, with R_e = 1/√(A B) the
    equivalent radius of the relative curvatures A, B (Johnson, Contact Mechanics (1985) §4.2):
    exact for a circular contact (A = B), an approximation for an elliptical one (the 25 mm tool
    in the default cylinder: A/B = 1.09)."""
    a, b = p[HertzParams.a], p[HertzParams.b]
    top = max(a, b, 1e-9)
    a, b = max(a, CONFORMING * top), max(b, CONFORMING * top)
    return float(4.0 / 3.0 * p[HertzParams.e_star] / math.sqrt(math.sqrt(a * b)))


@kernel
def hertz_force(p: np.ndarray, delta: float, rate: float) -> float:
    """Return F_n [N] at the penetration δ [m] (> 0) and its rate δ̇ [m/s]: the F that the pad
    (F/k) and the Hertz contact ((F/K)^(2/3)) together take up δ, solved by Newton in z = F^(1/3)
    (monotone from above: δ(z) = z³/k + z²/K^(2/3) is convex), plus the pad's c·δ̇, never
    pulling."""
    k, K = p[HertzParams.k], hertz_constant(p)
    c2 = K ** (2.0 / 3.0)
    z = min(k * delta, K * delta**1.5) ** (1.0 / 3.0)
    for _ in range(30):
        g = z * z * z / k + z * z / c2 - delta
        step = g / (3.0 * z * z / k + 2.0 * z / c2)
        z -= step
        if abs(step) <= 1e-13 * z:
            break
    fn = z * z * z + p[HertzParams.c] * rate
    return 0.0 if fn < 0.0 else fn


@kernel
def hertz_depth(p: np.ndarray, fn: float) -> float:
    """Return the penetration δ = F/k + (F/K)^(2/3) [m] that holds F [N] at rest."""
    return float(fn / p[HertzParams.k] + (fn / hertz_constant(p)) ** (2.0 / 3.0))


def hertz_footprint(p: np.ndarray, fn: float) -> tuple[float, float]:
    """Return the Hertz contact's radius a = √(R_e δ_H) [m] (the ellipse's mean) and its peak
    pressure p0 = 3F/(2π a²) [Pa] under the force F [N], at the curvatures in ``p``."""
    if fn <= 0.0:
        return 0.0, 0.0
    K = float(hertz_constant(p))
    r_e = (K / (4.0 / 3.0 * float(p[HertzParams.e_star]))) ** 2
    a = math.sqrt(r_e * (fn / K) ** (2.0 / 3.0))
    return a, 3.0 * fn / (2.0 * math.pi * a * a)


def hertz_footprints(
    contact: ContactParams, fn: npt.ArrayLike, a_rel: npt.ArrayLike, b_rel: npt.ArrayLike
) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
    """Return the contact radius [m] and peak pressure [Pa] (:func:`hertz_footprint`) under each
    force ``fn`` [N] at the relative curvatures ``a_rel``, ``b_rel`` [1/m] (1/r − κ)."""
    p = _hertz_build(contact)
    f, a, b = np.broadcast_arrays(*(np.asarray(v, dtype=np.float64) for v in (fn, a_rel, b_rel)))
    radius, peak = np.zeros(f.shape), np.zeros(f.shape)
    for i in np.ndindex(f.shape):
        p[HertzParams.a], p[HertzParams.b] = a[i], b[i]
        radius[i], peak[i] = hertz_footprint(p, float(f[i]))
    return radius, peak


def _hertz_build(contact: ContactParams) -> np.ndarray:
    # (the curvatures of a 25 mm tool on a flat wall until the plant writes the contact's own)
    return new(
        HertzParams, k=contact.stiffness, c=contact.damping, e_star=contact.contact_modulus, a=40.0, b=40.0
    )


def _hertz_tangent(p: np.ndarray, fn: float) -> tuple[float, float]:
    K = float(hertz_constant(p))
    f = max(fn, 1e-9)
    # dδ/dF = 1/k + (2/3) F^(−1/3) K^(−2/3)
    return 1.0 / (1.0 / float(p[HertzParams.k]) + 2.0 / 3.0 * f ** (-1.0 / 3.0) * K ** (-2.0 / 3.0)), float(
        p[HertzParams.c]
    )


HERTZ = plugins.ContactLaw(
    name="hertz",
    params=HertzParams,
    build=_hertz_build,
    force=hertz_force,
    depth=hertz_depth,
    tangent=_hertz_tangent,
    doc="the tool's sphere on the wall's curvatures (Hertz, F ∝ δ^1.5), the pad in series",
    curvature_slot=HertzParams.a,
)
plugins.register(HERTZ)

#: The names a scenario's ``[contact] law`` may take are the registry's; this is the default.
DEFAULT_LAW: Literal["linear"] = "linear"
