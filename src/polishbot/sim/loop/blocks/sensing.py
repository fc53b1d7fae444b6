"""The sensing block: the rangefinders, the estimator and the tracks of the wall's difference
from the drawing, stepped once per control sample by the loop.

Each sample the mount's servo aims the bisector of sensors 2 and 3 at the planned point
``look_ahead`` [s] ahead; the array takes the readings that fall due; every ``estimate_every``
samples the estimator is asked where the drawing's normal through the planned point meets the
wall. A valid, fresh estimate is offered to two tracks (:mod:`~polishbot.sim.loop.blocks.tracker`):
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

import numpy as np

from polishbot._jitmath import remainder
from polishbot.kernels import kernel
from polishbot.sensing import RangefinderArray, WallEstimator
from polishbot.sim.loop.blocks.tracker import STATE as TRACK
from polishbot.sim.loop.blocks.tracker import TrackParams, track_snap, track_update

__all__ = ["SensingLoop", "mount_angle", "offer", "touch"]


@dataclass
class SensingLoop:
    """The rangefinder array and the estimator in the loop, and how the loop uses them.

    ``estimate_every`` control samples between queries; ``correct_distance``: the sensed offset
    moves the planned point (else only the tool angle follows the sensors); ``look_ahead`` [s]:
    the mount aims this far ahead along the plan. ``distance`` and ``angle``: the two tracks'
    settings (:class:`~polishbot.sim.loop.blocks.tracker.TrackParams`, metres and radians).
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


#: The tracks' rows: the wall's offset along the normal, the tool angle's correction.
OFFSET, ANGLE = 0, 1


@kernel
def mount_angle(ax: float, ay: float, joint_x: float, a: float, l0: float) -> float:
    """Return the mount's angle [rad] aiming the bisector of sensors 2 and 3 from its swing
    centre (joint_x + l0, a) at the point (ax, ay)."""
    return math.atan2(ay - a, ax - joint_x - l0)


@kernel
def offer(
    tp: np.ndarray, ts: np.ndarray, held: np.ndarray, correct: bool, at: float, px: float, py: float,
    nx: float, ny: float, gamma: float, ex: float, ey: float, eg: float, sigma_gamma: float,
    sigma_distance: float,
) -> bool:  # fmt: skip
    """Offer the estimate (wall point (ex, ey), γ ``eg``, their σ) at the plan's point (px, py),
    normal (nx, ny), angle γ and arc length ``at`` to the tracks (``tp``, ``ts``, ``held``: a row
    each); return whether both took it."""
    d_gamma = remainder(eg - gamma, 2.0 * math.pi)
    d_wall = (px - ex) * nx + (py - ey) * ny
    took_a = track_update(tp[ANGLE], ts[ANGLE], held[ANGLE], at, d_gamma, sigma_gamma, False)
    took_d = True
    if correct:
        took_d = track_update(tp[OFFSET], ts[OFFSET], held[OFFSET], at, d_wall, sigma_distance, False)
    return took_a and took_d


@kernel
def touch(
    tp: np.ndarray, ts: np.ndarray, held: np.ndarray, correct: bool, at: float, offset: float, angle: float,
    sigma_offset: float, sigma_angle: float, first: bool,
) -> None:  # fmt: skip
    """Take the contact's measurement of the wall at arc length ``at`` [m]: its offset from the
    drawing [m] and the angle correction [rad], with their σ (authoritative). The ``first`` touch
    sets the tracks and their outputs to it at once (so that the landing's reference starts where
    the tool is)."""
    if first:
        if correct:
            track_snap(tp[OFFSET], ts[OFFSET], at, offset, sigma_offset)
        track_snap(tp[ANGLE], ts[ANGLE], at, angle, sigma_angle)
        return
    if correct:
        track_update(tp[OFFSET], ts[OFFSET], held[OFFSET], at, offset, sigma_offset, True)
    track_update(tp[ANGLE], ts[ANGLE], held[ANGLE], at, angle, sigma_angle, True)


def have(ts: np.ndarray) -> bool:
    """Return whether either track has taken an estimate."""
    return bool(ts[OFFSET, TRACK.have] != 0.0 or ts[ANGLE, TRACK.have] != 0.0)
