"""The shell's material: Young's modulus, Poisson's ratio and density, with named presets.

The presets are typical room-temperature values of wrought alloys, rounded as handbooks give
them (e.g. ASM Handbook vol. 1 and 2; MatWeb's entries for the grades named). A real part's
values belong in ``[shell]``'s ``youngs_modulus_Pa``, ``poisson_ratio`` and ``density_kg_m3``,
which override the preset's one by one.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from polishbot.errors import ParameterError

__all__ = ["MATERIALS", "Material", "check_material"]


@dataclass(frozen=True)
class Material:
    """An isotropic elastic material (SI)."""

    youngs_modulus: float  #: E [Pa]
    poisson_ratio: float  #: ν
    density: float  #: ρ [kg/m³]


#: The named materials ([shell] material = "…").
MATERIALS: dict[str, Material] = {
    "steel": Material(210e9, 0.30, 7850.0),  # structural carbon steel (S235/S355, A36)
    "stainless": Material(193e9, 0.29, 8000.0),  # austenitic stainless, 304/316
    "aluminium": Material(69e9, 0.33, 2700.0),  # wrought aluminium, 6061-T6 / 5083
    "titanium": Material(114e9, 0.34, 4430.0),  # Ti-6Al-4V
    "copper": Material(117e9, 0.34, 8940.0),  # C11000
}
# the other spellings a user may write
MATERIALS["aluminum"] = MATERIALS["aluminium"]
MATERIALS["stainless-steel"] = MATERIALS["stainless_steel"] = MATERIALS["stainless"]


def check_material(prefix: str, m: Material) -> Material:
    """Return ``m``; raise :class:`ParameterError` naming ``prefix``'s key if a value breaks its
    rule: E > 0, −1 < ν < 0.5 (a stable isotropic solid), ρ > 0, all finite."""
    if not (math.isfinite(m.youngs_modulus) and m.youngs_modulus > 0.0):
        raise ParameterError(f"{prefix}youngs_modulus_Pa", m.youngs_modulus, "must be finite and > 0")
    if not (math.isfinite(m.poisson_ratio) and -1.0 < m.poisson_ratio < 0.5):
        raise ParameterError(
            f"{prefix}poisson_ratio", m.poisson_ratio, "must be in (-1, 0.5) (an isotropic solid's range)"
        )
    if not (math.isfinite(m.density) and m.density > 0.0):
        raise ParameterError(f"{prefix}density_kg_m3", m.density, "must be finite and > 0")
    return m
