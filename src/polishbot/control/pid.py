"""A positional PID controller: u = kp·e + ki·Σe·dt + kd·Δe/dt, clamped to ±u_max.

One module, one registration (:mod:`polishbot.plugins`): the layouts of its parameters and
state, the scenario's keys (``[control.pid]``), and the kernels :func:`reset` and
:func:`update`, which the compiled loop runs compiled and :class:`PID` runs in the interpreter.
"""

from __future__ import annotations

import math

import numpy as np
from pydantic import Field as Key

from polishbot import plugins
from polishbot._model import FrozenModel
from polishbot.control.base import KernelController, check_finite, check_positive
from polishbot.errors import ParameterError
from polishbot.kernels import kernel
from polishbot.layout import Field, layout, new

__all__ = ["CONTROLLER", "PARAMS", "PID", "STATE", "PIDGains", "reset", "update"]

PARAMS = layout(
    "PID parameters",
    Field("kp", "u/e", "proportional gain"),
    Field("ki", "u/(e·s)", "integral gain"),
    Field("kd", "u·s/e", "derivative gain"),
    Field("dt", "s", "sampling period"),
    Field("u_max", "u", "output limit"),
    Field("anti_windup", "", "1: the integral held while the output pushes into its limit", "bool"),
    Field("tf", "s", "the D term's low-pass time constant (NaN: none)"),
)
STATE = layout(
    "PID state",
    Field("e_prev", "e", "the last error"),
    Field("integral", "e·s", "Σe·dt"),
    Field("d_term", "u", "the last D term"),
    Field("u", "u", "the last output"),
    Field("mode", "", "the last mode's code (MODES)", "i8"),
    Field("faults", "", "non-finite errors received", "i8"),
)
#: The modes by code.
MODES = ("pid", "fault-hold")
_FAULT = 1


@kernel
def reset(p: np.ndarray, s: np.ndarray) -> None:
    """Set the state to its start: every memory zero."""
    for i in range(s.shape[0]):
        s[i] = 0.0


@kernel
def update(p: np.ndarray, s: np.ndarray, e: float) -> float:
    """Return u_n for the error e_n; a NaN or infinite error holds the last output and counts."""
    if not math.isfinite(e):
        s[STATE.faults] += 1.0
        s[STATE.mode] = _FAULT
        return float(s[STATE.u])
    dt, kd = p[PARAMS.dt], p[PARAMS.kd]
    de = e - s[STATE.e_prev]
    if math.isnan(p[PARAMS.tf]):
        d = kd * de / dt
    else:
        tf = p[PARAMS.tf]
        d = (tf * s[STATE.d_term] + kd * de) / (tf + dt)
    integral = s[STATE.integral] + e * dt
    u = p[PARAMS.kp] * e + p[PARAMS.ki] * integral + d
    lim = p[PARAMS.u_max]
    clamped = min(max(u, -lim), lim)
    if p[PARAMS.anti_windup] != 0.0 and clamped != u and (u > 0) == (e > 0):
        integral = s[STATE.integral]  # hold the integral while pushing into the limit
        clamped = min(max(p[PARAMS.kp] * e + p[PARAMS.ki] * integral + d, -lim), lim)
    s[STATE.integral] = integral
    s[STATE.d_term] = d
    s[STATE.e_prev] = e
    s[STATE.u] = clamped
    s[STATE.mode] = 0.0
    return float(clamped)


def params(
    kp: float, ki: float, kd: float, dt: float, u_max: float, anti_windup: bool = False,
    derivative_filter: float | None = None,
) -> np.ndarray:  # fmt: skip
    """Return the parameters' array, checked (see :class:`PID`)."""
    if derivative_filter is not None and not (math.isfinite(derivative_filter) and derivative_filter > 0):
        raise ParameterError(
            "derivative_filter", derivative_filter, "must be None or a time constant > 0 [s]"
        )
    return new(
        PARAMS,
        kp=check_finite("kp", kp), ki=check_finite("ki", ki), kd=check_finite("kd", kd),
        dt=check_positive("dt", dt), u_max=check_positive("u_max", u_max),
        anti_windup=float(bool(anti_windup)),
        tf=math.nan if derivative_filter is None else derivative_filter,
    )  # fmt: skip


class PID(KernelController):
    """Positional PID, sampled every ``dt`` seconds.

    Parameters
    ----------
    kp, ki, kd : float
        Gains (units of u per unit of error, per error·s, per error/s).
    dt : float
        Sampling period [s], > 0.
    u_max : float
        Output limit, > 0: u is clamped to [−u_max, u_max].
    anti_windup : bool
        Off by default. When on, the integral is not advanced while the output is saturated
        in the direction of the error (conditional integration).
    derivative_filter : float, optional
        Off by default. Time constant T_f [s] of a first-order low-pass on the D term:
        D_n = (T_f D_{n−1} + kd·Δe_n) / (T_f + dt).

    State starts at zero (e_0 = 0: the first Δe is e_1). A NaN or infinite error holds the last
    output and counts a fault.
    """

    kind = "pid"

    def __init__(
        self, kp: float, ki: float, kd: float, dt: float, u_max: float, anti_windup: bool = False,
        derivative_filter: float | None = None,
    ) -> None:  # fmt: skip
        super().__init__(params(kp, ki, kd, dt, u_max, anti_windup, derivative_filter), dt)
        self.kp, self.ki, self.kd, self.u_max = float(kp), float(ki), float(kd), float(u_max)
        self.anti_windup = bool(anti_windup)
        self.derivative_filter = derivative_filter


class PIDGains(FrozenModel):
    """PID's gains in the force loop: output units per N of error (K_i per N·s, K_d per N/s).
    The defaults are its best of ``polishbot tune-force`` on the default job
    (docs/force_loop_tuning.md), to three digits."""

    kp: float = Key(6.94, ge=0, le=1e6, allow_inf_nan=False)
    ki: float = Key(1030.0, ge=0, le=1e6, allow_inf_nan=False)
    kd: float = Key(0.00486, ge=0, le=1e3, allow_inf_nan=False)


def _build(config: PIDGains, dt: float, u_max: float) -> np.ndarray:
    return params(config.kp, config.ki, config.kd, dt, u_max)


CONTROLLER = plugins.Controller(
    name="pid",
    params=PARAMS,
    state=STATE,
    config=PIDGains,
    build=_build,
    reset=reset,
    update=update,
    modes=MODES,
    tune={"kp": (0.01, 10.0, True), "ki": (1.0, 5000.0, True), "kd": (1e-6, 1e-2, True)},
    doc=__doc__.splitlines()[0] if __doc__ else "",
)
plugins.register(CONTROLLER)
