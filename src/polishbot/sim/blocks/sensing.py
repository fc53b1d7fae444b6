"""The sensing block: the rangefinders, the estimator and the tracks of the wall's difference
from the drawing, stepped once per control sample.

Each sample the mount's servo aims the bisector of sensors 2 and 3 at the planned point
``look_ahead`` [s] ahead; the array takes the readings that fall due; every ``estimate_every``
samples the estimator is asked where the drawing's normal through the planned point meets the
wall. A valid, fresh estimate is offered to two tracks (:mod:`~polishbot.sim.blocks.tracker`):
the wall's offset from the drawing along its normal (σ: the estimate's σ_d) and the tool angle's
correction (σ: σ_γ). What the tracks output moves the planned point along the normal and turns
the tool; an estimate that disagrees with its track is held back (``estimate_rejected``), never
for being far from the drawing.

Once the tool touches, the contact itself measures the wall where the tool is
(:meth:`SensingBlock.touch`): the tool centre less its radius and the pad's compression F_n/k
along the contact's normal — the direction of the force sensor's normal component, the friction
along the sliding taken out — gives the wall's offset and angle there, and these measurements
are authoritative: they anchor the tracks. While the tool touches (a contact measurement within
the last query interval), the rangefinders' estimates are not offered to the tracks: they are
asked about the very point the contact measures ten times finer, and where they are biased (past
a knuckle, by millimetres) they would only pull the track off; they speak again as soon as the
contact is lost. (At the near pole the mount sits beyond the pole, outside the part: its
estimates there are tens of degrees off while claiming a fraction of a degree;
docs/simulation.md.)
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cached_property
from typing import cast

import numpy as np
import numpy.typing as npt

from polishbot.sensing import ArrayPose, RangefinderArray, WallEstimator
from polishbot.sim.blocks.tracker import Track, TrackParams

__all__ = ["READING_COLUMNS", "STATUS_CODES", "SensingBlock", "SensingLoop", "SensingOutput"]

#: The columns of the readings' log: when the reading was taken and delivered [s], the sensor
#: (0, 1, 2), its face (x, y) and beam axis (x, y) then [m], the range [m] (+inf: no echo) and
#: the status's code (:data:`STATUS_CODES`).
READING_COLUMNS = (
    "t_taken",
    "t_delivered",
    "sensor",
    "face_x",
    "face_y",
    "axis_x",
    "axis_y",
    "range",
    "status",
)
#: The readings' status by code.
STATUS_CODES = {"ok": 0, "dropout": 1, "out_of_range": 2}


@dataclass
class SensingLoop:
    """The rangefinder array and the estimator in the loop, and how the loop uses them.

    ``estimate_every`` control samples between queries; ``correct_distance``: the sensed offset
    moves the planned point (else only the tool angle follows the sensors); ``look_ahead`` [s]:
    the mount aims this far ahead along the plan. ``distance`` and ``angle``: the two tracks'
    settings (:class:`~polishbot.sim.blocks.tracker.TrackParams`, metres and radians).
    """

    array: RangefinderArray
    estimator: WallEstimator
    estimate_every: int = 10
    correct_distance: bool = True
    look_ahead: float = 0.0
    distance: TrackParams = field(
        default_factory=lambda: TrackParams(
            initial_sigma=0.05, initial_slope_sigma=0.5, q=5.0, sigma_floor=3e-4, max_rate=0.05
        )
    )
    angle: TrackParams = field(
        default_factory=lambda: TrackParams(
            initial_sigma=0.1,
            initial_slope_sigma=5.0,
            q=100.0,
            sigma_floor=math.radians(0.5),
            max_rate=3.0,
            output_time_constant=0.05,
        )
    )


@dataclass(frozen=True)
class SensingOutput:
    """What the block hands on: the corrections (angle [rad], offset along the normal [m],
    positive: the wall lies beyond the drawing) and whether a sensed estimate has been taken."""

    angle: float
    offset: float
    have: bool


class SensingBlock:
    """State of the sensing in the loop (see the module); ``step`` once per control sample."""

    def __init__(self, sensing: SensingLoop, aims: npt.NDArray[np.float64], dt: float) -> None:
        self.s = sensing
        sensing.array.reset()
        sensing.estimator.reset()
        self.look = max(0, round(sensing.look_ahead / dt))
        #: The mount's targets (x, y) [m] per plan sample.
        self.aims = aims
        self.geo = sensing.array.geometry
        self.offset = Track(sensing.distance, dt)
        self.angle = Track(sensing.angle, dt)
        #: At each query: sample; valid (by the estimator), stale, wall point x, y [m], γ [rad],
        #: and whether the tracks took it.
        self.idx: list[int] = []
        self.rows: list[tuple[bool, bool, float, float, float, bool]] = []
        #: Every reading as delivered (:data:`READING_COLUMNS`), and the mount's angle [rad] at
        #: each sample: the log of what the sensors did.
        self.readings: list[tuple[float, ...]] = []
        self.mount: list[float] = []
        self._touched_at = -(10**9)  # the sample of the last contact measurement

    @cached_property
    def _aims(self) -> list[list[float]]:
        return cast("list[list[float]]", self.aims.tolist())  # the interpreter reads lists faster

    @property
    def have(self) -> bool:
        """Return whether any sensed estimate has been taken."""
        return self.offset.have or self.angle.have

    def step(
        self, k: int, t: float, joint_x: float, j: float, s: float,
        px: float, py: float, nx: float, ny: float, gamma: float,
    ) -> SensingOutput:  # fmt: skip
        """Return the corrections for control sample k at time t [s]: the arm's forearm joint at
        x = ``joint_x`` [m]; the plan at sample index ``j`` (arc length s [m], point (px, py),
        normal (nx, ny), tangent angle γ [rad])."""
        sl = self.s
        ax, ay = self._aims[min(int(j) + self.look, len(self._aims) - 1)]
        pose = ArrayPose(joint_x, math.atan2(ay - self.geo.a, ax - joint_x - self.geo.l0))
        readings = sl.array.step(t, pose)
        self.mount.append(pose.mount_angle)
        for rd in readings:
            rng = math.inf if rd.range is None else rd.range
            self.readings.append((rd.t, t, rd.sensor, *rd.face, *rd.axis, rng, STATUS_CODES[rd.status]))
        if readings or k % sl.estimate_every == 0:  # the estimator's clock needs no other ticks
            sl.estimator.update(readings, t)
        if k % sl.estimate_every == 0:
            # Query from the point corrected so far, along the drawing's normal.
            off = self.offset.output
            qx, qy = px - off * nx, py - off * ny
            est = sl.estimator.estimate((qx + 0.1 * nx, qy + 0.1 * ny), (-nx, -ny))
            ok = est.valid and not est.stale  # a valid estimate is finite (WallEstimator)
            taken = False
            # In contact, the contact measures the wall at this very point (the query's), ten
            # times finer than the beams: their estimate here adds nothing but its bias (up to
            # millimetres past a knuckle, where the beams' local fit straddles two curvatures).
            in_contact = k - self._touched_at <= sl.estimate_every
            if ok and not in_contact:
                d_gamma = math.remainder(est.gamma - gamma, 2.0 * math.pi)
                d_wall = (px - est.point[0]) * nx + (py - est.point[1]) * ny
                took_a = self.angle.update(s, d_gamma, est.sigma_gamma)
                took_d = self.offset.update(s, d_wall, est.sigma_distance) if sl.correct_distance else True
                taken = took_a and took_d
            self.idx.append(k)
            self.rows.append(
                (ok, est.stale, *((est.point[0], est.point[1], est.gamma) if ok else (0.0, 0.0, 0.0)), taken)
            )
        g = self.angle.step(s)
        d = self.offset.step(s) if sl.correct_distance else 0.0
        return SensingOutput(g, d, self.have)

    def touch(
        self,
        k: int,
        s: float,
        offset: float,
        angle: float,
        sigma_offset: float,
        sigma_angle: float,
        first: bool = False,
    ) -> None:
        """Take the contact's measurement of the wall at control sample k and arc length s [m]: its
        offset from the drawing [m] and the angle correction [rad], with their σ (authoritative),
        which keeps the rangefinders' estimates out of the tracks until contact is lost. The ``first``
        touch sets the tracks and their outputs to it at once (so that the landing's reference
        starts where the tool is)."""
        self._touched_at = k
        if first:
            if self.s.correct_distance:
                self.offset.snap(s, offset, sigma_offset)
            self.angle.snap(s, angle, sigma_angle)
            return
        if self.s.correct_distance:
            self.offset.update(s, offset, sigma_offset, authoritative=True)
        self.angle.update(s, angle, sigma_angle, authoritative=True)

    def expected_offset(self) -> float:
        """Return the sensed offset of the wall from the drawing [m] (0 before any estimate)."""
        return self.offset.output if self.offset.have else 0.0

    def faults(self) -> dict[str, int]:
        """Return the estimator's fault counts, the estimates the tracks held back, and the
        tracks' restarts on a wall found elsewhere."""
        return {
            **self.s.estimator.faults,
            "estimate_rejected": self.offset.rejected + self.angle.rejected,
            "track_reset": self.offset.resets + self.angle.resets,
        }
