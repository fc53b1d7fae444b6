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

Plain floats throughout: this runs at the control rate. It is the reference of its port in the
compiled loop (:mod:`polishbot.sim._loop_kernel`), which gives the same bits: a σ is squared as
σ·σ (``σ ** 2`` calls C's ``pow``, which is not always the product's double).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

__all__ = ["Track", "TrackParams"]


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


@dataclass
class Track:
    """The state of one track: value, slope, covariance, the output, and counts."""

    params: TrackParams
    dt: float
    value: float = 0.0
    slope: float = 0.0
    p00: float = 0.0
    p01: float = 0.0
    p11: float = 0.0
    s_last: float = 0.0
    output: float = 0.0
    have: bool = False
    accepted: int = 0
    rejected: int = 0
    resets: int = 0
    _held: list[tuple[float, float, float]] = field(default_factory=list)
    _alpha: float = 0.0
    _s_estimate: float | None = None

    def __post_init__(self) -> None:
        self.reset()

    def reset(self) -> None:
        """Return to the prior: the drawing (0), its uncertainty, no estimate seen."""
        p = self.params
        self.value = self.slope = 0.0
        sigma, slope_sigma = p.initial_sigma, p.initial_slope_sigma
        self.p00, self.p01, self.p11 = sigma * sigma, 0.0, slope_sigma * slope_sigma
        self.s_last = 0.0
        self.output = 0.0
        self.have = False
        self.accepted = self.rejected = self.resets = 0
        self._held = []
        self._s_estimate = None
        self._alpha = 1.0 - math.exp(-self.dt / p.output_time_constant) if p.output_time_constant > 0 else 1.0

    def predicted(self, s: float) -> float:
        """Return the track's value predicted at arc length s [m]."""
        return self.value + self.slope * (s - self.s_last)

    def update(self, s: float, z: float, sigma: float, authoritative: bool = False) -> bool:
        """Offer the estimate z (σ ``sigma``) at arc length s [m]; return whether it was taken.

        An ``authoritative`` measurement (the tool's own contact) is never held back: where it
        disagrees with the track, the track restarts on it."""
        p = self.params
        ds = s - self.s_last
        if not authoritative:
            # The spacing counts between the estimates themselves (the contact's own updates
            # are another source).
            if self._s_estimate is not None and abs(s - self._s_estimate) < p.min_spacing:
                return False
            self._s_estimate = s
        v = self.value + self.slope * ds  # the prediction at s
        if authoritative and self.have:
            sg = max(sigma, 1e-12)
            s_var = self.p00 + 2.0 * ds * self.p01 + ds * ds * self.p11 + sg * sg
            if (z - v) * (z - v) > p.gate * p.gate * s_var:
                self.value, self.p00, self.p01 = z, sg * sg, 0.0
                self.s_last = s
                self.accepted += 1
                self._held = []
                return True
        # Predict: x ← F x (v above), P ← F P Fᵀ + Q for a slope random walk over |ds|.
        a = abs(ds)
        p00 = self.p00 + 2.0 * ds * self.p01 + ds * ds * self.p11 + p.q * a * a * a / 3.0
        p01 = self.p01 + ds * self.p11 + p.q * a * a / 2.0 * (1.0 if ds >= 0 else -1.0)
        p11 = self.p11 + p.q * a
        sf = max(sigma, p.sigma_floor)
        r = sf * sf
        innov = z - v
        s_var = p00 + r
        if innov * innov > p.gate * p.gate * s_var:
            self.rejected += 1
            self._held.append((s, z, r))
            if len(self._held) >= p.reset_after:
                zs = [h[1] for h in self._held[-p.reset_after :]]
                total = 0.0
                for x in zs:  # left to right, as compiled (Python 3.12's sum compensates)
                    total += x
                mean = total / len(zs)
                spread = max(abs(x - mean) for x in zs)
                span = abs(self._held[-1][0] - self._held[-p.reset_after][0])
                if span >= p.reset_span and spread <= p.gate * math.sqrt(
                    max(h[2] for h in self._held[-p.reset_after :])
                ):
                    # They agree with each other: the wall is there. Restart on them.
                    self.value, self.slope = mean, 0.0
                    self.p00, self.p01, self.p11 = (
                        max(h[2] for h in self._held),
                        0.0,
                        p.initial_slope_sigma * p.initial_slope_sigma,
                    )
                    self.s_last = s
                    self.resets += 1
                    self._held = []
                    self.have = True
                    return True
                self._held = self._held[-p.reset_after :]
            # Keep the prediction (the time moves on without the update).
            self.value, self.p00, self.p01, self.p11, self.s_last = v, p00, p01, p11, s
            return False
        k0, k1 = p00 / s_var, p01 / s_var
        self.value = v + k0 * innov
        self.slope += k1 * innov
        self.p00 = (1.0 - k0) * p00
        self.p01 = (1.0 - k0) * p01
        self.p11 = p11 - k1 * p01
        self.s_last = s
        self.accepted += 1
        self.have = True
        self._held = []
        return True

    def snap(self, s: float, value: float, sigma: float) -> None:
        """Set the track and its output to ``value`` at arc length s [m] (a measurement that
        overrides everything before it: the first touch)."""
        self.value, self.slope = value, 0.0
        slope_sigma = self.params.initial_slope_sigma
        self.p00, self.p01, self.p11 = sigma * sigma, 0.0, slope_sigma * slope_sigma
        self.s_last = s
        self.output = min(max(value, -self.params.limit), self.params.limit)
        self.have = True
        self.accepted += 1
        self._held = []

    def step(self, s: float) -> float:
        """Return the output at arc length s [m] for this control sample (rate, step and
        magnitude limited, low-passed)."""
        p = self.params
        goal = self.predicted(s) if self.have else 0.0
        goal = min(max(goal, -p.limit), p.limit)
        move = self._alpha * (goal - self.output)
        bound = min(p.max_rate * self.dt, p.max_step)
        move = min(max(move, -bound), bound)
        self.output += move
        return self.output
