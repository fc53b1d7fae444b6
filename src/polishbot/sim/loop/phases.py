"""The phases of a pass and what the loop computes in them.

``approach`` (the tool moves along the drawing's normal toward the wall, at a speed scheduled on
the expected gap, slowing to a touch speed: :class:`ApproachParams`), ``landing`` (touched: the
force set point ramps to F_d, the feed at rest), ``polish`` (the planned S-curve feed advances one
sample per sample), ``retract`` (the tool leaves the wall along the normal on an S-curve within
the actuator limits: :class:`RetractParams`), then done. The kernels here are the arithmetic of
the phases' changes: where the retract starts from (:func:`retract_start`) and what the contact
measures of the wall at the touch (:func:`touch_measurement`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from polishbot._jitmath import remainder
from polishbot.kernels import kernel
from polishbot.planning import plan_scurve

__all__ = [
    "APPROACH", "LANDING", "PHASES", "POLISH", "RETRACT", "ApproachParams", "RetractParams",
    "retract_profile",
    "retract_start", "touch_measurement",
]  # fmt: skip

#: The phases by their code.
PHASES = ("approach", "landing", "polish", "retract")
APPROACH, LANDING, POLISH, RETRACT = range(4)


@dataclass(frozen=True)
class ApproachParams:
    """How the tool comes to the wall (SI).

    It starts ``standoff`` clear of the expected wall (the drawing, corrected by the sensors
    once they see it) along the normal at the pass's first point and moves in at
    v = clamp(``gain``·gap, ``touch_speed``, ``max_speed``), changing speed at most by ``accel``,
    until the contact force reaches ``touch_force``; then the force loop lands it (the set point
    ramps to F_d over ``ramp_s``) and the feed starts once the force has stayed within 5 % of
    F_d for 20 ms (or after ``max_landing_s``). It goes at most ``overrun`` past the expected
    wall looking for it.
    """

    standoff: float = 0.01
    max_speed: float = 0.02
    touch_speed: float = 0.002
    gain: float = 2.0
    accel: float = 0.2
    touch_force: float = 2.0
    ramp_s: float = 0.25
    max_landing_s: float = 1.5
    overrun: float = 0.015


@dataclass(frozen=True)
class RetractParams:
    """How the tool leaves the wall (SI): ``distance`` along the normal on an S-curve of
    ``speed``, ``accel`` and ``jerk``, then ``hold`` [s] at rest. If the feed was moving (an
    abort), it is brought to rest along the plan at ``stop_accel`` meanwhile, so that the arm is
    not stopped dead against a curving wall, nor carried far along it onto what stopped it (a
    bead's flank)."""

    distance: float = 0.02
    speed: float = 0.05
    accel: float = 1.0
    jerk: float = 100.0
    hold: float = 0.05
    stop_accel: float = 5.0


def retract_profile(params: RetractParams, dt: float) -> npt.NDArray[np.float64]:
    """Return the retract's distance [m] at each sample, the hold included."""
    prof = plan_scurve(params.distance, 0.0, 0.0, params.speed, params.accel, params.jerk)
    n = math.ceil((prof.duration + params.hold) / dt) + 1
    pos, _, _, _ = prof.sample(np.arange(n) * dt)
    return np.minimum(np.asarray(pos, dtype=np.float64), params.distance)


@kernel
def retract_start(
    cx: float, cy: float, s: float, v: float, px: float, py: float, nx: float, ny: float,
    off: float, g_tool: float, gamma: float,
) -> tuple[float, float, float, float, float]:  # fmt: skip
    """Return the retract's start: the plan's arc length [m] and feed [m/s] then, the tool
    centre's distance [m] from the corrected wall point along the tool's normal (so that the
    retract's reference starts where the tool is), the wall's offset and the tool angle's
    correction to the plan's."""
    ntx, nty = math.sin(g_tool), -math.cos(g_tool)
    dist = (cx - (px - off * nx)) * ntx + (cy - (py - off * ny)) * nty
    return s, v, dist, off, g_tool - gamma


@kernel
def touch_measurement(
    comp: float, r: float, cx: float, cy: float, nxc: float, nyc: float,
    px: float, py: float, nx: float, ny: float, gamma: float,
) -> tuple[float, float]:  # fmt: skip
    """Return the wall's offset from the drawing [m] and the angle correction [rad] that the
    contact measures: the wall point is the tool centre less the radius and the pad's
    compression ``comp`` (the contact law's depth at the force felt) along the contact's normal."""
    wx, wy = cx - (r - comp) * nxc, cy - (r - comp) * nyc
    return (px - wx) * nx + (py - wy) * ny, remainder(math.atan2(nxc, -nyc) - gamma, 2.0 * math.pi)
