"""An HSIC that goes beyond the paper's rule base (ERRATA item 17).

HSIC in the wider literature (Zhou Qijie and Bai Jianguo's "simulated-human intelligent
controller", 1983, and Li Zushu and Tu Yaqing's monograph on human-simulated intelligent
control, 2003 — cited from secondary accounts; the originals were not available to check here)
has three things the paper's rule base (eqs. 16-19) lacks. This controller adds the first two:

1. **Gains per mode.** Each of the PID, PD and P modes has its own (kp, ki, kd); the paper uses
   one set for all, which with its example's tiny Ki and Kd makes the three modes nearly the
   same law (ERRATA item 16).
2. **Memory of error peaks, with an inhibition hold.** When the error passes an extremum (its
   change turns from growing to shrinking, e·Δe from > 0 to <= 0) the peak e_m is remembered:
   M ← λ·M + e_m. The memory adds k_m·kp·M to the output of the PID, PD and P modes (the
   "memory" term of proportional-memory HSIC, which supplies the bias a type-0 loop lacks
   without an integral's windup), and for ``inhibit_samples`` samples after each peak the
   output is held ("inhibit" mode): the controller waits for the loop's reaction to its
   last push instead of reacting to the overshoot it already caused.

The third, a parameter self-correction level, is not implemented.

With ``gains=None``, ``memory_gain=0`` and ``inhibit_samples=0`` the controller equals
:class:`~polishbot.control.HSIC` exactly (tested).

One controller of the registry (:mod:`polishbot.plugins`): its layouts extend HSIC's (HSIC's
fields first, at the same slots, so that HSIC's rule step runs on them), its keys are
``[control.extended_hsic]``, its kernels :func:`reset` and :func:`update`.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from pydantic import Field as Key
from pydantic import field_validator

from polishbot import plugins
from polishbot._model import FrozenModel
from polishbot.control import hsic
from polishbot.control.base import KernelController, check_finite
from polishbot.control.hsic import Threshold, strictly_decreasing
from polishbot.errors import ParameterError
from polishbot.kernels import kernel
from polishbot.layout import Field, layout, new, spec

__all__ = ["CONTROLLER", "MODES", "PARAMS", "STATE", "ExtendedHSIC", "ExtendedHSICGains", "reset", "update"]

GainSet = tuple[float, float, float]
#: HSIC's modes, then the hold after a peak (codes 0..6).
MODES = (*hsic.MODES, "inhibit")
INHIBIT = len(hsic.MODES)

PARAMS = layout(
    "ExtendedHSIC parameters",
    *spec(hsic.PARAMS).fields,
    Field("gains", "u/e, u/(e·s), u·s/e", "(kp, ki, kd) of the pid, pd and p modes", length=9),
    Field("memory_gain", "", "k_m, the weight of the remembered peaks"),
    Field("memory_decay", "", "λ, how much of the memory survives each new peak"),
    Field("inhibit", "", "samples the output is held after each peak"),
    Field("per_second", "", "1: the D term is kd·Δe/dt; 0: kd·Δe", "bool"),
)
STATE = layout(
    "ExtendedHSIC state",
    *spec(hsic.STATE).fields,
    Field("memory", "e", "M, the remembered peaks"),
    Field("growing", "", "1: the error grew at the last sample", "bool"),
    Field("inhibit_left", "", "samples of the hold still to go", "i8"),
    Field("peaks", "", "peaks detected since the reset", "i8"),
)


@kernel
def reset(p: np.ndarray, s: np.ndarray) -> None:
    """Set the state to its start: HSIC's, the memory empty."""
    for i in range(s.shape[0]):
        s[i] = 0.0
    s[STATE.mode] = hsic.HOLD


@kernel
def update(p: np.ndarray, s: np.ndarray, e: float) -> float:
    """Return u_n for the error e_n; a NaN or infinite error holds the last output and counts."""
    if e - e != 0.0:  # NaN or ±inf
        s[STATE.faults] += 1.0
        s[STATE.mode] = hsic.FAULT
        return float(s[STATE.u])
    e_prev = s[STATE.e_prev]
    u_prev = s[STATE.u]
    # Choose the mode with the paper's rule base (it also advances the integral).
    u_rule = hsic.rule(p, s, e)
    mode = int(s[STATE.mode])
    de = e - e_prev
    growing = e * de > 0.0
    if s[STATE.growing] != 0.0 and not growing and e_prev != 0.0:
        # The error just passed an extremum at the previous sample.
        s[STATE.peaks] += 1.0
        s[STATE.memory] = p[PARAMS.memory_decay] * s[STATE.memory] + e_prev
        s[STATE.inhibit_left] = p[PARAMS.inhibit]
    s[STATE.growing] = 1.0 if growing else 0.0
    if mode == hsic.PID_MODE or mode == hsic.PD or mode == hsic.P:
        g = PARAMS.gains + 3 * (0 if mode == hsic.PID_MODE else (1 if mode == hsic.PD else 2))
        kp, ki, kd = p[g], p[g + 1], p[g + 2]
        d = kd / p[PARAMS.dt] if p[PARAMS.per_second] != 0.0 else kd
        if mode == hsic.PID_MODE:
            u = kp * e + d * de + ki * s[STATE.integral]
        elif mode == hsic.PD:
            u = kp * e + d * de
        else:
            u = kp * e
        u += p[PARAMS.memory_gain] * kp * s[STATE.memory]
        if s[STATE.inhibit_left] > 0.0 and mode != hsic.PID_MODE:
            s[STATE.inhibit_left] -= 1.0
            u = u_prev
            mode = INHIBIT
    else:
        u = u_rule
    if p[PARAMS.clamp_all] != 0.0:
        lim = p[PARAMS.u_max]
        u = lim if u > lim else (-lim if u < -lim else u)
    s[STATE.u] = u
    s[STATE.mode] = mode
    return float(u)


def params(
    kp: float, ki: float, kd: float, dt: float, u_max: float, e_thresholds: Sequence[float],
    de_thresholds: Sequence[float], gains: Mapping[str, Sequence[float]] | None = None,
    memory_gain: float = 0.0, memory_decay: float = 0.5, inhibit_samples: int = 0, **reading: str,
) -> np.ndarray:  # fmt: skip
    """Return the parameters' array, checked (see :class:`ExtendedHSIC`)."""
    base = hsic.params(kp, ki, kd, dt, u_max, e_thresholds, de_thresholds, **reading)
    default = (float(kp), float(ki), float(kd))
    table: dict[str, GainSet] = {"pid": default, "pd": default, "p": default}
    for mode, g in (gains or {}).items():
        if mode not in table:
            raise ParameterError("gains", mode, "keys must be 'pid', 'pd' or 'p'")
        try:
            k = tuple(float(x) for x in g)
        except (TypeError, ValueError):
            raise ParameterError(f"gains.{mode}", g, "must be (kp, ki, kd)") from None
        if len(k) != 3 or not all(math.isfinite(x) for x in k):
            raise ParameterError(f"gains.{mode}", g, "must be three finite numbers (kp, ki, kd)")
        table[mode] = k
    km = check_finite("memory_gain", memory_gain)
    if km < 0.0:
        raise ParameterError("memory_gain", memory_gain, "must be >= 0")
    lam = check_finite("memory_decay", memory_decay)
    if not 0.0 <= lam <= 1.0:
        raise ParameterError("memory_decay", memory_decay, "must be in [0, 1]")
    if int(inhibit_samples) != inhibit_samples or inhibit_samples < 0:
        raise ParameterError("inhibit_samples", inhibit_samples, "must be an integer >= 0")
    p = new(
        PARAMS, gains=[*table["pid"], *table["pd"], *table["p"]], memory_gain=km, memory_decay=lam,
        inhibit=float(inhibit_samples), per_second=float(reading.get("derivative",
        "per_second") == "per_second"),
    )  # fmt: skip
    p[: base.size] = base
    return p


class ExtendedHSIC(KernelController):
    """HSIC with gains per mode, peak memory and an inhibition hold after each peak.

    Parameters
    ----------
    kp, ki, kd, dt, u_max, e_thresholds, de_thresholds
        As for :class:`~polishbot.control.HSIC`; the gains are the default of every mode.
    gains : mapping of mode name to (kp, ki, kd), optional
        Gains of the "pid", "pd" and "p" modes (ki is used by "pid" only, kd by "pid", "pd").
    memory_gain : float
        k_m >= 0, the weight of the remembered peaks (0 disables the memory).
    memory_decay : float
        λ in [0, 1]: how much of the memory survives each new peak.
    inhibit_samples : int
        Samples to hold the output after each detected peak (0 disables it).
    """

    kind = "extended-hsic"

    def __init__(
        self, kp: float, ki: float, kd: float, dt: float, u_max: float, e_thresholds: Sequence[float],
        de_thresholds: Sequence[float], gains: Mapping[str, Sequence[float]] | None = None,
        memory_gain: float = 0.0, memory_decay: float = 0.5, inhibit_samples: int = 0, **reading: str,
    ) -> None:  # fmt: skip
        p = params(
            kp, ki, kd, dt, u_max, e_thresholds, de_thresholds, gains, memory_gain, memory_decay,
            inhibit_samples, **reading,
        )  # fmt: skip
        super().__init__(p, dt)
        self.kp, self.ki, self.kd, self.u_max = float(kp), float(ki), float(kd), float(u_max)
        self.e_thresholds = hsic.check_thresholds("e_thresholds", e_thresholds)
        self.de_thresholds = hsic.check_thresholds("de_thresholds", de_thresholds)
        g = p[PARAMS.gains : PARAMS.gains + 9].tolist()
        self.gains: dict[str, GainSet] = {"pid": tuple(g[0:3]), "pd": tuple(g[3:6]), "p": tuple(g[6:9])}
        self.memory_gain, self.memory_decay = float(memory_gain), float(memory_decay)
        self.inhibit_samples = int(inhibit_samples)
        self.reading: dict[str, Any] = dict(reading)


class ExtendedHSICGains(FrozenModel):
    """ExtendedHSIC's gains and thresholds, its peak memory and inhibition (positional form),
    in the force loop; the defaults its best of ``polishbot tune-force`` on the default job."""

    kp: float = Key(9.23, ge=0, le=1e6, allow_inf_nan=False)
    ki: float = Key(636.0, ge=0, le=1e6, allow_inf_nan=False)
    kd: float = Key(0.0, ge=0, le=1e3, allow_inf_nan=False)
    e_thresholds_N: tuple[Threshold, Threshold, Threshold, Threshold] = (3.32, 1.66, 0.553, 0.111)
    de_thresholds_N: tuple[Threshold, Threshold, Threshold, Threshold] = (5.0, 2.0, 0.5, 0.1)
    _decreasing = field_validator("e_thresholds_N", "de_thresholds_N")(strictly_decreasing)
    memory_gain: float = Key(0.2, ge=0, le=10.0, allow_inf_nan=False)
    inhibit_samples: int = Key(5, ge=0, le=10000)


def _build(config: ExtendedHSICGains, dt: float, u_max: float) -> np.ndarray:
    return params(
        config.kp, config.ki, config.kd, dt, u_max, config.e_thresholds_N, config.de_thresholds_N,
        memory_gain=config.memory_gain, inhibit_samples=config.inhibit_samples,
    )  # fmt: skip


CONTROLLER = plugins.Controller(
    name="extended-hsic",
    params=PARAMS,
    state=STATE,
    config=ExtendedHSICGains,
    build=_build,
    reset=reset,
    update=update,
    modes=MODES,
    tune={"kp": (0.01, 10.0, True), "ki": (1.0, 5000.0, True), "e_thresholds_N": (0.1, 10.0, True)},
    doc="HSIC with gains per mode, peak memory and an inhibition hold",
)
plugins.register(CONTROLLER)
