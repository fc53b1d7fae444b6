"""The one place where units are converted.

Inside polishbot every quantity is SI (m, s, kg, N, rad). Millimetres, degrees, mm/s and
milliseconds appear only at the edges (config files, CLI options, plot labels, the paper's
tables) and pass through these functions. Each works on floats and numpy arrays alike.
"""

from __future__ import annotations

import math
from typing import TypeVar

import numpy as np
import numpy.typing as npt

__all__ = [
    "convert",
    "deg_to_rad",
    "m_to_mm",
    "m_to_um",
    "mm_to_m",
    "ms_to_s",
    "pa_to_mpa",
    "rad_to_deg",
    "s_to_ms",
    "um_to_m",
]

Num = TypeVar("Num", float, npt.NDArray[np.float64])

_MM_PER_M = 1000.0
_UM_PER_M = 1.0e6
_MS_PER_S = 1000.0
_PA_PER_MPA = 1e6
_DEG_PER_RAD = 180.0 / math.pi


def mm_to_m(value: Num) -> Num:
    """Return ``value`` [mm] in metres."""
    return value / _MM_PER_M


def m_to_mm(value: Num) -> Num:
    """Return ``value`` [m] in millimetres."""
    return value * _MM_PER_M


def um_to_m(value: Num) -> Num:
    """Return ``value`` [µm] in metres."""
    return value / _UM_PER_M


def m_to_um(value: Num) -> Num:
    """Return ``value`` [m] in micrometres."""
    return value * _UM_PER_M


def ms_to_s(value: Num) -> Num:
    """Return ``value`` [ms] in seconds."""
    return value / _MS_PER_S


def s_to_ms(value: Num) -> Num:
    """Return ``value`` [s] in milliseconds."""
    return value * _MS_PER_S


def deg_to_rad(value: Num) -> Num:
    """Return ``value`` [deg] in radians."""
    return value / _DEG_PER_RAD


def rad_to_deg(value: Num) -> Num:
    """Return ``value`` [rad] in degrees."""
    return value * _DEG_PER_RAD


def pa_to_mpa(value: Num) -> Num:
    """Return ``value`` [Pa] in megapascals."""
    return value / _PA_PER_MPA


#: The conversions from an SI unit to an edge's, by (SI unit, edge unit).
_EDGE = {
    ("m", "mm"): m_to_mm,
    ("m/s", "mm/s"): m_to_mm,
    ("m", "um"): m_to_um,
    ("rad", "deg"): rad_to_deg,
    ("rad/s", "deg/s"): rad_to_deg,
    ("s", "ms"): s_to_ms,
    ("Pa", "MPa"): pa_to_mpa,
}


def convert(value: Num, si: str, edge: str) -> Num:
    """Return ``value`` in the SI unit ``si`` in the edge's unit ``edge`` (the same unit: as is)."""
    if si == edge:
        return value
    try:
        return _EDGE[(si, edge)](value)
    except KeyError:
        raise ValueError(f"no conversion from {si!r} to {edge!r}") from None
