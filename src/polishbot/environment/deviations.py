"""How a real part differs from its drawing: waviness, bumps and dents, a step, small sharp
features (a weld bead, a nub, a dent), mounting errors.

Each deviation is optional and seeded. Waviness, bumps, dents, steps and features are offsets δ(s) along
the wall's normal (positive into the free side, toward the tool), applied as
P'(s) = P(s) + δ(s)·n̂(s), with the tangent from dP'/ds = t̂ + δ'(s)·n̂ + δ(s)·dn̂/ds. The mount's
offset and tilt move the whole wall rigidly. All lengths in metres, angles in radians.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Literal

import numpy as np
import numpy.typing as npt
from pydantic import Field, model_validator

from polishbot._model import FrozenModel
from polishbot.environment.surface import Surface
from polishbot.errors import ParameterError

__all__ = ["Deviations", "Feature", "apply_normal_offset", "mount_error"]

Array = npt.NDArray[np.float64]
Offset = Callable[[Array], tuple[Array, Array]]  # s -> (δ, dδ/ds)


def apply_normal_offset(surface: Surface, offset: Offset, name: str | None = None) -> Surface:
    """Return ``surface`` with its wall moved by δ(s) along n̂ (δ > 0 toward the free side)."""
    s = surface.s
    t = surface.tangents
    n = np.stack([t[:, 1], -t[:, 0]], axis=1)
    delta, ddelta = offset(s)
    dn = np.gradient(n, s, axis=0)
    pts = surface.vertices + delta[:, None] * n
    tan = t + ddelta[:, None] * n + delta[:, None] * dn
    return surface.with_vertices(pts, tan, name)


def mount_error(surface: Surface, offset: tuple[float, float] = (0.0, 0.0), tilt: float = 0.0) -> Surface:
    """Return the wall rotated by ``tilt`` [rad] about its first point, then shifted by ``offset`` [m]."""
    c, s_ = math.cos(tilt), math.sin(tilt)
    rot = np.array([[c, -s_], [s_, c]])
    pivot = surface.vertices[0]
    pts = (surface.vertices - pivot) @ rot.T + pivot + np.asarray(offset)
    return surface.with_vertices(pts, surface.tangents @ rot.T)


#: The vertex spacing across a feature and a feature's width either side of it [m].
FEATURE_SPACING = 5e-5


class Feature(FrozenModel):
    """A small sharp feature of the real wall, a ring about the shell's axis: across the meridian
    a raised cosine δ(s) = ±h·½(1 + cos(2π(s − at)/w)) for |s − at| < w/2, its slope continuous
    and its curvature jumping at its edges. A ``bead`` (a weld bead) and a ``nub`` stand toward
    the tool (+h), a ``dent`` goes into the wall (−h); at a pole (``at_m = 0``) it is half of one.

    ``at_m``: its centre's arc length along the drawing's meridian from the near pole [m];
    ``height_m``: h [m]; ``width_m``: w, its base [m]."""

    kind: Literal["bead", "nub", "dent"]
    at_m: float = Field(ge=0, le=20.0, allow_inf_nan=False)
    height_m: float = Field(gt=0, le=0.01, allow_inf_nan=False)
    width_m: float = Field(ge=5e-4, le=0.2, allow_inf_nan=False)

    def offset(self, s: Array) -> tuple[Array, Array]:
        """Return (δ, dδ/ds) at arc lengths s [m]."""
        h = self.height_m if self.kind != "dent" else -self.height_m
        k = 2.0 * math.pi / self.width_m
        z = s - self.at_m
        on = np.abs(z) < 0.5 * self.width_m
        return np.where(on, 0.5 * h * (1.0 + np.cos(k * z)), 0.0), np.where(
            on, -0.5 * h * k * np.sin(k * z), 0.0
        )

    def describe(self) -> str:
        """Return the feature in words (mm), e.g. "a bead 1 mm high and 5 mm wide at s = 800 mm"."""
        return (
            f"a {self.kind} {self.height_m * 1e3:g} mm {'deep' if self.kind == 'dent' else 'high'} and "
            f"{self.width_m * 1e3:g} mm wide at s = {self.at_m * 1e3:g} mm"
        )


class Deviations(FrozenModel):
    """Deviations of the real wall from its drawing (all optional; SI; seeded).

    Parameters
    ----------
    waviness_amplitude, waviness_wavelength : float
        Sinusoidal waviness δ = A sin(2π s/λ + φ) [m]; φ drawn from the seed. 0 amplitude: off.
    bumps : int
        Number of Gaussian bumps and dents at random arc lengths (half bumps, half dents).
    bump_height, bump_width : float
        Peak height [m] and standard deviation along the wall [m] of each bump (at least 0.1 mm).
    step_at, step_height : float
        A step in the wall at arc length ``step_at`` [m] of height ``step_height`` [m] (e.g. a
        weld seam), spread over ``step_width`` [m] (at least 0.1 mm). 0 height: off.
    features : list of Feature
        Small sharp features at stated places (:class:`Feature`): weld beads, nubs, dents.
    offset_x, offset_y, tilt : float
        Mounting error: shift [m] and rotation [rad] of the whole part.
    seed : int
        Seed of every random choice here.
    """

    waviness_amplitude: float = Field(0.0, ge=0, le=0.05, allow_inf_nan=False)
    waviness_wavelength: float = Field(0.2, gt=0, le=20.0, allow_inf_nan=False)
    bumps: int = Field(0, ge=0, le=1000)
    bump_height: float = Field(0.002, ge=0, le=0.05, allow_inf_nan=False)
    bump_width: float = Field(0.01, ge=1e-4, le=1.0, allow_inf_nan=False)
    step_at: float = Field(0.0, ge=0, le=20.0, allow_inf_nan=False)
    step_height: float = Field(0.0, ge=-0.05, le=0.05, allow_inf_nan=False)
    step_width: float = Field(0.001, ge=1e-4, le=1.0, allow_inf_nan=False)
    features: tuple[Feature, ...] = Field((), max_length=100)
    offset_x: float = Field(0.0, ge=-0.1, le=0.1, allow_inf_nan=False)
    offset_y: float = Field(0.0, ge=-0.1, le=0.1, allow_inf_nan=False)
    tilt: float = Field(0.0, ge=-0.5, le=0.5, allow_inf_nan=False)
    seed: int = Field(0, ge=0, lt=2**63)

    @model_validator(mode="after")
    def _check(self) -> Deviations:
        if self.waviness_amplitude > 0.25 * self.waviness_wavelength:
            raise ParameterError(
                "waviness_amplitude",
                self.waviness_amplitude,
                f"must be at most a quarter of waviness_wavelength ({self.waviness_wavelength:g} m)",
            )
        return self

    def check(self, length: float) -> None:
        """Raise :class:`ParameterError` for a feature beyond a wall ``length`` [m] long (before
        any work; :meth:`apply` checks it too)."""
        for i, f in enumerate(self.features):
            if f.at_m > length:
                raise ParameterError(
                    f"features[{i}].at_m", f.at_m, f"lies beyond the wall ({length:g} m long)"
                )

    def apply(self, surface: Surface) -> Surface:
        """Return the deviated wall (the drawing ``surface`` is unchanged)."""
        rng = np.random.default_rng(self.seed)
        parts: list[Offset] = []
        if self.waviness_amplitude > 0:
            amp, lam, phase = self.waviness_amplitude, self.waviness_wavelength, rng.uniform(0, 2 * math.pi)
            k = 2 * math.pi / lam
            parts.append(lambda s: (amp * np.sin(k * s + phase), amp * k * np.cos(k * s + phase)))
        if self.bumps > 0:
            centres = rng.uniform(0.05, 0.95, self.bumps) * surface.length
            signs = np.where(np.arange(self.bumps) % 2 == 0, 1.0, -1.0)
            heights = signs * self.bump_height * rng.uniform(0.5, 1.0, self.bumps)
            w = self.bump_width

            def bumps(s: Array) -> tuple[Array, Array]:
                # Beyond 40 widths exp(-z²/2) is 0 in doubles; clipping there keeps z² finite.
                z = np.clip((s[:, None] - centres[None, :]) / w, -40.0, 40.0)
                g = np.exp(-0.5 * z * z) * heights[None, :]
                return g.sum(axis=1), (-z / w * g).sum(axis=1)

            parts.append(bumps)
        if self.step_height != 0.0:
            s0, h, w = self.step_at, self.step_height, self.step_width

            def step(s: Array) -> tuple[Array, Array]:
                z = np.clip((s - s0) / w, -0.5, 0.5) + 0.5  # 0 → 1 over the width
                smooth = z * z * (3 - 2 * z)
                dz = np.where(np.abs(s - s0) < 0.5 * w, 1.0 / w, 0.0)
                return h * smooth, h * 6 * z * (1 - z) * dz

            parts.append(step)
        if self.features:
            self.check(surface.length)
            parts.extend(f.offset for f in self.features)
            surface = _refined(surface, self.features)
        out = surface
        if parts:

            def total(s: Array) -> tuple[Array, Array]:
                d = np.zeros_like(s)
                dd = np.zeros_like(s)
                for f in parts:
                    a, b = f(s)
                    d += a
                    dd += b
                return d, dd

            out = apply_normal_offset(surface, total, f"{surface.name}+deviations")
        if self.offset_x or self.offset_y or self.tilt:
            out = mount_error(out, (self.offset_x, self.offset_y), self.tilt)
        return out


def _refined(surface: Surface, features: tuple[Feature, ...]) -> Surface:
    """Return ``surface`` with vertices every FEATURE_SPACING across each feature and a width
    either side (its own vertices kept), so that its edges are drawn sharp."""
    extra = [
        np.arange(max(0.0, f.at_m - f.width_m), min(surface.length, f.at_m + f.width_m), FEATURE_SPACING)
        for f in features
    ]
    s = np.unique(np.concatenate([surface.s, *extra]))
    return surface.with_vertices(surface.point(s), surface.tangent(s))
