"""The wall's flexible modes under the tool.

The thin shell's wall under the tool moves along its normal by w = Σ_j w_j, the sum of
:data:`N_WALL` oscillators driven by the same contact force F_n. Oscillator j has a compliance
a_j [m/N] (its static deflection per newton), an angular frequency ω_j and a damping ratio ζ_j:

    ẅ_j = −ω_j² (w_j + a_j F_n) − 2 ζ_j ω_j ẇ_j,

that is m_j ẅ_j + c_j ẇ_j + k_j w_j = −F_n with k_j = 1/a_j, m_j = 1/(a_j ω_j²),
c_j = 2 ζ_j m_j ω_j. An oscillator of zero compliance does not move. The penetration is measured
against the moved wall (d − w); w is the job's measured "vibration".

The shell's wall (:meth:`polishbot.shell.ShellSolution.wall_at`) takes, at each place, the mode
that gives the largest share of the static compliance there, the next one where it matters, and
the rest of the static compliance; the constant ``[wall_mode]`` is one oscillator (defaults,
documented assumptions: f_s = 120 Hz, ζ_s = 0.02, m_s = 3 kg).

Compliances and frequencies are interpolated linearly between the wall's vertices, so an
oscillator fades in where its mode begins to matter.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
from pydantic import Field

from polishbot._model import FrozenModel

__all__ = ["N_WALL", "WallModeParams", "WallModes"]

Array = npt.NDArray[np.float64]

#: The wall's oscillators at a place: the dominant mode, the next one, and the rest.
N_WALL = 3


@dataclass(frozen=True)
class WallModes:
    """The wall's oscillators at each vertex of the wall (SI).

    Attributes
    ----------
    compliance:
        a_j [m/N], shape (n, :data:`N_WALL`), finite and >= 0, some > 0 at every vertex.
    omega:
        ω_j [rad/s], shape (n, N_WALL), finite and > 0.
    zeta:
        ζ_j, shape (n, N_WALL), in [0, 1).
    hz:
        The frequency reported at each vertex (the shell's dominant mode there) [Hz], shape (n,).
    """

    compliance: Array
    omega: Array
    zeta: Array
    hz: Array

    def __post_init__(self) -> None:
        given = (self.compliance, self.omega, self.zeta, self.hz)
        a, w, z, f = (np.asarray(x, dtype=np.float64) for x in given)
        n = f.shape[0] if f.ndim == 1 else -1
        shape = (n, N_WALL)
        ok = (
            n > 0
            and a.shape == shape and w.shape == shape and z.shape == shape
            and all(np.isfinite(x).all() for x in (a, w, z, f))
            and (a >= 0.0).all() and (a.sum(axis=1) > 0.0).all()
            and (w > 0.0).all() and (z >= 0.0).all() and (z < 1.0).all() and (f > 0.0).all()
        )  # fmt: skip
        if not ok:
            raise ValueError(
                f"the wall's modes are (n, {N_WALL}) finite compliances >= 0 (some > 0 at each vertex),"
                f" frequencies > 0 and damping ratios in [0, 1), and (n,) frequencies > 0; not"
                f" {a.shape}, {w.shape}, {z.shape}, {f.shape}"
            )

    @property
    def static(self) -> Array:
        """Return the static compliance at each vertex, Σ_j a_j [m/N], shape (n,)."""
        return np.asarray(self.compliance, dtype=np.float64).sum(axis=1)  # type: ignore[no-any-return]


class WallModeParams(FrozenModel):
    """The wall's flexible mode under the tool (SI): the constant ``[wall_mode]``."""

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

    def modes(self, n: int) -> WallModes:
        """Return this one mode at each of ``n`` vertices (the other oscillators still)."""
        a = np.zeros((n, N_WALL))
        a[:, 0] = 1.0 / self.stiffness
        omega = np.full((n, N_WALL), 2.0 * math.pi * self.frequency)
        zeta = np.full((n, N_WALL), self.damping_ratio)
        return WallModes(a, omega, zeta, np.full(n, self.frequency))
