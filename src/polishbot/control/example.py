"""The paper's example (Sec. 5): HSIC and PID on the third-order plant of eq. (20).

G(s) = 523500 / (s³ + 87.35 s² + 10470 s), sampled at dt = 1 ms with a zero-order hold; 1000
samples at t_k = k·dt, k = 1..1000. At sample k the plant's output y(k) follows from
u(k−1..k−3) and y(k−1..k−3) (eq. 21), the controller is given e(k) = r(k) − y(k) and returns
u(k). The paper does not name its reference; the example's source (Liu Jinkun's digital-PID
example, ERRATA item 15) uses a step, a square wave sign(sin(2π·2·t)) and a sine sin(2π·2·t),
here scaled by an amplitude A (units of the reference: mm).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt
from scipy.optimize import brentq

from polishbot import plugins
from polishbot.control.base import KernelController
from polishbot.control.hsic import HSIC
from polishbot.control.pid import PID
from polishbot.control.plant import DiscretePlant, difference_output, difference_push
from polishbot.errors import ParameterError
from polishbot.kernels import Fn, call, kernel
from polishbot.layout import spec

__all__ = [
    "PAPER",
    "REFERENCES",
    "LoopResult",
    "closed_loop",
    "paper_controllers",
    "paper_plant",
    "reference_signal",
    "reproduce_hsic",
    "run_loop",
]

Array = npt.NDArray[np.float64]


@dataclass(frozen=True)
class PaperExample:
    """The parameters printed in Sec. 5 (and, for the PID clamp, in the example's source)."""

    num: tuple[float, ...] = (523500.0,)
    den: tuple[float, ...] = (1.0, 87.35, 10470.0, 0.0)
    dt: float = 1e-3
    samples: int = 1000
    kp: float = 0.5
    ki: float = 0.001
    kd: float = 0.001
    u_max: float = 10.0
    e_thresholds: tuple[float, float, float, float] = (15.0, 10.0, 5.0, 1.0)
    de_thresholds: tuple[float, float, float, float] = (10.0, 5.0, 1.0, 0.5)
    pid_mae: float = 3.26
    hsic_mae: float = 1.51


PAPER = PaperExample()


def _step(t: Array) -> Array:
    return np.ones_like(t)


def _square(t: Array) -> Array:
    return np.sign(np.sin(2.0 * math.pi * 2.0 * t))


def _sine(t: Array) -> Array:
    return np.sin(2.0 * math.pi * 2.0 * t)


#: The example source's references, of unit amplitude, as functions of t [s].
REFERENCES: dict[str, Callable[[Array], Array]] = {"step": _step, "square": _square, "sine": _sine}


def reference_signal(
    name: str, amplitude: float, samples: int = PAPER.samples, dt: float = PAPER.dt
) -> Array:
    """Return r(t_k) = A·ref(k·dt) for k = 1..samples."""
    if name not in REFERENCES:
        raise ParameterError("reference", name, f"must be one of {', '.join(REFERENCES)}")
    t: Array = np.arange(1, samples + 1, dtype=np.float64) * dt
    return amplitude * REFERENCES[name](t)


def paper_plant() -> DiscretePlant:
    """Return eq. (20) discretized by zero-order hold at 1 ms."""
    return DiscretePlant.from_transfer_function(PAPER.num, PAPER.den, PAPER.dt)


def paper_controllers() -> dict[str, KernelController]:
    """Return the paper's PID and HSIC with the printed parameters."""
    p = PAPER
    return {
        "pid": PID(p.kp, p.ki, p.kd, p.dt, p.u_max),
        "hsic": HSIC(p.kp, p.ki, p.kd, p.dt, p.u_max, p.e_thresholds, p.de_thresholds),
    }


@dataclass(frozen=True)
class LoopResult:
    """One closed-loop run: arrays over k = 1..N (t [s], r, y, e, u, and the mode names)."""

    t: Array
    r: Array
    y: Array
    e: Array
    u: Array
    mode: tuple[str, ...]

    @property
    def mae(self) -> float:
        """Return the mean |r − y| over the run (the paper's average track error)."""
        return float(np.mean(np.abs(self.e)))


@kernel
def closed_loop(
    b: Array, a: Array, r: Array, cp: Array, cs: Array, update: Any, reset: Any, mode_slot: int,
    y_out: Array, u_out: Array, mode_out: Array,
) -> None:  # fmt: skip
    """Run the controller (``update``, ``reset`` on its parameters ``cp`` and state ``cs``) on the
    plant of eq. (21) (``b``, ``a``) from rest, following r(1..N): y(k) from the past, then
    u(k) = update(r(k) − y(k)); into ``y_out``, ``u_out`` and the modes' codes ``mode_out``."""
    reset(cp, cs)
    order = a.shape[0] - 1
    u_hist, y_hist = np.zeros(order + 1), np.zeros(order)
    for k in range(r.shape[0]):
        yk = difference_output(b, a, u_hist, y_hist)
        uk = update(cp, cs, r[k] - yk)
        difference_push(u_hist, y_hist, uk, yk)
        y_out[k], u_out[k], mode_out[k] = yk, uk, cs[mode_slot]


def run_loop(
    controller: KernelController, plant: DiscretePlant, reference: Any, compiled: bool = False
) -> LoopResult:
    """Return the closed loop of ``controller`` on ``plant`` following ``reference`` r(1..N)
    (:func:`closed_loop`, in the interpreter, or compiled)."""
    r = np.ascontiguousarray(reference, dtype=np.float64)
    reg = controller.registration
    n = r.size
    y, u, mode = np.empty(n), np.empty(n), np.empty(n)
    call(
        closed_loop, plant.num, plant.den, r, controller.params, controller.state,
        Fn(plugins.CONTROLLER_UPDATE, reg.update), Fn(plugins.CONTROLLER_RESET, reg.reset),
        spec(reg.state).start("mode"), y, u, mode, compiled=compiled,
    )  # fmt: skip
    plant.reset()
    t: Array = np.arange(1, n + 1, dtype=np.float64) * plant.dt
    names = np.array(reg.modes)[mode.astype(np.int64)]
    return LoopResult(t, r, y, r - y, u, tuple(names.tolist()))


def _mae(name: str, reference: str, amplitude: float) -> float:
    return run_loop(paper_controllers()[name], paper_plant(), reference_signal(reference, amplitude)).mae


def reproduce_hsic(
    amplitudes: tuple[float, ...] = (1.0, 10.0, 20.0),
) -> dict[str, list[dict[str, float | str]]]:
    """Return the example's mean errors of PID and HSIC for each reference and amplitude, and,
    per reference, the amplitude A* at which PID's mean error is the paper's 3.26 (mm)."""
    cases: list[dict[str, float | str]] = []
    for ref in REFERENCES:
        for a in amplitudes:
            cases.append(
                {
                    "reference": ref,
                    "amplitude": a,
                    "pid_mae": _mae("pid", ref, a),
                    "hsic_mae": _mae("hsic", ref, a),
                }
            )
    calibrated: list[dict[str, float | str]] = []
    for ref in REFERENCES:
        a_star = brentq(lambda a, ref=ref: _mae("pid", ref, a) - PAPER.pid_mae, 0.1, 200.0, xtol=1e-10)
        calibrated.append(
            {
                "reference": ref,
                "amplitude": float(a_star),
                "pid_mae": _mae("pid", ref, a_star),
                "hsic_mae": _mae("hsic", ref, a_star),
            }
        )
    return {"cases": cases, "calibrated": calibrated}
