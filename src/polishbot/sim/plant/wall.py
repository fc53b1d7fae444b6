"""The wall's flexible mode under the tool.

The thin shell's wall under the tool moves along its normal by w, a single mode of modal mass
m_s, frequency f_s and damping ζ_s, driven by the contact force: m_s ẅ + c_s ẇ + k_s w = −F_n.
The penetration is measured against the moved wall (d − w). Its vibration is the measured
"vibration" of the job. Defaults (documented assumptions): f_s = 120 Hz, ζ_s = 0.02, m_s = 3 kg.
"""

from __future__ import annotations

import math

from pydantic import Field

from polishbot._model import FrozenModel

__all__ = ["WallModeParams"]


class WallModeParams(FrozenModel):
    """The wall's flexible mode under the tool (SI)."""

    modal_mass: float = Field(3.0, gt=0, le=1e4, allow_inf_nan=False, description="m_s [kg]")
    frequency: float = Field(120.0, ge=1.0, le=2000.0, allow_inf_nan=False, description="f_s [Hz]")
    damping_ratio: float = Field(0.02, ge=0, lt=1, allow_inf_nan=False, description="ζ_s")

    @property
    def stiffness(self) -> float:
        """Return k_s = m_s (2π f_s)² [N/m]."""
        return self.modal_mass * (2.0 * math.pi * self.frequency) ** 2

    @property
    def damping(self) -> float:
        """Return c_s = 2 ζ_s m_s 2π f_s [N·s/m]."""
        return 2.0 * self.damping_ratio * self.modal_mass * 2.0 * math.pi * self.frequency
