"""The scan pass of a job on an unknown wall: the tool held clear, the big arm carries the
rangefinder array along its stroke while the mount's servo sweeps the beams, and every echo is
kept for the profile fit (:func:`polishbot.sensing.profile_fit.fit_profile`).

The big arm travels on a 7-phase S-curve (the planner's) over the stroke, or over the optional
``[workpiece]`` envelope's x range (the array's swing centre from its start to its end); the
forearm and the wrist stay folded and the tool is far from the wall, so the arm's dynamics
reduce to the slide's, tracked by computed torque: the scan is kinematic here (no contact, no
plant). The servo sweeps the mount's bisector back and forth between ``sweep_deg`` at
``sweep_rate_deg_s``: the beams see the wall ahead, above and behind, down to the axis. The
sensors are the job's, with their noise, dropouts and spikes, seeded from the scenario.

What the beams cannot see — a pole cap below the mount's line of sight, where the fitted σ
exceeds ``trust_sigma_m`` — the tool measures by touch, as a CMM does: after the pass it
approaches each pole along the axis, and the cap every ``probe_spacing_m`` along the fitted
normal, until the contact (``probe_time_s`` each, counted in the scan's time), and the caps are
completed from these points (:func:`~polishbot.sensing.profile_fit.complete_poles`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Annotated

import numpy as np
import numpy.typing as npt
from pydantic import Field

from polishbot._model import FrozenModel
from polishbot.environment import Surface
from polishbot.planning import plan_scurve
from polishbot.robot import RobotParams
from polishbot.sensing import ArrayGeometry, ArrayPose, RangefinderArray, SensorSpec

__all__ = ["ScanConfig", "ScanRecord", "scan_wall"]

Array = npt.NDArray[np.float64]


#: An angle of the servo's sweep [deg].
Degrees = Annotated[float, Field(ge=-360.0, le=360.0, allow_inf_nan=False)]


class ScanConfig(FrozenModel):
    """The scan pass (SI, degrees at the edge where named)."""

    speed_m_s: float = Field(0.06, gt=0, le=1.0, allow_inf_nan=False)
    accel_m_s2: float = Field(0.5, gt=0, le=10.0, allow_inf_nan=False)
    jerk_m_s3: float = Field(10.0, gt=0, le=1e4, allow_inf_nan=False)
    sweep_deg: tuple[Degrees, Degrees] = (-50.0, 230.0)
    sweep_rate_deg_s: float = Field(150.0, gt=0, le=3600.0, allow_inf_nan=False)
    knot_spacing_m: float = Field(0.02, ge=0.002, le=0.2, allow_inf_nan=False)
    trust_sigma_m: float = Field(0.0005, gt=0, le=0.05, allow_inf_nan=False)
    probe_spacing_m: float = Field(0.008, ge=0.001, le=0.1, allow_inf_nan=False)
    probe_time_s: float = Field(1.5, ge=0, le=60.0, allow_inf_nan=False)


@dataclass(frozen=True)
class ScanRecord:
    """The readings of a scan (faces, axes [m], ranges [m], times [s]) and its duration [s]."""

    faces: Array
    axes: Array
    ranges: Array
    times: Array
    duration: float
    faults: dict[str, int] = field(default_factory=dict)


def scan_wall(
    robot: RobotParams,
    real: Surface,
    config: ScanConfig,
    geometry: ArrayGeometry,
    sensor: SensorSpec,
    seed: int,
    dt: float,
    envelope_x: tuple[float, float] | None = None,
) -> ScanRecord:
    """Return the readings of the scan of ``real`` (see the module)."""
    lo, hi = robot.l1 + robot.d1_range[0], robot.l1 + robot.d1_range[1]
    if envelope_x is not None:
        lo = max(lo, envelope_x[0] - geometry.l0)
        hi = min(hi, envelope_x[1] - geometry.l0)
    stroke = max(hi - lo, 0.0)
    array = RangefinderArray(real.past_poles(), geometry, sensor, seed)
    faces: list[tuple[float, float]] = []
    axes: list[tuple[float, float]] = []
    ranges: list[float] = []
    times: list[float] = []
    faults = {"dropout": 0, "out_of_range": 0}
    if stroke <= 0.0:
        return ScanRecord(np.zeros((0, 2)), np.zeros((0, 2)), np.zeros(0), np.zeros(0), 0.0, faults)
    prof = plan_scurve(stroke, 0.0, 0.0, config.speed_m_s, config.accel_m_s2, config.jerk_m_s3)
    n = math.ceil(prof.duration / dt) + 1
    t = np.arange(n) * dt
    x = lo + np.asarray(prof.sample(t)[0])
    a0, a1 = (math.radians(v) for v in config.sweep_deg)
    span = a1 - a0
    period = 2.0 * span / math.radians(config.sweep_rate_deg_s)
    for k in range(n):
        phase = (t[k] % period) / period
        tri = 2.0 * phase if phase < 0.5 else 2.0 - 2.0 * phase
        for rd in array.step(float(t[k]), ArrayPose(float(x[k]), a0 + span * tri)):
            if rd.status == "ok" and rd.range is not None:
                faces.append(rd.face)
                axes.append(rd.axis)
                ranges.append(rd.range)
                times.append(rd.t)
            else:
                faults[rd.status] = faults.get(rd.status, 0) + 1
    return ScanRecord(
        np.asarray(faces, dtype=np.float64).reshape(-1, 2),
        np.asarray(axes, dtype=np.float64).reshape(-1, 2),
        np.asarray(ranges, dtype=np.float64),
        np.asarray(times, dtype=np.float64),
        float(prof.duration),
        faults,
    )
