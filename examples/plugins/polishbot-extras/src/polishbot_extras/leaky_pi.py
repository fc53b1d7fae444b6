"""A PI force controller whose integral leaks: u = kp·e + ki·I, I ← λ·I + e·dt with λ = exp(−dt/τ),
clamped to ±u_max; a NaN or infinite error holds the last output.

The whole of a force controller (docs/extending.md): its parameters' and state's layouts, its
scenario keys (``[control.leaky_pi]``), its kernels ``reset`` and ``update``, and one
registration. polishbot's compiled loop runs ``update`` compiled.
"""

from __future__ import annotations

import math

import numpy as np
from pydantic import Field as Key

from polishbot import plugins
from polishbot.kernels import kernel
from polishbot.layout import Field, layout, new

PARAMS = layout(
    "leaky PI parameters",
    Field("kp", "u/e", "proportional gain"),
    Field("ki", "u/(e·s)", "integral gain"),
    Field("leak", "", "λ = exp(−dt/τ), the integral kept per sample"),
    Field("dt", "s", "the control period"),
    Field("u_max", "u", "the output's limit"),
)
STATE = layout(
    "leaky PI state",
    Field("integral", "e·s", "the leaky integral I"),
    Field("u", "u", "the last output"),
    Field("mode", "", "the last mode's code (MODES)", "i8"),
    Field("faults", "", "non-finite errors received", "i8"),
)
MODES = ("pi", "saturated", "fault-hold")


class LeakyPIGains(plugins.FrozenModel):
    """``[control.leaky_pi]``: the gains and the integral's time constant."""

    kp: float = Key(6.0, ge=0, le=1e4, allow_inf_nan=False)
    ki: float = Key(600.0, ge=0, le=1e6, allow_inf_nan=False)
    tau_s: float = Key(0.5, gt=0, le=1e3, allow_inf_nan=False, description="the integral's time constant")


@kernel
def reset(p: np.ndarray, s: np.ndarray) -> None:
    for i in range(s.shape[0]):
        s[i] = 0.0


@kernel
def update(p: np.ndarray, s: np.ndarray, e: float) -> float:
    if not math.isfinite(e):
        s[STATE.faults] += 1.0
        s[STATE.mode] = 2.0
        return s[STATE.u]
    s[STATE.integral] = p[PARAMS.leak] * s[STATE.integral] + e * p[PARAMS.dt]
    u = p[PARAMS.kp] * e + p[PARAMS.ki] * s[STATE.integral]
    lim = p[PARAMS.u_max]
    s[STATE.mode] = 1.0 if abs(u) > lim else 0.0
    u = min(max(u, -lim), lim)
    s[STATE.u] = u
    return u


def build(keys: LeakyPIGains, dt: float, u_max: float) -> np.ndarray:
    return new(PARAMS, kp=keys.kp, ki=keys.ki, leak=math.exp(-dt / keys.tau_s), dt=dt, u_max=u_max)


CONTROLLER = plugins.Controller(
    name="leaky-pi",
    params=PARAMS,
    state=STATE,
    config=LeakyPIGains,
    build=build,
    reset=reset,
    update=update,
    modes=MODES,
    tune={"kp": (0.01, 10.0, True), "ki": (1.0, 5000.0, True), "tau_s": (0.01, 10.0, True)},
    doc="a PI whose integral leaks with the time constant tau_s",
)
