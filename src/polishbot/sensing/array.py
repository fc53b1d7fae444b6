"""The ultrasonic rangefinder array on the big arm (Fig. 2).

Geometry (all in the arm's xoy plane, SI; see docs/sensing.md for a figure)::

    J = (d1 + l1, 0)                     the big-arm–forearm joint (moves with d1)
    sensor 1: base J + (x1, 0), axis +y  fixed on the big arm, looking along y
    o' = J + (l0, a)                     the swing centre of the servo-driven mount
    sensors 2, 3: base o', axes at φ ± ψ/2 from the x axis, φ the mount's (servo) angle
    each sensor's face is ``b`` (its length) from its base along its axis

A sensor answers with the distance to the nearest wall point inside its beam (a cone of
half-angle α about its axis) within [min_range, max_range], at its own rate (ultrasonic: 20-50
Hz, below the 1 kHz control loop) and after a latency. Its reading carries Gaussian noise, is
quantized, may be lost (no echo) or replaced by a multipath spike (a later echo). Every random
draw comes from the array's seeded generator.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal

import numpy as np
import numpy.typing as npt
from pydantic import Field, model_validator

from polishbot._model import FrozenModel
from polishbot.environment import Surface
from polishbot.errors import ParameterError

__all__ = [
    "ArrayGeometry",
    "ArrayPose",
    "RangefinderArray",
    "Reading",
    "SensorSpec",
    "cone_range",
    "cone_range_reference",
    "sensor_poses",
]

Array = npt.NDArray[np.float64]
Status = Literal["ok", "dropout", "out_of_range"]
#: Stride of the coarse vertex search before the exact search on the dense segments nearby.
COARSE = 6


class SensorSpec(FrozenModel):
    """One ultrasonic rangefinder (SI: m, s, rad, Hz)."""

    min_range: float = Field(0.03, ge=0, le=10.0, allow_inf_nan=False, description="blind zone [m]")
    max_range: float = Field(0.8, gt=0, le=20.0, allow_inf_nan=False, description="largest range [m]")
    beam_half_angle: float = Field(math.radians(8.0), gt=0, lt=math.pi / 2, description="α [rad]")
    rate_hz: float = Field(40.0, gt=0, le=1000, description="update rate [Hz]")
    latency: float = Field(0.005, ge=0, le=1.0, description="delay to delivery [s]")
    noise_std: float = Field(0.001, ge=0, le=0.5, allow_inf_nan=False, description="Gaussian noise σ [m]")
    quantization: float = Field(0.0003, ge=0, le=0.01, allow_inf_nan=False, description="resolution [m]")
    dropout: float = Field(0.0, ge=0, le=1, description="probability of no echo")
    spike: float = Field(0.0, ge=0, le=1, description="probability of a multipath spike")
    spike_min: float = Field(0.02, ge=0, le=10.0, description="smallest extra path of a spike [m]")
    spike_max: float = Field(0.2, ge=0, le=10.0, description="largest extra path of a spike [m]")

    @model_validator(mode="after")
    def _check(self) -> SensorSpec:
        if self.min_range >= self.max_range:
            raise ParameterError(
                "min_range", self.min_range, f"must be below max_range ({self.max_range:g} m)"
            )
        if self.spike_min > self.spike_max:
            raise ParameterError(
                "spike_min", self.spike_min, f"must not exceed spike_max ({self.spike_max:g} m)"
            )
        return self


class ArrayGeometry(FrozenModel):
    """Where the three sensors sit on the big arm (Fig. 2), SI."""

    a: float = Field(0.06, ge=0, le=1.0, allow_inf_nan=False, description="o' above the big arm [m]")
    l0: float = Field(
        0.15, ge=-1.0, le=1.0, allow_inf_nan=False, description="o' ahead of the forearm joint along x [m]"
    )
    b: float = Field(0.04, ge=0, le=0.5, allow_inf_nan=False, description="sensor length [m]")
    psi: float = Field(
        math.radians(30.0), gt=0, lt=math.pi, description="angle between sensors 2 and 3 [rad]"
    )
    x1: float | None = Field(
        None,
        ge=-1.0,
        le=1.0,
        allow_inf_nan=False,
        description="sensor 1 along x from the joint [m]; default l0",
    )

    @property
    def sensor1_x(self) -> float:
        """Return x1, sensor 1's offset along x from the forearm joint [m]."""
        return self.l0 if self.x1 is None else self.x1


@dataclass(frozen=True)
class ArrayPose:
    """The array's pose: the forearm joint J = (joint_x, joint_y) [m] and the mount angle φ [rad].

    On the robot joint_y = 0 (the big arm runs along the x axis); a scan of a new workpiece may
    carry the array at other heights.
    """

    joint_x: float
    mount_angle: float = math.pi / 2
    joint_y: float = 0.0


@dataclass(frozen=True)
class Reading:
    """One reading: the sensor (0, 1, 2), when it was taken [s], its face and axis then [m],
    the range [m] (None without an echo) and its status."""

    sensor: int
    t: float
    face: tuple[float, float]
    axis: tuple[float, float]
    range: float | None
    status: Status


def sensor_poses(geometry: ArrayGeometry, pose: ArrayPose) -> tuple[Array, Array]:
    """Return the faces (3, 2) [m] and unit axes (3, 2) of the three sensors at ``pose``."""
    g = geometry
    jx = pose.joint_x
    axes = np.array(
        [
            [0.0, 1.0],
            [math.cos(pose.mount_angle + 0.5 * g.psi), math.sin(pose.mount_angle + 0.5 * g.psi)],
            [math.cos(pose.mount_angle - 0.5 * g.psi), math.sin(pose.mount_angle - 0.5 * g.psi)],
        ]
    )
    jy = pose.joint_y
    bases = np.array([[jx + g.sensor1_x, jy], [jx + g.l0, jy + g.a], [jx + g.l0, jy + g.a]])
    return bases + g.b * axes, axes


def cone_range(
    surface: Surface, face: Array, axis: Array, half_angle: float, max_range: float
) -> tuple[float, Array] | None:
    """Return (distance, point) of the wall point nearest to ``face`` inside the beam, or None.

    Compiled (:mod:`polishbot.sensing._cone_kernel`): the same numbers as
    :func:`cone_range_reference`, bit for bit, which it falls back to when no vertex lies in
    the cone (the beam's edge rays). A face or axis that is not two finite numbers, a zero axis,
    α outside (0, π/2) or a range that is not finite and positive is refused before the kernel
    (:class:`~polishbot.errors.ParameterError`).
    """
    from polishbot.sensing._cone_kernel import cone_range_kernel

    fx, fy = _pair("face", face)
    ax, ay = _pair("axis", axis)
    if ax == 0.0 and ay == 0.0:
        raise ParameterError("axis", axis, "must not be zero")
    alpha, reach = float(half_angle), float(max_range)
    if not 0.0 < alpha < 0.5 * math.pi:
        raise ParameterError("half_angle", half_angle, "must be in (0, π/2) rad")
    if not 0.0 < reach < math.inf:
        raise ParameterError("max_range", max_range, "must be finite and > 0")
    status, dist, x, y = cone_range_kernel(surface.vertices, fx, fy, ax, ay, alpha, reach, COARSE)
    return (dist, np.array((x, y))) if status == 1 else None


def _pair(name: str, value: Array | Sequence[float]) -> tuple[float, float]:
    """Return a 2-vector as two finite floats, or raise :class:`ParameterError` naming it."""
    try:
        arr = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise ParameterError(name, value, "must be two numbers (x, y) [m]") from None
    if arr.shape != (2,):
        raise ParameterError(name, value, "must be two numbers (x, y) [m]")
    x, y = float(arr[0]), float(arr[1])
    if not math.isfinite(x + y):
        raise ParameterError(name, value, "must be finite (no NaN or inf)")
    return x, y


def cone_range_reference(
    surface: Surface, face: Array, axis: Array, half_angle: float, max_range: float
) -> tuple[float, Array] | None:
    """Return :func:`cone_range` in numpy and plain floats (the compiled one's reference).

    The beam is the cone of half-angle α about ``axis``. A coarse search over every sixth
    vertex finds the neighbourhood; on the dense segments there, the nearest point of each
    segment inside the cone is exact: the cone (α < 90°) is the intersection of two half-planes,
    so it cuts a segment in an interval, and the distance, convex along the segment, is least
    at the foot of the perpendicular clipped to that interval. (Lengths as √(x² + y²) and dot
    products written out, so that the compiled kernel's arithmetic is the same.)
    """
    v = surface.vertices
    coarse = v[::COARSE]
    w = coarse - face
    dist = np.sqrt(w[:, 0] * w[:, 0] + w[:, 1] * w[:, 1])
    cos_a = math.cos(half_angle)
    inside = (w[:, 0] * axis[0] + w[:, 1] * axis[1] >= cos_a * dist) & (dist <= max_range * 1.05 + 0.01)
    if not inside.any():
        # A thin sliver of wall may sit inside the cone between coarse vertices: look densely.
        w = v - face
        dist = np.sqrt(w[:, 0] * w[:, 0] + w[:, 1] * w[:, 1])
        inside = (w[:, 0] * axis[0] + w[:, 1] * axis[1] >= cos_a * dist) & (dist <= max_range * 1.05 + 0.01)
        if not inside.any():
            return _edge_only(surface, face, axis, half_angle, max_range)
        j = int(np.argmin(np.where(inside, dist, np.inf)))
    else:
        j = COARSE * int(np.argmin(np.where(inside, dist, np.inf)))
    lo, hi = max(j - COARSE - 2, 0), min(j + COARSE + 2, len(v) - 1)
    return _segments_in_cone(v[lo:hi], v[lo + 1 : hi + 1], face, axis, half_angle, max_range)


def _edge_only(
    surface: Surface, face: Array, axis: Array, half_angle: float, max_range: float
) -> tuple[float, Array] | None:
    """Return the nearest hit of the beam's edge rays when no vertex lies in the cone (each ray
    by ``Surface.intersect_ray``; compiled: ``_cone_kernel.edge_rays``, the same numbers)."""
    best: tuple[float, Array] | None = None
    for sgn in (1.0, -1.0):
        c, s = math.cos(sgn * half_angle), math.sin(sgn * half_angle)
        d = np.array([c * axis[0] - s * axis[1], s * axis[0] + c * axis[1]])
        ray = surface.intersect_ray(face, d, max_range)
        if ray is not None and (best is None or ray.distance < best[0]):
            best = (ray.distance, ray.point)
    return best


def _segments_in_cone(
    a: Array, b: Array, o: Array, u: Array, half_angle: float, max_range: float
) -> tuple[float, Array] | None:
    # Plain floats: on a dozen segments this is several times faster than numpy.
    ox, oy = float(o[0]), float(o[1])
    ux, uy = float(u[0]), float(u[1])
    c, s = math.cos(half_angle), math.sin(half_angle)
    erx, ery = c * ux + s * uy, -s * ux + c * uy  # right edge: cross(e_r, w) >= 0
    elx, ely = c * ux - s * uy, s * ux + c * uy  # left edge: cross(w, e_l) >= 0
    best = math.inf
    bx = by = 0.0
    for (ax, ay), (qx, qy) in zip(a.tolist(), b.tolist(), strict=True):
        ex, ey = qx - ax, qy - ay
        wx, wy = ax - ox, ay - oy
        lo, hi = 0.0, 1.0
        for c0, c1 in (
            (erx * wy - ery * wx, erx * ey - ery * ex),
            (wx * ely - wy * elx, ex * ely - ey * elx),
        ):
            if c1 > 0.0:
                lo = max(lo, -c0 / c1)
            elif c1 < 0.0:
                hi = min(hi, -c0 / c1)
            elif c0 < 0.0:
                hi = -1.0
        if lo > hi:
            continue
        ee = ex * ex + ey * ey
        tau = -(wx * ex + wy * ey) / ee if ee > 0.0 else 0.0
        tau = lo if tau < lo else (hi if tau > hi else tau)
        px, py = ax + tau * ex, ay + tau * ey
        dx, dy = px - ox, py - oy
        d = math.sqrt(dx * dx + dy * dy)
        if d < best:
            best, bx, by = d, px, py
    if not math.isfinite(best) or best > max_range * 1.05 + 0.01:
        return None
    return best, np.array((bx, by))


class RangefinderArray:
    """The three rangefinders: geometry, per-sensor specs and a seeded noise generator.

    Call :meth:`step` once per control sample with the time [s] and the array's pose; it takes
    the readings that fall due and returns those whose latency has passed.
    """

    def __init__(
        self,
        surface: Surface,
        geometry: ArrayGeometry | None = None,
        sensors: tuple[SensorSpec, SensorSpec, SensorSpec] | SensorSpec | None = None,
        seed: int = 0,
        blackouts: Sequence[tuple[float, float]] = (),
    ) -> None:
        self.surface = surface
        self.geometry = geometry or ArrayGeometry()
        spec = sensors if sensors is not None else SensorSpec()
        self.sensors: tuple[SensorSpec, ...] = (spec,) * 3 if isinstance(spec, SensorSpec) else tuple(spec)
        if len(self.sensors) != 3:
            raise ValueError("sensors must be one SensorSpec or three")
        self.seed = seed
        for t0, t1 in blackouts:
            if not (math.isfinite(t0) and math.isfinite(t1) and t1 >= t0):
                raise ParameterError(
                    "blackouts", (t0, t1), "each must be finite [start_s, end_s], end >= start"
                )
        #: Intervals [s] during which no sensor hears an echo (a burst of dropouts, e.g. a
        #: splash of polishing slurry); readings taken then are reported as dropouts.
        self.blackouts = tuple((float(a), float(b)) for a, b in blackouts)
        #: The wall moved along y [m] from ``surface`` (the shell's runout on the turning deputy
        #: body, set by the loop each sample; 0: as given).
        self.wall_shift_y = 0.0
        self.reset()

    def reset(self) -> None:
        """Restart the clocks, the delivery queue and the random generator (from the seed)."""
        self.rng = np.random.default_rng(self.seed)
        # Stagger the sensors within their periods so that they do not fire together.
        self.next_time = [k / (3.0 * spec.rate_hz) for k, spec in enumerate(self.sensors)]
        self.queue: deque[tuple[float, Reading]] = deque()

    def measure(self, k: int, face: Array, axis: Array, t: float) -> Reading:
        """Return sensor k's reading taken now from ``face`` along ``axis`` (noise included)."""
        spec = self.sensors[k]
        # A wall shifted by Δy is the given one seen from a face shifted by −Δy.
        seen_from = face if self.wall_shift_y == 0.0 else face - np.array([0.0, self.wall_shift_y])
        hit = cone_range(self.surface, seen_from, axis, spec.beam_half_angle, spec.max_range)
        # Draw every random number every time, so that one sensor's fate does not shift another's.
        draws = (self.rng.random(), self.rng.random(), self.rng.random(), self.rng.standard_normal())
        return self.reading(k, t, face, axis, None if hit is None else hit[0], draws)

    def reading(
        self, k: int, t: float, face: Array | Sequence[float], axis: Array | Sequence[float],
        hit: float | None, draws: tuple[float, float, float, float],
    ) -> Reading:  # fmt: skip
        """Return sensor k's reading at time t of a beam whose nearest wall lies ``hit`` [m] away
        (None: none), given the four random numbers drawn for it (dropout, spike, spike's length,
        noise): the status, then the range with its spike, noise and quantization."""
        spec = self.sensors[k]
        f = (float(face[0]), float(face[1]))
        ax = (float(axis[0]), float(axis[1]))
        u_drop, u_spike, extra, noise = draws
        if hit is None or hit < spec.min_range:
            return Reading(k, t, f, ax, None, "out_of_range")
        if u_drop < spec.dropout or any(a <= t < b for a, b in self.blackouts):
            return Reading(k, t, f, ax, None, "dropout")
        r = hit
        if u_spike < spec.spike:
            r += spec.spike_min + extra * (spec.spike_max - spec.spike_min)
        r += spec.noise_std * noise
        if spec.quantization > 0:
            r = round(r / spec.quantization) * spec.quantization
        if r > spec.max_range or r < spec.min_range:
            return Reading(k, t, f, ax, None, "out_of_range")
        return Reading(k, t, f, ax, r, "ok")

    def step(self, t: float, pose: ArrayPose) -> list[Reading]:
        """Return the readings delivered at time t [s] (taken at their due times, then delayed)."""
        faces: Array | None = None
        axes: Array | None = None
        for k, spec in enumerate(self.sensors):
            if t + 1e-12 >= self.next_time[k]:
                if faces is None:
                    faces, axes = sensor_poses(self.geometry, pose)
                assert axes is not None
                reading = self.measure(k, faces[k], axes[k], t)
                self.queue.append((t + spec.latency, reading))
                self.next_time[k] += 1.0 / spec.rate_hz
                if self.next_time[k] <= t:  # fell behind (large steps): resynchronize
                    self.next_time[k] = t + 1.0 / spec.rate_hz
        out = []
        while self.queue and self.queue[0][0] <= t + 1e-12:
            out.append(self.queue.popleft()[1])
        if len(self.queue) > 1:
            # Different latencies can deliver out of order; keep the queue sorted.
            self.queue = deque(sorted(self.queue, key=lambda item: item[0]))
        return out
