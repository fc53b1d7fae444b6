"""Discrete-time plants: a transfer function discretized with a zero-order hold (eq. 21)."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
import numpy.typing as npt

from polishbot.control.base import check_positive
from polishbot.errors import ParameterError
from polishbot.kernels import kernel

__all__ = ["DiscretePlant", "difference_output", "difference_push"]

Array = npt.NDArray[np.float64]


class DiscretePlant:
    """y(k) = −Σ_{i>=1} a_i y(k−i) + Σ_{i>=0} b_i u(k−i), the difference equation (21).

    Parameters
    ----------
    num, den : sequence of float
        Coefficients b_0..b_n and 1, a_1..a_n of the discrete transfer function in z⁻¹
        (``den[0]`` is normalized to 1).
    dt : float
        Sampling period [s].

    The closed loop steps as: ``y = plant.output()`` (from the stored past), then the
    controller computes u(k), then ``plant.push(u)``. This needs b_0 = 0 (strictly proper), as
    every zero-order-hold discretization of a strictly proper G(s) is.
    """

    def __init__(self, num: Sequence[float] | Array, den: Sequence[float] | Array, dt: float) -> None:
        b = np.asarray(num, dtype=np.float64).ravel()
        a = np.asarray(den, dtype=np.float64).ravel()
        if a.size == 0 or a[0] == 0.0 or not np.isfinite(a).all():
            raise ParameterError("den", list(a), "must be finite with a non-zero leading coefficient")
        if b.size == 0 or not np.isfinite(b).all():
            raise ParameterError("num", list(b), "must be finite and not empty")
        if b.size > a.size:
            raise ParameterError("num", list(b), "must not be longer than den (improper)")
        self.dt = check_positive("dt", dt)
        order = a.size - 1
        b = np.concatenate([np.zeros(a.size - b.size), b]) / a[0]
        self.num = b
        self.den = a / a[0]
        self.order = order
        self.reset()

    @classmethod
    def from_transfer_function(cls, num: Sequence[float], den: Sequence[float], dt: float) -> DiscretePlant:
        """Return G(s) = num(s)/den(s) (descending powers of s) discretized by zero-order hold."""
        dt = check_positive("dt", dt)
        n = np.atleast_1d(np.asarray(num, dtype=np.float64))
        d = np.atleast_1d(np.asarray(den, dtype=np.float64))
        if not (np.isfinite(n).all() and np.isfinite(d).all()) or d.size == 0 or d[0] == 0.0:
            raise ParameterError("den", list(d), "must be finite with a non-zero leading coefficient")
        if n.size > d.size:
            raise ParameterError("num", list(n), "must not be of higher degree than den")
        from scipy.signal import cont2discrete  # scipy.signal takes 1 s to import: only when used

        numd, dend, _ = cont2discrete((n, d), dt, method="zoh")
        return cls(np.ravel(numd), np.ravel(dend), dt)

    def reset(self) -> None:
        """Zero the past inputs and outputs."""
        self._u = np.zeros(self.order + 1)  # u(k−1), u(k−2), ...
        self._y = np.zeros(self.order)  # y(k−1), y(k−2), ...
        self._y_now: float | None = None

    def output(self) -> float:
        """Return y(k) from the stored past inputs u(k−1..) and outputs y(k−1..) (b_0 = 0)."""
        y = float(difference_output(self.num, self.den, self._u, self._y))
        self._y_now = y
        return y

    def push(self, u: float) -> None:
        """Store u(k) and y(k) and advance to sample k + 1."""
        y = self._y_now if self._y_now is not None else self.output()
        difference_push(self._u, self._y, float(u), y)
        self._y_now = None

    def simulate(self, u: Any) -> Array:
        """Return y(0..N−1) for the input sequence u(0..N−1), from rest (open loop)."""
        from scipy.signal import lfilter

        x = np.asarray(u, dtype=np.float64)
        if x.ndim != 1 or not np.isfinite(x).all():
            raise ParameterError("u", "array", "must be a finite 1-D sequence")
        return lfilter(self.num, self.den, x)  # type: ignore[no-any-return]

    def __repr__(self) -> str:
        return f"DiscretePlant(num={self.num.tolist()}, den={self.den.tolist()}, dt={self.dt})"


@kernel
def difference_output(b: Array, a: Array, u: Array, y: Array) -> float:
    """Return y(k) = Σ_{i>=1} b_i u(k−i) − a_i y(k−i) of eq. (21) (b_0 = 0) from the past inputs
    ``u`` (u(k−1), u(k−2), ...) and outputs ``y``."""
    out = 0.0
    for i in range(1, a.shape[0]):
        out += b[i] * u[i - 1] - a[i] * y[i - 1]
    return out


@kernel
def difference_push(u: Array, y: Array, uk: float, yk: float) -> None:
    """Shift the past: u(k) and y(k) become the newest of ``u`` and ``y``."""
    for i in range(u.shape[0] - 1, 0, -1):
        u[i] = u[i - 1]
    u[0] = uk
    for i in range(y.shape[0] - 1, 0, -1):
        y[i] = y[i - 1]
    if y.shape[0] > 0:
        y[0] = yk
