"""A track of how the sensed wall differs from the drawing, along the path: the sensors as the
authority, the drawing as the prior.

The wall's offset from the drawing along its normal, d(s), and the tool angle's correction
g(s) are each followed by a constant-slope Kalman filter in the planned arc length s (state:
the value and its slope per metre of path; the slope a random walk of intensity ``q``). Each
estimate z with its own σ updates the track if it agrees with it, |z − ẑ| <= ``gate``·√S
(S the innovation variance); one that does not is held back. When ``reset_after`` estimates in
a row disagree with the track but agree with each other (their spread within ``gate`` times
their own σ), the wall really is elsewhere — a step, or a drawing that is wrong from the start —
and the track restarts on them — if they span at least ``reset_span`` of path: estimates taken at
one place, from the same readings, are not independent evidence. For the same reason an
estimate less than ``min_spacing`` along the path from the track's last update is not taken at
all (the tool at rest, approaching or landing, sees one stretch of wall again and again).
Before the first estimate the track is the drawing itself (0)
with a large uncertainty, so the first estimates take it wherever they say the wall is: no
fixed leash ties the correction to the drawing.

Between estimates the track is predicted along its slope, so a wall that leaves the drawing
steadily (a head of another shape) is followed without lag; the output is then limited in rate
and in step (what the arm can follow) and smoothed by a first-order low-pass of
``output_time_constant``, which spreads each update's step over a few samples.

The kernels (:func:`track_update`, :func:`track_snap`, :func:`track_step`) work on a track's
parameter and state arrays (:data:`PARAMS`, :data:`STATE`) and its held estimates; the compiled
loop runs them compiled, :class:`Track` in the interpreter. A σ is squared as σ·σ (``σ ** 2``
calls C's ``pow``, which is not always the product's double).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from polishbot.kernels import kernel
from polishbot.layout import Field, layout, new, unpack

__all__ = [
    "PARAMS",
    "STATE",
    "Track",
    "TrackParams",
    "track_reset",
    "track_snap",
    "track_step",
    "track_update",
]

Array = npt.NDArray[np.float64]


@dataclass(frozen=True)
class TrackParams:
    """Settings of one :class:`Track` (SI: the tracked quantity's unit u, per metre of path).

    initial_sigma : the prior's σ before any estimate [u] (the drawing's trust).
    initial_slope_sigma : the prior's σ of the slope [u/m].
    q : random-walk intensity of the slope [u²/m³].
    sigma_floor : the least σ an estimate is given [u] (the estimator's σ is a local fit's).
    gate : agreement threshold in σ of the innovation.
    reset_after : disagreeing estimates in a row that restart the track (if they agree and span
        at least ``reset_span`` [m] of path).
    min_spacing : the least path [m] between two updates.
    max_rate : the output's largest rate of change [u/s]; max_step : per sample [u].
    output_time_constant : the output's low-pass [s].
    limit : the largest |output| [u] (the workspace's, not the drawing's: inf by default).
    """

    initial_sigma: float
    initial_slope_sigma: float
    q: float
    sigma_floor: float
    gate: float = 4.0
    reset_after: int = 6
    reset_span: float = 0.01
    min_spacing: float = 0.001
    max_rate: float = math.inf
    max_step: float = math.inf
    output_time_constant: float = 0.05
    limit: float = math.inf

    def array(self, dt: float) -> Array:
        """Return the kernels' parameter array (:data:`PARAMS`) at control period ``dt`` [s]."""
        tc = self.output_time_constant
        return new(
            PARAMS, initial_var=self.initial_sigma * self.initial_sigma,
            slope_var=self.initial_slope_sigma * self.initial_slope_sigma, q=self.q,
            sigma_floor=self.sigma_floor, gate=self.gate, reset_after=float(self.reset_after),
            reset_span=self.reset_span, min_spacing=self.min_spacing, max_rate=self.max_rate,
            max_step=self.max_step, limit=self.limit,
            alpha=1.0 - math.exp(-dt / tc) if tc > 0 else 1.0, dt=dt,
        )  # fmt: skip


PARAMS = layout(
    "track parameters",
    Field("initial_var", "u²", "the prior's variance before any estimate"),
    Field("slope_var", "u²/m²", "the prior's variance of the slope"),
    Field("q", "u²/m³", "the slope's random-walk intensity"),
    Field("sigma_floor", "u", "the least σ an estimate is given"),
    Field("gate", "", "the agreement threshold in σ of the innovation"),
    Field("reset_after", "", "disagreeing estimates in a row that restart the track", "i8"),
    Field("reset_span", "m", "the least path they span"),
    Field("min_spacing", "m", "the least path between two updates"),
    Field("max_rate", "u/s", "the output's largest rate"),
    Field("max_step", "u", "the output's largest step per sample"),
    Field("limit", "u", "the largest |output|"),
    Field("alpha", "", "the output's low-pass factor per sample, 1 − exp(−dt/τ)"),
    Field("dt", "s", "the control period"),
)
STATE = layout(
    "track state",
    Field("value", "u", "the tracked value at s_last"),
    Field("slope", "u/m", "its slope along the path"),
    Field("p00", "u²", "the covariance: value"),
    Field("p01", "u²/m", "the covariance: value and slope"),
    Field("p11", "u²/m²", "the covariance: slope"),
    Field("s_last", "m", "the arc length of the last update"),
    Field("output", "u", "the output (limited, low-passed)"),
    Field("have", "", "an estimate has been taken", "bool"),
    Field("accepted", "", "estimates taken", "i8"),
    Field("rejected", "", "estimates held back", "i8"),
    Field("resets", "", "restarts on estimates that agree elsewhere", "i8"),
    Field("s_estimate", "m", "the arc length of the last estimate (NaN: none)"),
    Field("held", "", "estimates held back now (rows of the held table)", "i8"),
)


@kernel
def track_reset(p: np.ndarray, s: np.ndarray) -> None:
    """Return to the prior: the drawing (0), its uncertainty, no estimate seen."""
    for i in range(s.shape[0]):
        s[i] = 0.0
    s[STATE.p00], s[STATE.p11] = p[PARAMS.initial_var], p[PARAMS.slope_var]
    s[STATE.s_estimate] = math.nan


@kernel
def track_update(
    p: np.ndarray, s: np.ndarray, held: np.ndarray, at: float, z: float, sigma: float, authoritative: bool
) -> bool:
    """Offer the estimate z (σ ``sigma``) at arc length ``at`` [m]; return whether it was taken.

    ``held`` ((reset_after + 1) × 3: s, z, σ² of each estimate held back). An ``authoritative``
    measurement (the tool's own contact) is never held back: where it disagrees with the track,
    the track restarts on it."""
    ds = at - s[STATE.s_last]
    if not authoritative:
        # The spacing counts between the estimates themselves (the contact's own updates are
        # another source).
        if not math.isnan(s[STATE.s_estimate]) and abs(at - s[STATE.s_estimate]) < p[PARAMS.min_spacing]:
            return False
        s[STATE.s_estimate] = at
    v = s[STATE.value] + s[STATE.slope] * ds  # the prediction at s
    gate = p[PARAMS.gate]
    if authoritative and s[STATE.have] != 0.0:
        sg = max(sigma, 1e-12)
        s_var = s[STATE.p00] + 2.0 * ds * s[STATE.p01] + ds * ds * s[STATE.p11] + sg * sg
        if (z - v) * (z - v) > gate * gate * s_var:
            s[STATE.value], s[STATE.p00], s[STATE.p01] = z, sg * sg, 0.0
            s[STATE.s_last] = at
            s[STATE.accepted] += 1.0
            s[STATE.held] = 0.0
            return True
    # Predict: x ← F x (v above), P ← F P Fᵀ + Q for a slope random walk over |ds|.
    a = abs(ds)
    q = p[PARAMS.q]
    p00 = s[STATE.p00] + 2.0 * ds * s[STATE.p01] + ds * ds * s[STATE.p11] + q * a * a * a / 3.0
    p01 = s[STATE.p01] + ds * s[STATE.p11] + q * a * a / 2.0 * (1.0 if ds >= 0 else -1.0)
    p11 = s[STATE.p11] + q * a
    sf = max(sigma, p[PARAMS.sigma_floor])
    r = sf * sf
    innov = z - v
    s_var = p00 + r
    if innov * innov > gate * gate * s_var:
        s[STATE.rejected] += 1.0
        n = int(s[STATE.held])
        held[n, 0], held[n, 1], held[n, 2] = at, z, r
        n += 1
        after = int(p[PARAMS.reset_after])
        if n >= after:
            lo = n - after
            total = 0.0
            for i in range(lo, n):  # left to right (Python 3.12's sum compensates)
                total += held[i, 1]
            mean = total / after
            spread = -math.inf
            top = -math.inf
            for i in range(lo, n):
                spread = max(spread, abs(held[i, 1] - mean))
                top = max(top, held[i, 2])
            span = abs(held[n - 1, 0] - held[lo, 0])
            if span >= p[PARAMS.reset_span] and spread <= gate * math.sqrt(top):
                # They agree with each other: the wall is there. Restart on them.
                every = -math.inf
                for i in range(n):
                    every = max(every, held[i, 2])
                s[STATE.value], s[STATE.slope] = mean, 0.0
                s[STATE.p00], s[STATE.p01], s[STATE.p11] = every, 0.0, p[PARAMS.slope_var]
                s[STATE.s_last] = at
                s[STATE.resets] += 1.0
                s[STATE.held] = 0.0
                s[STATE.have] = 1.0
                return True
            for i in range(after):
                held[i, 0], held[i, 1], held[i, 2] = held[lo + i, 0], held[lo + i, 1], held[lo + i, 2]
            n = after
        s[STATE.held] = n
        # Keep the prediction (the time moves on without the update).
        s[STATE.value], s[STATE.p00], s[STATE.p01], s[STATE.p11], s[STATE.s_last] = v, p00, p01, p11, at
        return False
    k0, k1 = p00 / s_var, p01 / s_var
    s[STATE.value] = v + k0 * innov
    s[STATE.slope] += k1 * innov
    s[STATE.p00] = (1.0 - k0) * p00
    s[STATE.p01] = (1.0 - k0) * p01
    s[STATE.p11] = p11 - k1 * p01
    s[STATE.s_last] = at
    s[STATE.accepted] += 1.0
    s[STATE.have] = 1.0
    s[STATE.held] = 0.0
    return True


@kernel
def track_snap(p: np.ndarray, s: np.ndarray, at: float, value: float, sigma: float) -> None:
    """Set the track and its output to ``value`` at arc length ``at`` [m] (a measurement that
    overrides everything before it: the first touch)."""
    s[STATE.value], s[STATE.slope] = value, 0.0
    s[STATE.p00], s[STATE.p01], s[STATE.p11] = sigma * sigma, 0.0, p[PARAMS.slope_var]
    s[STATE.s_last] = at
    lim = p[PARAMS.limit]
    s[STATE.output] = min(max(value, -lim), lim)
    s[STATE.have] = 1.0
    s[STATE.accepted] += 1.0
    s[STATE.held] = 0.0


@kernel
def track_step(p: np.ndarray, s: np.ndarray, at: float) -> float:
    """Return the output at arc length ``at`` [m] for this control sample (rate, step and
    magnitude limited, low-passed)."""
    goal = s[STATE.value] + s[STATE.slope] * (at - s[STATE.s_last]) if s[STATE.have] != 0.0 else 0.0
    lim = p[PARAMS.limit]
    goal = min(max(goal, -lim), lim)
    move = p[PARAMS.alpha] * (goal - s[STATE.output])
    bound = min(p[PARAMS.max_rate] * p[PARAMS.dt], p[PARAMS.max_step])
    move = min(max(move, -bound), bound)
    s[STATE.output] += move
    return float(s[STATE.output])


class Track:
    """One track run from Python on its arrays (``p``, ``s``, ``held``): the kernels the loop
    runs. Its state's fields read by name (``value``, ``slope``, ``output``, ``have``, ...)."""

    def __init__(self, params: TrackParams, dt: float) -> None:
        self.params = params
        self.dt = dt
        self.p = params.array(dt)
        self.s = new(STATE)
        self.held = np.zeros((params.reset_after + 1, 3))
        self.reset()

    def reset(self) -> None:
        """Return to the prior: the drawing (0), its uncertainty, no estimate seen."""
        track_reset(self.p, self.s)

    def __getattr__(self, name: str) -> Any:
        s = self.__dict__.get("s")
        if s is not None and not name.startswith("_"):
            values = unpack(STATE, s)
            if name in values:
                return values[name]
        raise AttributeError(f"Track has no attribute {name!r}")

    def predicted(self, at: float) -> float:
        """Return the track's value predicted at arc length ``at`` [m]."""
        return float(self.s[STATE.value] + self.s[STATE.slope] * (at - self.s[STATE.s_last]))

    def update(self, at: float, z: float, sigma: float, authoritative: bool = False) -> bool:
        """Offer the estimate z (σ ``sigma``) at arc length ``at``; return whether it was taken."""
        return bool(track_update(self.p, self.s, self.held, float(at), float(z), float(sigma), authoritative))

    def snap(self, at: float, value: float, sigma: float) -> None:
        """Set the track and its output to ``value`` at arc length ``at`` [m]."""
        track_snap(self.p, self.s, float(at), float(value), float(sigma))

    def step(self, at: float) -> float:
        """Return the output at arc length ``at`` [m] for this control sample."""
        return track_step(self.p, self.s, float(at))
