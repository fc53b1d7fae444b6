"""Tuning by seeded differential evolution, with the same evaluation budget for each controller.

Each controller is tuned on one plant and reference to the least mean |r − y|, its whole
population evaluated at once by :func:`~polishbot.control.batch.simulate_batch`. The actuator
limit is the same for all (u_max = the paper's 10): HSIC's U_max is tuned within (0, limit].

* PID: kp, ki, kd.
* HSIC (the paper's rule base, its gains kept at the paper's): the thresholds e1..e4, ė1..ė4
  (as positive increments, so that they stay strictly decreasing) and U_max.
* ExtendedHSIC (thresholds kept at the paper's): the PID-mode gains, the PD- and P-mode gains,
  the memory gain and decay, and the inhibition hold.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt
from scipy.optimize import differential_evolution

from polishbot.control.batch import simulate_batch
from polishbot.control.example import PAPER
from polishbot.control.plant import DiscretePlant
from polishbot.errors import ParameterError

__all__ = ["TuneResult", "tune_controllers"]

Array = npt.NDArray[np.float64]
POPSIZE = 15


@dataclass(frozen=True)
class TuneResult:
    """The best parameters found for one controller, its mean error and the evaluations used."""

    controller: str
    mae: float
    params: dict[str, float]
    evaluations: int
    paper_mae: float


def _paper_thresholds() -> dict[str, float]:
    e, d = PAPER.e_thresholds, PAPER.de_thresholds
    return {
        "e1": e[0],
        "e2": e[1],
        "e3": e[2],
        "e4": e[3],
        "de1": d[0],
        "de2": d[1],
        "de3": d[2],
        "de4": d[3],
    }


def _pid_params(x: Array, limit: float) -> dict[str, Any]:
    return {"kp": x[0], "ki": x[1], "kd": x[2], "u_max": limit}


def _hsic_params(x: Array, limit: float) -> dict[str, Any]:
    e4, e3, e2, e1 = np.cumsum(x[0:4], axis=0)
    d4, d3, d2, d1 = np.cumsum(x[4:8], axis=0)
    return {
        "kp": PAPER.kp, "ki": PAPER.ki, "kd": PAPER.kd, "u_max": x[8],
        "e1": e1, "e2": e2, "e3": e3, "e4": e4, "de1": d1, "de2": d2, "de3": d3, "de4": d4,
    }  # fmt: skip


def _ext_params(x: Array, limit: float) -> dict[str, Any]:
    return {
        "kp": x[0], "ki": x[1], "kd": x[2], "kp_pd": x[3], "kd_pd": x[4], "kp_p": x[5],
        "memory_gain": x[6], "memory_decay": x[7], "inhibit_samples": np.round(x[8]), "u_max": limit,
        **_paper_thresholds(),
    }  # fmt: skip


SPACES = {
    "pid": (_pid_params, [(0.0, 5.0), (0.0, 50.0), (0.0, 0.05)], ("kp", "ki", "kd")),
    "hsic": (
        _hsic_params,
        [(0.01, 5.0)] * 4 + [(0.01, 5.0)] * 4 + [(0.1, 1.0)],
        ("e1", "e2", "e3", "e4", "de1", "de2", "de3", "de4", "u_max"),
    ),
    "extended-hsic": (
        _ext_params,
        [
            (0.0, 5.0),
            (0.0, 50.0),
            (0.0, 0.05),
            (0.0, 5.0),
            (0.0, 0.05),
            (0.0, 5.0),
            (0.0, 1.0),
            (0.0, 1.0),
            (0.0, 20.0),
        ],
        ("kp", "ki", "kd", "kp_pd", "kd_pd", "kp_p", "memory_gain", "memory_decay", "inhibit_samples"),
    ),
}


def tune_controllers(
    plant: DiscretePlant,
    reference: Any,
    budget: int = 3000,
    seed: int = 0,
    limit: float = PAPER.u_max,
    controllers: tuple[str, ...] = ("pid", "hsic", "extended-hsic"),
) -> list[TuneResult]:
    """Return the tuned result of each controller; each gets ``budget`` loop evaluations.

    The paper's parameters are evaluated too (``paper_mae``) for reference.
    """
    if budget < 100:
        raise ParameterError("budget", budget, "must be >= 100 evaluations")
    r = np.asarray(reference, dtype=np.float64)
    results = []
    for name in controllers:
        if name not in SPACES:
            raise ParameterError("controller", name, f"must be one of {', '.join(SPACES)}")
        to_params, bounds, names = SPACES[name]
        bounds = [
            (lo, hi * limit) if name == "hsic" and i == 8 else (lo, hi) for i, (lo, hi) in enumerate(bounds)
        ]
        dim = len(bounds)
        # At least two generations within the budget; the population shrinks for small budgets.
        popsize = max(1, min(POPSIZE, budget // (2 * dim)))
        pop = popsize * dim
        maxiter = max(budget // pop - 1, 1)
        count = [0]

        def cost(x: Array, to_params: Any = to_params, name: str = name, count: list[int] = count) -> Array:
            xx = np.atleast_2d(x.T).T if x.ndim == 1 else x
            count[0] += xx.shape[1] if xx.ndim == 2 else 1
            mae = simulate_batch(name, to_params(xx, limit), plant, r)  # type: ignore[arg-type]
            return np.where(np.isfinite(mae), mae, np.inf)  # a diverged loop: the worst, never NaN

        res = differential_evolution(
            cost,
            bounds,
            popsize=popsize,
            maxiter=maxiter,
            seed=seed,
            tol=0.0,
            atol=0.0,
            polish=False,
            vectorized=True,
            updating="deferred",
            init="latinhypercube",
        )
        best = to_params(np.asarray(res.x)[:, None], limit)
        params = {k: float(np.ravel(best[k])[0]) for k in (*names, "u_max") if k in best}
        results.append(
            TuneResult(name, float(res.fun), params, count[0], float(_paper_mae(name, plant, r, limit)))
        )
    return results


def _paper_mae(name: str, plant: DiscretePlant, r: Array, limit: float) -> float:
    base = {"kp": PAPER.kp, "ki": PAPER.ki, "kd": PAPER.kd, "u_max": limit}
    if name == "pid":
        return float(simulate_batch("pid", base, plant, r)[0])
    params = {**base, **_paper_thresholds()}
    if name == "hsic":
        return float(simulate_batch("hsic", params, plant, r)[0])
    ext = {**params, "kp_pd": PAPER.kp, "kd_pd": PAPER.kd, "kp_p": PAPER.kp, "memory_gain": 0.0,
           "memory_decay": 0.5, "inhibit_samples": 0.0}  # fmt: skip
    return float(simulate_batch("extended-hsic", ext, plant, r)[0])
