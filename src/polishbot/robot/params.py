"""Parameters of the polishing robot's main body (the d1-θ2-θ3 arm).

Table 1 of the paper ("Main technical parameters of the system") is missing from its text
(ERRATA item 8). The defaults below are assumptions, chosen for an arm that polishes the inner
wall of a thin shell about 626 mm in diameter and 1.2 m long (850 mm cylinder and two 2:1
heads), with the big arm running along the shell's axis:

* the forearm (l2 = 0.28 m) and wrist (l3 = 0.07 m) with a 25 mm tool reach the cylinder wall
  (radius 313 mm) at θ2 ≈ 51°, far from the straight-up singularity at θ2 = 90°;
* the big arm's stroke (1.5 m) covers the whole meridian, head to head;
* the masses are those of a light aluminium carriage (20 kg), a forearm with its drive (6 kg)
  and a wrist carrying a polishing spindle (4 kg), lumped at the link ends as in eqs. (2)–(4);
* the damping and actuator limits are typical of a ball-screw axis and two geared servo drives.

Every field is SI. See ``docs/robot.md`` for the geometry.
"""

from __future__ import annotations

import math
from functools import cached_property

import numpy as np
import numpy.typing as npt
from pydantic import Field, field_validator

from polishbot._model import FrozenModel

__all__ = ["RobotParams"]

Range = tuple[float, float]


class RobotParams(FrozenModel):
    """Immutable, validated parameters of the arm, all SI.

    Parameters
    ----------
    m1, m2, m3 : float
        Point masses of the big arm, forearm and wrist (with tool) at the link ends [kg].
    l1 : float
        Distance from the big arm's slide origin to the forearm joint at d1 = 0 [m].
    l2, l3 : float
        Lengths of the forearm and the wrist (wrist joint to tool centre) [m].
    c1 : float
        Viscous damping of the big arm's slide [N·s/m].
    c2, c3 : float
        Viscous damping of the forearm joint and of the (relative) wrist joint [N·m·s/rad].
    r : float
        Radius of the polishing tool's spherical head [m].
    g : float
        Gravitational acceleration along −y [m/s²].
    d1_range : (float, float)
        Stroke of the big arm, (min, max) [m].
    theta2_range, theta3_range : (float, float)
        Ranges of the absolute forearm and wrist angles from the x axis [rad].
    f1_max : float
        Force limit of the big arm's actuator [N].
    tau2_max, tau3_max : float
        Torque limits of the forearm and wrist motors (relative joints, u2 and u3) [N·m].
    v1_max : float
        Rated speed of the big arm's slide [m/s].
    w2_max, w3_max : float
        Rated speeds of the forearm and (relative) wrist joints [rad/s]. The rated speeds go
        into the exported URDF's limits; the loop moves the joints far below them (the feed is
        tens of mm/s) and does not enforce them.
    """

    m1: float = Field(20.0, gt=0, le=1000.0, allow_inf_nan=False, description="big-arm mass [kg]")
    m2: float = Field(6.0, gt=0, le=1000.0, allow_inf_nan=False, description="forearm mass [kg]")
    m3: float = Field(4.0, gt=0, le=1000.0, allow_inf_nan=False, description="wrist and tool mass [kg]")
    l1: float = Field(0.30, gt=0, le=10.0, allow_inf_nan=False, description="big-arm length [m]")
    l2: float = Field(0.28, gt=0, le=10.0, allow_inf_nan=False, description="forearm length [m]")
    l3: float = Field(0.07, gt=0, le=10.0, allow_inf_nan=False, description="wrist length [m]")
    c1: float = Field(40.0, ge=0, le=1e5, allow_inf_nan=False, description="slide damping [N·s/m]")
    c2: float = Field(1.5, ge=0, le=1e5, allow_inf_nan=False, description="forearm damping [N·m·s/rad]")
    c3: float = Field(0.5, ge=0, le=1e5, allow_inf_nan=False, description="wrist damping [N·m·s/rad]")
    r: float = Field(0.025, gt=0, le=1.0, allow_inf_nan=False, description="tool radius [m]")
    g: float = Field(9.81, ge=0, le=100.0, allow_inf_nan=False, description="gravity along -y [m/s²]")
    d1_range: Range = Field((0.0, 1.5), description="big-arm stroke [m]")
    theta2_range: Range = Field(
        (math.radians(-20.0), math.radians(200.0)), description="forearm angle range [rad]"
    )
    theta3_range: Range = Field(
        (math.radians(-20.0), math.radians(200.0)), description="absolute wrist angle range [rad]"
    )
    f1_max: float = Field(500.0, gt=0, le=1e6, allow_inf_nan=False, description="big-arm force limit [N]")
    tau2_max: float = Field(80.0, gt=0, le=1e5, allow_inf_nan=False, description="forearm torque limit [N·m]")
    tau3_max: float = Field(25.0, gt=0, le=1e5, allow_inf_nan=False, description="wrist torque limit [N·m]")
    v1_max: float = Field(0.5, gt=0, le=100.0, allow_inf_nan=False, description="big-arm rated speed [m/s]")
    w2_max: float = Field(3.0, gt=0, le=1e3, allow_inf_nan=False, description="forearm rated speed [rad/s]")
    w3_max: float = Field(6.0, gt=0, le=1e3, allow_inf_nan=False, description="wrist rated speed [rad/s]")

    @field_validator("d1_range", "theta2_range", "theta3_range")
    @classmethod
    def _check_range(cls, value: Range) -> Range:
        lo, hi = value
        if not (math.isfinite(lo) and math.isfinite(hi)):
            raise ValueError("bounds must be finite")
        if max(abs(lo), abs(hi)) > 10.0:
            raise ValueError("bounds must lie within ±10 (m for the stroke, rad for the angles)")
        if not lo < hi:
            raise ValueError("must be (min, max) with min < max")
        return value

    @cached_property
    def dynamics_array(self) -> npt.NDArray[np.float64]:
        """Return :attr:`dynamics_constants` as a float array, the compiled kernels' argument
        (a copy of the model's values: writing to it changes nothing but the kernels' results)."""
        # Writeable: numba's dispatch types a read-only array by a slow path (a third of a call).
        return np.array(self.dynamics_constants, dtype=np.float64)

    @cached_property
    def dynamics_constants(self) -> tuple[float, ...]:
        """Return (m1, m2, m3, l1, l2, l3, c1, c2, c3, g), the arguments of the generated code."""
        return (
            self.m1,
            self.m2,
            self.m3,
            self.l1,
            self.l2,
            self.l3,
            self.c1,
            self.c2,
            self.c3,
            self.g,
        )

    @property
    def reach(self) -> float:
        """Return the largest distance from the forearm joint to the tool centre, l2 + l3 [m]."""
        return self.l2 + self.l3
