"""The chatter observer: a supervisor limit that hears the force oscillate, backs the force
loop's gain off, and stops the job if that does not quiet it.

Chatter is a self-sustained oscillation of the contact force, the force loop ringing with the
tool's contact and the wall's mode. The observer listens to the force the controller reads:

1. a second-order Butterworth high-pass at ``band_hz`` (30 Hz) takes out the set point, the
   feed's slow changes and the wall's waviness;
2. its mean square over ``tau`` (50 ms, a first-order average) is the oscillation's energy, its
   root the RMS;
3. the zero crossings of the filtered force, with a hysteresis of a quarter of that RMS, give
   the oscillation's frequency (half the crossing rate, averaged over crossings).

While polishing after the touch, an RMS above ``rms`` for ``hold`` (50 ms) backs off: the force
loop's gain is multiplied by ``backoff`` (the supervisor's ``gain_scale``, which the loop
applies). If the RMS is still above ``rms`` ``settle`` (0.3 s) later, the job stops with a
reason that names the frequency. A backed-off loop that is quiet again stays at its lower gain.

Keys: ``[supervisor] chatter_rms_N`` (default a tenth of the desired force; 0 or less is not
allowed: ``chatter_observer = false`` turns it off), ``chatter_band_hz``, ``chatter_backoff``.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from polishbot import plugins
from polishbot._model import below_nyquist
from polishbot.kernels import kernel
from polishbot.layout import Field, layout, new
from polishbot.sim.loop.blocks.supervisor import INPUTS, SupervisorLimits
from polishbot.sim.loop.phases import POLISH

__all__ = ["CHATTER", "PARAMS", "STATE", "highpass"]

PARAMS = layout(
    "chatter observer parameters",
    Field("enabled", "", "1: the observer listens", "bool"),
    Field("rms", "N", "the oscillation's RMS that backs off, and then stops"),
    Field("backoff", "", "the gain's factor when backing off"),
    Field("hold", "s", "the RMS above its bound this long backs off"),
    Field("settle", "s", "after backing off, the RMS still above its bound this much later stops"),
    Field("tau", "s", "the mean square's averaging time"),
    Field("b", "", "the high-pass's numerator b0, b1, b2", length=3),
    Field("a", "", "its denominator a1, a2 (a0 = 1)", length=2),
)
STATE = layout(
    "chatter observer state",
    Field("x", "N", "the last two forces in", length=2),
    Field("y", "N", "the last two filtered out", length=2),
    Field("ms", "N²", "the filtered force's mean square"),
    Field("rms", "N", "its root"),
    Field("sign", "", "the filtered force's side (−1, 0, 1) past the hysteresis"),
    Field("crossed", "s", "the last crossing's time"),
    Field("hz", "Hz", "the oscillation's frequency (from the crossings)"),
    Field("above", "s", "since when the RMS is above its bound (−1: it is not)"),
    Field("backed", "s", "when the gain was backed off (−1: not yet)"),
    Field("started", "", "the filter has its first input", "bool"),
)


def highpass(f_c: float, dt: float) -> tuple[tuple[float, float, float], tuple[float, float]]:
    """Return the second-order Butterworth high-pass at ``f_c`` [Hz] sampled every ``dt`` [s]
    (the bilinear transform, the corner prewarped): ((b0, b1, b2), (a1, a2))."""
    k = math.tan(math.pi * f_c * dt)
    q = 1.0 / math.sqrt(2.0)
    norm = 1.0 / (1.0 + k / q + k * k)
    b0 = norm
    return (b0, -2.0 * b0, b0), (2.0 * (k * k - 1.0) * norm, (1.0 - k / q + k * k) * norm)


@kernel
def chatter_check(p: np.ndarray, s: np.ndarray, x: np.ndarray) -> int:
    """Listen to the force (see the module); lower ``x``'s gain_scale when backing off; return
    1 when the job must stop."""
    if p[PARAMS.enabled] == 0.0:
        return 0
    fn, t, dt = x[INPUTS.fn], x[INPUTS.t], x[INPUTS.dt]
    if s[STATE.started] == 0.0:
        s[STATE.x], s[STATE.x + 1], s[STATE.started] = fn, fn, 1.0
        s[STATE.above], s[STATE.backed] = -1.0, -1.0
    y = (
        p[PARAMS.b] * fn + p[PARAMS.b + 1] * s[STATE.x] + p[PARAMS.b + 2] * s[STATE.x + 1]
        - p[PARAMS.a] * s[STATE.y] - p[PARAMS.a + 1] * s[STATE.y + 1]
    )  # fmt: skip
    s[STATE.x + 1], s[STATE.x] = s[STATE.x], fn
    s[STATE.y + 1], s[STATE.y] = s[STATE.y], y
    s[STATE.ms] += (y * y - s[STATE.ms]) * min(dt / p[PARAMS.tau], 1.0)
    rms = math.sqrt(s[STATE.ms])
    s[STATE.rms] = rms
    band = 0.25 * rms
    side = 1.0 if y > band else (-1.0 if y < -band else 0.0)
    if side != 0.0 and side != s[STATE.sign]:
        if s[STATE.sign] != 0.0:
            half = t - s[STATE.crossed]
            if half > 0.0:
                f = 0.5 / half
                s[STATE.hz] = f if s[STATE.hz] == 0.0 else s[STATE.hz] + 0.2 * (f - s[STATE.hz])
        s[STATE.sign], s[STATE.crossed] = side, t
    polishing = x[INPUTS.phase] == POLISH and x[INPUTS.touched] != 0.0
    if not polishing or x[INPUTS.checking] == 0.0:
        s[STATE.above] = -1.0
        return 0
    if rms <= p[PARAMS.rms]:
        s[STATE.above] = -1.0
        return 0
    if s[STATE.above] < 0.0:
        s[STATE.above] = t
    if s[STATE.backed] < 0.0:
        if t - s[STATE.above] >= p[PARAMS.hold]:
            s[STATE.backed] = t
            x[INPUTS.gain_scale] *= p[PARAMS.backoff]
        return 0
    if t - s[STATE.backed] >= p[PARAMS.settle]:
        return 1
    return 0


def _build(lim: SupervisorLimits, keys: Any = None) -> np.ndarray:
    if not math.isfinite(lim.chatter_rms):
        return new(PARAMS)
    # (a scenario's band is checked before any work: SupervisorConfig.check; this guards the API)
    below_nyquist("chatter_band_hz", lim.chatter_band_hz, 1.0 / lim.dt, "the control rate")
    b, a = highpass(lim.chatter_band_hz, lim.dt)
    return new(
        PARAMS, enabled=1.0, rms=lim.chatter_rms, backoff=lim.chatter_backoff, hold=0.05, settle=0.3,
        tau=0.05, b=b, a=a,
    )  # fmt: skip


def _message(p: dict[str, Any], s: dict[str, Any], x: dict[str, Any], detail: int) -> str:
    return (
        f"chatter: the contact force oscillates at {s['hz']:.0f} Hz, {s['rms']:.3f} N RMS (bound"
        f" {p['rms']:.3g} N), {p['settle']:.3g} s after backing the force gain off to"
        f" {100 * x['gain_scale']:.0f} %"
    )


CHATTER = plugins.Limit(
    "chatter", PARAMS, STATE, _build, chatter_check, _message,
    doc="the force oscillating (chatter): back the gain off, then stop, naming the frequency",
)  # fmt: skip
plugins.register(CHATTER)
