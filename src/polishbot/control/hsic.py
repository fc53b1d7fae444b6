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
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Literal

from polishbot.control.base import SampledController, check_finite, check_positive
from polishbot.errors import ParameterError

__all__ = ["HSIC", "MODES", "characteristic_elements", "rule_mode"]

#: The control modes ψ1..ψ5 by name.
MODES = ("pid", "bang-bang", "pd", "p", "hold")
PSI = {"pid": 1, "bang-bang": 2, "pd": 3, "p": 4, "hold": 5}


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


class HSIC(SampledController):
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
    (its index 1..5), ``q`` (the last characteristic elements), ``faults``.
    """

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
        self.kp = check_finite("kp", kp)
        self.ki = check_finite("ki", ki)
        self.kd = check_finite("kd", kd)
        self.dt = check_positive("dt", dt)
        self.u_max = check_positive("u_max", u_max)
        self.e_thresholds = check_thresholds("e_thresholds", e_thresholds)
        self.de_thresholds = check_thresholds("de_thresholds", de_thresholds)
        for name, value, allowed in (
            ("rate", rate, ("per_sample", "per_second")),
            ("derivative", derivative, ("per_second", "per_sample")),
            ("integrate", integrate, ("always", "in_pid_mode")),
            ("clamp", clamp, ("all", "none")),
            ("first_difference", first_difference, ("from_zero", "zero")),
            ("form", form, ("positional", "incremental")),
        ):
            if value not in allowed:
                raise ParameterError(name, value, f"must be one of {', '.join(allowed)}")
        self.rate = rate
        self.derivative = derivative
        self.integrate = integrate
        self.clamp = clamp
        self.first_difference = first_difference
        self.form = form
        self._rate_scale = 1.0 if rate == "per_sample" else 1.0 / self.dt
        self._d_scale = self.kd / self.dt if derivative == "per_second" else self.kd
        self.reset()

    def reset(self) -> None:
        """Return to the initial state: e_0 = 0, Σe = 0, u_0 = 0."""
        self.e_prev = 0.0
        self.de_prev = 0.0
        self.integral = 0.0
        self.u = 0.0
        self.n = 0
        self.q: tuple[bool, ...] = (False,) * 9
        self._mode = "hold"
        self._faults = 0

    @property
    def psi(self) -> int:
        """Return the index of the last mode ψ1..ψ5 (0 after a fault)."""
        return PSI.get(self._mode, 0)

    def update(self, error: float) -> float:
        """Return u_n for the error e_n."""
        e = float(error)
        if e - e != 0.0:  # NaN or ±inf (x − x is 0.0 for every finite x)
            return self._hold_on_fault()
        de = e - self.e_prev
        if self.n == 0 and self.first_difference == "zero":
            de = 0.0
        self.n += 1
        r = de * self._rate_scale
        e1, e2, e3, e4 = self.e_thresholds
        d1, d2, d3, d4 = self.de_thresholds
        ae = e if e >= 0.0 else -e
        ar = r if r >= 0.0 else -r
        q1 = e * de <= 0.0
        q2, q3, q4, q5 = ae >= e1, ae >= e2, ae >= e3, ae >= e4
        q6, q7, q8, q9 = ar >= d1, ar >= d2, ar >= d3, ar >= d4
        self.q = (q1, q2, q3, q4, q5, q6, q7, q8, q9)
        # Eqs. (17) and (19), written as printed (their exhaustiveness is tested on a grid).
        if q2:
            mode = "bang-bang"
        elif not q1:
            mode = "pid"
        elif (q5 and not q8) or (q4 and not q7 and q8) or (q3 and not q6 and q7):
            mode = "p"
        elif (q3 and q6) or (not q3 and q7) or (not q4 and not q7 and q8) or (not q5 and not q8 and q9):
            mode = "pd"
        else:  # φ5: q1 ∧ ¬q5 ∧ ¬q9
            mode = "hold"
        if self.integrate == "always" or mode == "pid":
            self.integral += e * self.dt
        if mode == "bang-bang":
            u = self.u_max if e > 0.0 else (-self.u_max if e < 0.0 else 0.0)
        elif self.form == "incremental":
            u = self.u
            if mode != "hold":
                u += self.kp * de
                if mode != "p":
                    u += self._d_scale * (de - self.de_prev)
                if mode == "pid":
                    u += self.ki * e * self.dt
        elif mode == "pid":
            u = self.kp * e + self._d_scale * de + self.ki * self.integral
        elif mode == "pd":
            u = self.kp * e + self._d_scale * de
        elif mode == "p":
            u = self.kp * e
        else:
            u = self.u
        if self.clamp == "all":
            lim = self.u_max
            u = lim if u > lim else (-lim if u < -lim else u)
        self.e_prev = e
        self.de_prev = de
        self.u = u
        self._mode = mode
        return u
