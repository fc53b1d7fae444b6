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

One source: the cone range (:func:`cone_range_kernel`), a sensor's reading (:func:`measure`) and
the array's step at a control sample (:func:`array_step`: the readings that fall due, their
delivery after the latency) are kernels over named arrays (:data:`SENSOR`, :data:`GEOMETRY`,
:data:`READING`, :data:`ARRAY`). The compiled loop runs them compiled; :class:`RangefinderArray`
runs them compiled too (or in the interpreter), and hands the readings on as :class:`Reading`.
The oracle of the cone range is a dense brute force over the wall's segments (tests/sensing).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal

import numpy as np
import numpy.typing as npt
from pydantic import Field, model_validator

from polishbot._model import FrozenModel
from polishbot.environment import Surface
from polishbot.environment.surface import ray_kernel
from polishbot.errors import ParameterError
from polishbot.kernels import call, kernel
from polishbot.layout import Field as Slot
from polishbot.layout import layout, new, spec

__all__ = [
    "ARRAY",
    "GEOMETRY",
    "READING",
    "SENSOR",
    "STATUS_CODES",
    "ArrayGeometry",
    "ArrayPose",
    "RangefinderArray",
    "Reading",
    "SensorSpec",
    "array_step",
    "cone_range",
    "cone_range_kernel",
    "measure",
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


#: The readings' status by code.
STATUS_CODES = {"ok": 0, "dropout": 1, "out_of_range": 2}
#: A sensor's settings as the kernels take them (one row per sensor).
SENSOR = layout(
    "rangefinder settings",
    Slot("min_range", "m", "the blind zone"),
    Slot("max_range", "m", "the largest range"),
    Slot("half_angle", "rad", "the beam's half-angle α"),
    Slot("rate", "Hz", "the update rate"),
    Slot("latency", "s", "the delay to delivery"),
    Slot("noise", "m", "the Gaussian noise σ"),
    Slot("quantization", "m", "the resolution"),
    Slot("dropout", "", "the probability of no echo"),
    Slot("spike", "", "the probability of a multipath spike"),
    Slot("spike_min", "m", "the smallest extra path of a spike"),
    Slot("spike_max", "m", "the largest extra path of a spike"),
)
#: The array's geometry as the kernels take it.
GEOMETRY = layout(
    "rangefinder geometry",
    Slot("a", "m", "o' above the big arm"),
    Slot("l0", "m", "o' ahead of the forearm joint along x"),
    Slot("b", "m", "the sensors' length"),
    Slot("psi", "rad", "the angle between sensors 2 and 3"),
    Slot("x1", "m", "sensor 1 along x from the joint"),
)
#: One reading (a row of the queue, of the log of what the sensors did, of the estimator's input).
READING = layout(
    "rangefinder reading",
    Slot("delivered", "s", "when it is (in the queue) or was (in the log) delivered"),
    Slot("taken", "s", "when it was taken"),
    Slot("sensor", "", "the sensor (0, 1, 2)", "i8"),
    Slot("face_x", "m", "its face then, x"),
    Slot("face_y", "m", "its face then, y"),
    Slot("axis_x", "", "its beam's axis then, x"),
    Slot("axis_y", "", "its beam's axis then, y"),
    Slot("range", "m", "the range (+inf: no echo)"),
    Slot("status", "", "the status's code (STATUS_CODES)", "i8"),
)
#: The array's clocks and queue.
ARRAY = layout(
    "rangefinder array state",
    Slot("next_t", "s", "when each sensor takes its next reading", length=3),
    Slot("queued", "", "readings on their way (rows of the queue)", "i8"),
    Slot("logged", "", "readings delivered into the log since it was emptied", "i8"),
)


@kernel
def _nearest_in_cone(
    V: np.ndarray, step: int, ox: float, oy: float, ux: float, uy: float, cos_a: float, reach: float
) -> int:
    """Return the index of the nearest of every ``step``-th vertex inside the cone, or −1."""
    best = math.inf
    bi = -1
    for i in range(0, V.shape[0], step):
        wx, wy = V[i, 0] - ox, V[i, 1] - oy
        d = math.sqrt(wx * wx + wy * wy)
        if wx * ux + wy * uy >= cos_a * d and d <= reach and d < best:
            best, bi = d, i
    return bi


@kernel
def cone_range_kernel(
    V: np.ndarray, ox: float, oy: float, ux: float, uy: float, half_angle: float, max_range: float,
    coarse: int,
) -> tuple[int, float, float, float]:  # fmt: skip
    """Return (status, distance [m], x, y [m]) of the wall point nearest to the face (ox, oy)
    inside the beam of half-angle α about (ux, uy): status 1 a hit, 0 no hit.

    A coarse search over every ``coarse``-th vertex finds the neighbourhood; on the dense
    segments there, the nearest point of each segment inside the cone is exact: the cone (α <
    90°) is the intersection of two half-planes, so it cuts a segment in an interval, and the
    distance, convex along the segment, is least at the foot of the perpendicular clipped to that
    interval. Where no vertex lies in the cone (a thin sliver of wall between coarse vertices is
    looked for densely first), the nearer hit of its two edge rays (:func:`edge_rays`)."""
    cos_a = math.cos(half_angle)
    reach = max_range * 1.05 + 0.01
    n = V.shape[0]
    j = _nearest_in_cone(V, coarse, ox, oy, ux, uy, cos_a, reach)
    if j < 0:
        j = _nearest_in_cone(V, 1, ox, oy, ux, uy, cos_a, reach)
        if j < 0:
            return edge_rays(V, ox, oy, ux, uy, half_angle, max_range)
    lo, hi = max(j - coarse - 2, 0), min(j + coarse + 2, n - 1)
    c, s = math.cos(half_angle), math.sin(half_angle)
    erx, ery = c * ux + s * uy, -s * ux + c * uy
    elx, ely = c * ux - s * uy, s * ux + c * uy
    best = math.inf
    bx = by = 0.0
    for k in range(lo, hi):
        ax, ay = V[k, 0], V[k, 1]
        qx, qy = V[k + 1, 0], V[k + 1, 1]
        ex, ey = qx - ax, qy - ay
        wx, wy = ax - ox, ay - oy
        t_lo, t_hi = 0.0, 1.0
        for edge in range(2):
            if edge == 0:
                c0, c1 = erx * wy - ery * wx, erx * ey - ery * ex
            else:
                c0, c1 = wx * ely - wy * elx, ex * ely - ey * elx
            if c1 > 0.0:
                t_lo = max(t_lo, -c0 / c1)
            elif c1 < 0.0:
                t_hi = min(t_hi, -c0 / c1)
            elif c0 < 0.0:
                t_hi = -1.0
        if t_lo > t_hi:
            continue
        ee = ex * ex + ey * ey
        tau = -(wx * ex + wy * ey) / ee if ee > 0.0 else 0.0
        tau = t_lo if tau < t_lo else (t_hi if tau > t_hi else tau)
        px, py = ax + tau * ex, ay + tau * ey
        dx, dy = px - ox, py - oy
        d = math.sqrt(dx * dx + dy * dy)
        if d < best:
            best, bx, by = d, px, py
    if not math.isfinite(best) or best > reach:
        return 0, 0.0, 0.0, 0.0
    return 1, best, bx, by


@kernel
def edge_rays(
    V: np.ndarray, ox: float, oy: float, ux: float, uy: float, half_angle: float, max_range: float
) -> tuple[int, float, float, float]:
    """Return (status, distance [m], x, y [m]) of the nearer hit of the beam's two edge rays,
    at ±α about (ux, uy) (status 0: neither hits within ``max_range``)."""
    status, best, bx, by = 0, 0.0, 0.0, 0.0
    for sgn in (1.0, -1.0):
        c, s = math.cos(sgn * half_angle), math.sin(sgn * half_angle)
        dx, dy = c * ux - s * uy, s * ux + c * uy
        norm = math.sqrt(dx * dx + dy * dy)
        dx, dy = dx / norm, dy / norm
        k, t = ray_kernel(V, ox, oy, dx, dy, max_range)
        if k >= 0 and (status == 0 or t < best):
            status, best, bx, by = 1, t, ox + t * dx, oy + t * dy
    return status, best, bx, by


@kernel
def measure(
    i: int, t: float, fx: float, fy: float, ax: float, ay: float, shift: float, spec_: np.ndarray,
    blackouts: np.ndarray, V: np.ndarray, rng: np.random.Generator, row: np.ndarray,
) -> None:  # fmt: skip
    """Fill ``row`` (:data:`READING`, less its delivery) with sensor i's reading taken at t from
    the face (fx, fy) along (ax, ay), the wall ``V`` moved along y by ``shift``: every random
    number drawn every time (so that one sensor's fate does not shift another's), then the
    status, the range with its spike, noise and quantization."""
    S, R = SENSOR, READING
    sx, sy = fx, fy
    if shift != 0.0:  # a wall shifted by Δy is the given one seen from a face shifted by −Δy
        sx, sy = fx - 0.0, fy - shift
    status, dist, _, _ = cone_range_kernel(
        V, sx, sy, ax, ay, spec_[i, S.half_angle], spec_[i, S.max_range], COARSE
    )
    u_drop, u_spike, extra, noise = rng.random(), rng.random(), rng.random(), rng.standard_normal()
    row[R.taken], row[R.sensor] = t, i
    row[R.face_x], row[R.face_y], row[R.axis_x], row[R.axis_y] = fx, fy, ax, ay
    row[R.range] = math.inf
    if status == 0 or dist < spec_[i, S.min_range]:
        row[R.status] = 2.0
        return
    dark = False
    for b in range(blackouts.shape[0]):
        if blackouts[b, 0] <= t < blackouts[b, 1]:
            dark = True
    if u_drop < spec_[i, S.dropout] or dark:
        row[R.status] = 1.0
        return
    r = dist
    if u_spike < spec_[i, S.spike]:
        r += spec_[i, S.spike_min] + extra * (spec_[i, S.spike_max] - spec_[i, S.spike_min])
    r += spec_[i, S.noise] * noise
    q = spec_[i, S.quantization]
    if q > 0:
        r = round(r / q) * q
    if r > spec_[i, S.max_range] or r < spec_[i, S.min_range]:
        row[R.status] = 2.0
        return
    row[R.range], row[R.status] = r, 0.0


@kernel
def nothing_due(t: float, state: np.ndarray, queue: np.ndarray) -> bool:
    """Return whether at t [s] no sensor takes a reading and none is delivered (the step does
    nothing)."""
    A = ARRAY
    for i in range(3):
        if t + 1e-12 >= state[A.next_t + i]:
            return False
    return not (state[A.queued] > 0.0 and queue[0, READING.delivered] <= t + 1e-12)


@kernel
def array_step(
    t: float, jx: float, jy: float, mount: float, shift: float, state: np.ndarray, spec_: np.ndarray,
    geo: np.ndarray, blackouts: np.ndarray, V: np.ndarray, rng: np.random.Generator, queue: np.ndarray,
    log: np.ndarray, faces: np.ndarray, axes: np.ndarray,
) -> int:  # fmt: skip
    """Take the readings that fall due at t [s] with the forearm joint at (jx, jy) [m] and the
    mount at ``mount`` [rad] into the queue, and move those whose latency has passed into the
    log (rows from ``state[ARRAY.logged]``, their delivery time t); return how many were
    delivered. ``faces`` and ``axes`` (3, 2) receive the sensors' poses."""
    A, R, G = ARRAY, READING, GEOMETRY
    if nothing_due(t, state, queue):
        return 0
    psi, b = geo[G.psi], geo[G.b]
    computed = False
    for i in range(3):
        if t + 1e-12 >= state[A.next_t + i]:
            if not computed:  # the sensors' poses (sensor_poses)
                computed = True
                axes[0, 0], axes[0, 1] = 0.0, 1.0
                axes[1, 0], axes[1, 1] = math.cos(mount + 0.5 * psi), math.sin(mount + 0.5 * psi)
                axes[2, 0], axes[2, 1] = math.cos(mount - 0.5 * psi), math.sin(mount - 0.5 * psi)
                faces[0, 0], faces[0, 1] = (jx + geo[G.x1]) + b * axes[0, 0], jy + b * axes[0, 1]
                for m in range(1, 3):
                    faces[m, 0] = (jx + geo[G.l0]) + b * axes[m, 0]
                    faces[m, 1] = (jy + geo[G.a]) + b * axes[m, 1]
            n = int(state[A.queued])
            measure(
                i, t, faces[i, 0], faces[i, 1], axes[i, 0], axes[i, 1], shift, spec_, blackouts, V, rng,
                queue[n]
            )  # fmt: skip
            queue[n, R.delivered] = t + spec_[i, SENSOR.latency]
            state[A.queued] = n + 1
            state[A.next_t + i] += 1.0 / spec_[i, SENSOR.rate]
            if state[A.next_t + i] <= t:  # fell behind (large steps): resynchronize
                state[A.next_t + i] = t + 1.0 / spec_[i, SENSOR.rate]
    first = int(state[A.logged])
    count = 0
    nq = int(state[A.queued])
    width = queue.shape[1]
    while nq > 0 and queue[0, R.delivered] <= t + 1e-12:
        out = log[first + count]
        for c in range(width):
            out[c] = queue[0, c]
        out[R.delivered] = t
        for m in range(1, nq):
            for c in range(width):
                queue[m - 1, c] = queue[m, c]
        nq -= 1
        count += 1
    # Different latencies can deliver out of order: keep the queue sorted (stably).
    for m in range(1, nq):
        j = m
        while j > 0 and queue[j - 1, R.delivered] > queue[j, R.delivered]:
            for c in range(width):
                queue[j - 1, c], queue[j, c] = queue[j, c], queue[j - 1, c]
            j -= 1
    state[A.queued] = nq
    state[A.logged] = first + count
    return count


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
    surface: Surface, face: Array, axis: Array, half_angle: float, max_range: float, compiled: bool = True
) -> tuple[float, Array] | None:
    """Return (distance, point) of the wall point nearest to ``face`` inside the beam, or None
    (:func:`cone_range_kernel`). A face or axis that is not two finite numbers, a zero axis, α
    outside (0, π/2) or a range that is not finite and positive is refused before the kernel
    (:class:`~polishbot.errors.ParameterError`)."""
    fx, fy = _pair("face", face)
    ax, ay = _pair("axis", axis)
    if ax == 0.0 and ay == 0.0:
        raise ParameterError("axis", axis, "must not be zero")
    norm = math.sqrt(ax * ax + ay * ay)
    ax, ay = ax / norm, ay / norm
    alpha, reach = float(half_angle), float(max_range)
    if not 0.0 < alpha < 0.5 * math.pi:
        raise ParameterError("half_angle", half_angle, "must be in (0, π/2) rad")
    if not 0.0 < reach < math.inf:
        raise ParameterError("max_range", max_range, "must be finite and > 0")
    V = np.ascontiguousarray(surface.vertices, dtype=np.float64)
    status, dist, x, y = call(cone_range_kernel, V, fx, fy, ax, ay, alpha, reach, COARSE, compiled=compiled)
    return (float(dist), np.array((x, y))) if status == 1 else None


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


class RangefinderArray:
    """The three rangefinders: geometry, per-sensor specs and a seeded noise generator.

    Call :meth:`step` once per control sample with the time [s] and the array's pose; it takes
    the readings that fall due and returns those whose latency has passed (:func:`array_step`,
    compiled, or in the interpreter with ``compiled=False``).
    """

    def __init__(
        self,
        surface: Surface,
        geometry: ArrayGeometry | None = None,
        sensors: tuple[SensorSpec, SensorSpec, SensorSpec] | SensorSpec | None = None,
        seed: int = 0,
        blackouts: Sequence[tuple[float, float]] = (),
        compiled: bool = True,
    ) -> None:
        self.surface = surface
        self.geometry = geometry or ArrayGeometry()
        spec_ = sensors if sensors is not None else SensorSpec()
        self.sensors: tuple[SensorSpec, ...] = (spec_,) * 3 if isinstance(spec_, SensorSpec) else tuple(spec_)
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
        #: body; 0: as given).
        self.wall_shift_y = 0.0
        self.compiled = compiled
        self.vertices = np.ascontiguousarray(surface.vertices, dtype=np.float64)
        self.spec = np.array([_sensor_row(x) for x in self.sensors])
        g = self.geometry
        self.geo = new(GEOMETRY, a=g.a, l0=g.l0, b=g.b, psi=g.psi, x1=g.sensor1_x)
        self.blackout_table = np.array(self.blackouts, dtype=np.float64).reshape(-1, 2)
        self.reset()

    @property
    def pending(self) -> int:
        """Return the most readings that can be on their way at once."""
        return sum(math.ceil(x.latency * x.rate_hz) + 2 for x in self.sensors)

    def reset(self) -> None:
        """Restart the clocks, the delivery queue and the random generator (from the seed)."""
        self.rng = np.random.default_rng(self.seed)
        self.state = new(ARRAY)
        # Stagger the sensors within their periods so that they do not fire together.
        self.state[ARRAY.next_t : ARRAY.next_t + 3] = [
            k / (3.0 * s.rate_hz) for k, s in enumerate(self.sensors)
        ]
        self.queue = np.zeros((self.pending, spec(READING).size))
        self._log = np.zeros((self.pending + 3, spec(READING).size))
        self._faces, self._axes = np.zeros((3, 2)), np.zeros((3, 2))

    @property
    def next_time(self) -> list[float]:
        """Return when each sensor takes its next reading [s]."""
        return [float(x) for x in self.state[ARRAY.next_t : ARRAY.next_t + 3]]

    def step(self, t: float, pose: ArrayPose) -> list[Reading]:
        """Return the readings delivered at time t [s] (taken at their due times, then delayed)."""
        self.state[ARRAY.logged] = 0.0
        if nothing_due(t, self.state, self.queue):  # (in Python: cheaper than the call)
            return []
        count = call(
            array_step, float(t), float(pose.joint_x), float(pose.joint_y), float(pose.mount_angle),
            float(self.wall_shift_y), self.state, self.spec, self.geo, self.blackout_table, self.vertices,
            self.rng, self.queue, self._log, self._faces, self._axes, compiled=self.compiled,
        )  # fmt: skip
        return [reading_of(row) for row in self._log[: int(count)].tolist()]


def _sensor_row(x: SensorSpec) -> list[float]:
    return [
        x.min_range, x.max_range, x.beam_half_angle, x.rate_hz, x.latency, x.noise_std, x.quantization,
        x.dropout, x.spike, x.spike_min, x.spike_max,
    ]  # fmt: skip


_STATUS_NAMES = {code: name for name, code in STATUS_CODES.items()}


def reading_of(row: list[float]) -> Reading:
    """Return the :class:`Reading` of a row of :data:`READING`."""
    R = READING
    status = int(row[R.status])
    value = row[R.range] if status == 0 else None
    face, axis = (row[R.face_x], row[R.face_y]), (row[R.axis_x], row[R.axis_y])
    return Reading(int(row[R.sensor]), row[R.taken], face, axis, value, _STATUS_NAMES[status])  # type: ignore[arg-type]
