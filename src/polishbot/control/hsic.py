"""Human-simulated intelligent control (HSIC), eqs. (14)-(19) of the paper.

At sample n the controller receives the error e_n and forms Δe_n = e_n − e_{n−1} (eq. 15). The
characteristic elements (eq. 16) are

    q1: e_n·Δe_n <= 0     q2: |e_n| >= e1   q3: |e_n| >= e2   q4: |e_n| >= e3   q5: |e_n| >= e4
                          q6: |ė_n| >= ė1   q7: |ė_n| >= ė2   q8: |ė_n| >= ė3   q9: |ė_n| >= ė4

the characteristic model (eq. 17)

    φ1 = q2
    φ2 = ¬q1 ∧ ¬q2
    φ3 = (q1 ∧ ¬q2 ∧ q5 ∧ ¬q8) ∨ (q1 ∧ ¬q2 ∧ q4 ∧ ¬q7 ∧ q8) ∨ (q1 ∧ ¬q2 ∧ q3 ∧ ¬q6 ∧ q7)
    φ4 = (q1 ∧ ¬q2 ∧ q3 ∧ q6) ∨ (q1 ∧ ¬q3 ∧ q7) ∨ (q1 ∧ ¬q4 ∧ ¬q7 ∧ q8) ∨ (q1 ∧ ¬q5 ∧ ¬q8 ∧ q9)
    φ5 = q1 ∧ ¬q5 ∧ ¬q9

the control modes (eq. 18) ψ1 PID, ψ2 bang-bang sgn(e)·U_max, ψ3 PD, ψ4 P, ψ5 hold u_{n−1},
and the rules (eq. 19) ω1: φ1 ⇒ ψ2, ω2: φ2 ⇒ ψ1, ω3: φ3 ⇒ ψ4, ω4: φ4 ⇒ ψ3, ω5: φ5 ⇒ ψ5.

The paper leaves several points open; the default reading, each point an option:

* ``rate="per_sample"``: ė_n in q6-q9 is Δe_n (the thresholds are given in mm, ERRATA item 14);
  ``"per_second"`` uses Δe_n/dt;
* ``derivative="per_second"``: the D term is K_d·Δe_n/dt; ``"per_sample"`` uses K_d·Δe_n;
* ``integrate="always"``: Σe·dt accumulates every sample; ``"in_pid_mode"`` only under ψ1;
* ``clamp="all"``: the output is clamped to ±U_max in every mode; ``"none"`` only bang-bang
  is bounded;
* ``first_difference="from_zero"``: e_0 = 0, so Δe_1 = e_1; ``"zero"`` takes Δe_1 = 0;
* ``form="positional"``: each mode's law of eq. (18) gives u_n itself, as printed;
  ``"incremental"`` reads them as increments on the held output, the velocity form common in
  the HSIC literature: ψ1 u_n = u_{n−1} + K_p·Δe_n + K_i·e_n·T + K_d·(Δe_n − Δe_{n−1})/T,
  ψ3 the same without the K_i term, ψ4 u_n = u_{n−1} + K_p·Δe_n, ψ5 u_n = u_{n−1}, ψ2 as
  printed. Always in ψ1 it equals the positional PID; the modes then differ in whether the
  integral action goes on, instead of dropping it (which, where the integral carries the output,
  as in a force loop against a wall that deviates from its drawing, throws the output back
  toward zero at every switch into ψ3 or ψ4).

The module is one controller of the registry (:mod:`polishbot.plugins`): the layouts of its
parameters and state, the scenario's keys (``[control.hsic]``), and the kernels :func:`reset`
and :func:`update` that the compiled loop runs compiled and :class:`HSIC` in the interpreter.
:func:`characteristic_elements` and :func:`characteristic_model` write eqs. (16) and (17) as
printed, the oracle of the kernel's mode choice on a grid (``tests/control``).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Annotated, Literal

import numpy as np
from pydantic import Field as Key
from pydantic import field_validator

from polishbot import plugins
from polishbot._model import FrozenModel
from polishbot.control.base import KernelController, check_finite, check_positive
from polishbot.errors import ParameterError
from polishbot.kernels import kernel
from polishbot.layout import Field, layout, new

__all__ = [
    "CONTROLLER", "HSIC", "MODES", "PARAMS", "STATE", "HSICGains", "characteristic_elements",
    "characteristic_model", "reset", "rule_mode", "update",
]  # fmt: skip

#: The control modes ψ1..ψ5 by name, then the hold after a non-finite error (codes 0..5).
MODES = ("pid", "bang-bang", "pd", "p", "hold", "fault-hold")
PID_MODE, BANG, PD, P, HOLD, FAULT = range(6)
PSI = {"pid": 1, "bang-bang": 2, "pd": 3, "p": 4, "hold": 5}

PARAMS = layout(
    "HSIC parameters",
    Field("kp", "u/e", "proportional gain"),
    Field("ki", "u/(e·s)", "integral gain"),
    Field("kd", "u·s/e", "derivative gain"),
    Field("dt", "s", "sampling period"),
    Field("u_max", "u", "U_max: the bang-bang output and the clamp"),
    Field("e_th", "e", "the error thresholds e1 > e2 > e3 > e4 > 0", length=4),
    Field("de_th", "e", "the thresholds of the error's change ė1 > ... > ė4 > 0", length=4),
    Field("rate_scale", "1/s", "ė = Δe × this: 1 per sample, 1/dt per second"),
    Field("d_scale", "u/e", "the D term's factor on Δe: kd/dt per second, kd per sample"),
    Field("integrate_always", "", "1: Σe·dt every sample; 0: under ψ1 only", "bool"),
    Field("clamp_all", "", "1: clamped to ±U_max in every mode", "bool"),
    Field("first_zero", "", "1: the first Δe is 0", "bool"),
    Field("incremental", "", "1: the modes' laws as increments on the held output", "bool"),
)
STATE = layout(
    "HSIC state",
    Field("e_prev", "e", "the last error"),
    Field("de_prev", "e", "the last change of the error"),
    Field("integral", "e·s", "Σe·dt"),
    Field("u", "u", "the last output"),
    Field("n", "", "updates since the reset", "i8"),
    Field("mode", "", "the last mode's code (MODES)", "i8"),
    Field("faults", "", "non-finite errors received", "i8"),
)


def check_thresholds(name: str, values: Sequence[float]) -> tuple[float, float, float, float]:
    """Return four thresholds strictly decreasing and positive, or raise naming ``name``."""
    try:
        t = tuple(float(v) for v in values)
    except (TypeError, ValueError):
        raise ParameterError(name, values, "must be four numbers") from None
    if len(t) != 4:
        raise ParameterError(name, values, "must hold exactly four thresholds")
    if not all(math.isfinite(x) for x in t):
        raise ParameterError(name, values, "must be finite")
    if not (t[0] > t[1] > t[2] > t[3] > 0.0):
        raise ParameterError(name, values, "must be strictly decreasing and positive (1 > 2 > 3 > 4 > 0)")
    return t


def characteristic_elements(
    e: float, de: float, rate: float, e_th: Sequence[float], de_th: Sequence[float]
) -> tuple[bool, ...]:
    """Return (q1, ..., q9) of eq. (16) for error e, change Δe and rate ė (see module doc)."""
    ae, ar = abs(e), abs(rate)
    return (
        e * de <= 0.0,
        ae >= e_th[0],
        ae >= e_th[1],
        ae >= e_th[2],
        ae >= e_th[3],
        ar >= de_th[0],
        ar >= de_th[1],
        ar >= de_th[2],
        ar >= de_th[3],
    )


def characteristic_model(q: Sequence[bool]) -> tuple[bool, bool, bool, bool, bool]:
    """Return (φ1, ..., φ5) of eq. (17) from (q1, ..., q9), written as printed."""
    q1, q2, q3, q4, q5, q6, q7, q8, q9 = q
    phi1 = q2
    phi2 = (not q1) and (not q2)
    phi3 = (
        (q1 and not q2 and q5 and not q8)
        or (q1 and not q2 and q4 and not q7 and q8)
        or (q1 and not q2 and q3 and not q6 and q7)
    )
    phi4 = (
        (q1 and not q2 and q3 and q6)
        or (q1 and not q3 and q7)
        or (q1 and not q4 and not q7 and q8)
        or (q1 and not q5 and not q8 and q9)
    )
    phi5 = q1 and not q5 and not q9
    return phi1, phi2, phi3, phi4, phi5


#: Eq. (19): φ_k ⇒ ψ, as mode names.
RULES = ("bang-bang", "pid", "p", "pd", "hold")


def rule_mode(e: float, de: float, rate: float, e_th: Sequence[float], de_th: Sequence[float]) -> str:
    """Return the mode that rules (19) choose; raises if no or several φ hold (never, tested)."""
    phis = characteristic_model(characteristic_elements(e, de, rate, e_th, de_th))
    chosen = [RULES[k] for k in range(5) if phis[k]]
    if len(chosen) != 1:
        raise AssertionError(f"rule base not exclusive/exhaustive at e={e}, Δe={de}: {chosen}")
    return chosen[0]


@kernel
def reset(p: np.ndarray, s: np.ndarray) -> None:
    """Set the state to its start: e_0 = 0, Σe = 0, u_0 = 0, the mode ψ5 (hold)."""
    for i in range(s.shape[0]):
        s[i] = 0.0
    s[STATE.mode] = HOLD


@kernel
def rule(p: np.ndarray, s: np.ndarray, e: float) -> float:
    """Return u_n by the rules (17)–(19) for the error e_n (finite) and advance the state: the
    rule base's step, which :class:`~polishbot.control.extended.ExtendedHSIC` builds on."""
    de = e - s[STATE.e_prev]
    if s[STATE.n] == 0.0 and p[PARAMS.first_zero] != 0.0:
        de = 0.0
    s[STATE.n] += 1.0
    r = de * p[PARAMS.rate_scale]
    ae = e if e >= 0.0 else -e
    ar = r if r >= 0.0 else -r
    q1 = e * de <= 0.0
    q2, q3, q4, q5 = (
        ae >= p[PARAMS.e_th], ae >= p[PARAMS.e_th + 1], ae >= p[PARAMS.e_th + 2], ae >= p[PARAMS.e_th + 3]
    )  # fmt: skip
    q6, q7, q8, q9 = (
        ar >= p[PARAMS.de_th], ar >= p[PARAMS.de_th + 1], ar >= p[PARAMS.de_th + 2], ar >= p[PARAMS.de_th + 3]
    )  # fmt: skip
    # Eqs. (17) and (19), written as printed (their exhaustiveness is tested on a grid).
    if q2:
        mode = BANG
    elif not q1:
        mode = PID_MODE
    elif (q5 and not q8) or (q4 and not q7 and q8) or (q3 and not q6 and q7):
        mode = P
    elif (q3 and q6) or (not q3 and q7) or (not q4 and not q7 and q8) or (not q5 and not q8 and q9):
        mode = PD
    else:  # φ5: q1 ∧ ¬q5 ∧ ¬q9
        mode = HOLD
    dt, kp, ki = p[PARAMS.dt], p[PARAMS.kp], p[PARAMS.ki]
    if p[PARAMS.integrate_always] != 0.0 or mode == PID_MODE:
        s[STATE.integral] += e * dt
    if mode == BANG:
        umax = p[PARAMS.u_max]
        u = umax if e > 0.0 else (-umax if e < 0.0 else 0.0)
    elif p[PARAMS.incremental] != 0.0:
        u = s[STATE.u]
        if mode != HOLD:
            u += kp * de
            if mode != P:
                u += p[PARAMS.d_scale] * (de - s[STATE.de_prev])
            if mode == PID_MODE:
                u += ki * e * dt
    elif mode == PID_MODE:
        u = kp * e + p[PARAMS.d_scale] * de + ki * s[STATE.integral]
    elif mode == PD:
        u = kp * e + p[PARAMS.d_scale] * de
    elif mode == P:
        u = kp * e
    else:
        u = s[STATE.u]
    if p[PARAMS.clamp_all] != 0.0:
        lim = p[PARAMS.u_max]
        u = lim if u > lim else (-lim if u < -lim else u)
    s[STATE.e_prev] = e
    s[STATE.de_prev] = de
    s[STATE.u] = u
    s[STATE.mode] = mode
    return float(u)


@kernel
def update(p: np.ndarray, s: np.ndarray, e: float) -> float:
    """Return u_n for the error e_n; a NaN or infinite error holds the last output and counts."""
    if e - e != 0.0:  # NaN or ±inf (x − x is 0.0 for every finite x)
        s[STATE.faults] += 1.0
        s[STATE.mode] = FAULT
        return float(s[STATE.u])
    return rule(p, s, e)


READINGS: dict[str, tuple[str, str]] = {
    "rate": ("per_sample", "per_second"),
    "derivative": ("per_second", "per_sample"),
    "integrate": ("always", "in_pid_mode"),
    "clamp": ("all", "none"),
    "first_difference": ("from_zero", "zero"),
    "form": ("positional", "incremental"),
}


def params(
    kp: float, ki: float, kd: float, dt: float, u_max: float, e_thresholds: Sequence[float],
    de_thresholds: Sequence[float], rate: str = "per_sample", derivative: str = "per_second",
    integrate: str = "always", clamp: str = "all", first_difference: str = "from_zero",
    form: str = "positional",
) -> np.ndarray:  # fmt: skip
    """Return the parameters' array, checked (see :class:`HSIC`)."""
    kp, ki, kd = check_finite("kp", kp), check_finite("ki", ki), check_finite("kd", kd)
    dt, u_max = check_positive("dt", dt), check_positive("u_max", u_max)
    e_th = check_thresholds("e_thresholds", e_thresholds)
    de_th = check_thresholds("de_thresholds", de_thresholds)
    chosen = {"rate": rate, "derivative": derivative, "integrate": integrate, "clamp": clamp,
              "first_difference": first_difference, "form": form}  # fmt: skip
    for name, value in chosen.items():
        if value not in READINGS[name]:
            raise ParameterError(name, value, f"must be one of {', '.join(READINGS[name])}")
    return new(
        PARAMS, kp=kp, ki=ki, kd=kd, dt=dt, u_max=u_max, e_th=e_th, de_th=de_th,
        rate_scale=1.0 if rate == "per_sample" else 1.0 / dt,
        d_scale=kd / dt if derivative == "per_second" else kd,
        integrate_always=float(integrate == "always"), clamp_all=float(clamp == "all"),
        first_zero=float(first_difference == "zero"), incremental=float(form == "incremental"),
    )  # fmt: skip


class HSIC(KernelController):
    """The paper's HSIC rule base, eqs. (14)-(19), with the reading documented in the module.

    Parameters
    ----------
    kp, ki, kd : float
        Gains of the PID, PD and P modes.
    dt : float
        Sampling period [s], > 0.
    u_max : float
        U_max, the bang-bang output and the clamp, > 0.
    e_thresholds : (e1, e2, e3, e4)
        Error thresholds, e1 > e2 > e3 > e4 > 0 (units of the error).
    de_thresholds : (ė1, ė2, ė3, ė4)
        Thresholds of the error's change, ė1 > ė2 > ė3 > ė4 > 0 (per sample by default).
    rate, derivative, integrate, clamp, first_difference, form : str
        The reading of the open points; see the module docstring.

    Readable state: ``e_prev``, ``integral``, ``u``, ``mode`` (the last mode's name), ``psi``
    (its index 1..5), ``faults``.
    """

    kind = "hsic"

    def __init__(
        self,
        kp: float,
        ki: float,
        kd: float,
        dt: float,
        u_max: float,
        e_thresholds: Sequence[float],
        de_thresholds: Sequence[float],
        rate: Literal["per_sample", "per_second"] = "per_sample",
        derivative: Literal["per_second", "per_sample"] = "per_second",
        integrate: Literal["always", "in_pid_mode"] = "always",
        clamp: Literal["all", "none"] = "all",
        first_difference: Literal["from_zero", "zero"] = "from_zero",
        form: Literal["positional", "incremental"] = "positional",
    ) -> None:
        p = params(
            kp, ki, kd, dt, u_max, e_thresholds, de_thresholds, rate, derivative, integrate, clamp,
            first_difference, form,
        )  # fmt: skip
        super().__init__(p, dt)
        self.kp, self.ki, self.kd, self.u_max = float(kp), float(ki), float(kd), float(u_max)
        self.e_thresholds = check_thresholds("e_thresholds", e_thresholds)
        self.de_thresholds = check_thresholds("de_thresholds", de_thresholds)
        self.rate, self.derivative, self.integrate = rate, derivative, integrate
        self.clamp, self.first_difference, self.form = clamp, first_difference, form

    @property
    def psi(self) -> int:
        """Return the index of the last mode ψ1..ψ5 (0 after a fault)."""
        return PSI.get(self.mode, 0)


#: Bounded elements of the thresholds: a force error [N] and its change per sample.
Threshold = Annotated[float, Key(gt=0, le=1e4, allow_inf_nan=False)]


def strictly_decreasing(cls: type, value: tuple[float, ...]) -> tuple[float, ...]:
    """A field validator: HSIC's own rule for its thresholds; the error names the key."""
    check_thresholds("", value)
    return value


class HSICGains(FrozenModel):
    """HSIC's gains in the force loop (output units per N of error, K_i per N·s, K_d per N/s),
    thresholds (N of force error, N per sample of its change) and reading. The defaults are its
    best of ``polishbot tune-force`` on the default job (docs/force_loop_tuning.md)."""

    kp: float = Key(6.49, ge=0, le=1e6, allow_inf_nan=False)
    ki: float = Key(165.0, ge=0, le=1e6, allow_inf_nan=False)
    kd: float = Key(0.0, ge=0, le=1e3, allow_inf_nan=False)
    e_thresholds_N: tuple[Threshold, Threshold, Threshold, Threshold] = (8.92, 2.97, 0.892, 0.0892)
    de_thresholds_N: tuple[Threshold, Threshold, Threshold, Threshold] = (5.0, 2.0, 0.5, 0.1)
    form: Literal["positional", "incremental"] = "incremental"

    _decreasing = field_validator("e_thresholds_N", "de_thresholds_N")(strictly_decreasing)


def _build(config: HSICGains, dt: float, u_max: float) -> np.ndarray:
    return params(
        config.kp, config.ki, config.kd, dt, u_max, config.e_thresholds_N, config.de_thresholds_N,
        form=config.form,
    )  # fmt: skip


CONTROLLER = plugins.Controller(
    name="hsic",
    params=PARAMS,
    state=STATE,
    config=HSICGains,
    build=_build,
    reset=reset,
    update=update,
    modes=MODES,
    tune={"kp": (0.01, 10.0, True), "ki": (1.0, 5000.0, True), "e_thresholds_N": (0.1, 10.0, True)},
    doc="the paper's rule base, eqs. (14)-(19)",
)
plugins.register(CONTROLLER)
