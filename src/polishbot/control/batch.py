"""Many parameter sets of one controller on one plant at once: the example's closed loop
(:func:`polishbot.control.example.closed_loop`, the same kernel) run row by row, compiled.

Used by ``polishbot tune`` (differential evolution evaluates a whole population per call) and
for sweeps. Each row of the parameter arrays is one controller of the kind (its module's
``params``), the reading of :mod:`polishbot.control.hsic` its default; the loop runs the same
reference for every row.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any, Literal

import numpy as np
import numpy.typing as npt

from polishbot import plugins
from polishbot.control import extended, hsic, pid
from polishbot.control.example import closed_loop
from polishbot.control.plant import DiscretePlant
from polishbot.errors import ParameterError
from polishbot.kernels import Fn, call, kernel
from polishbot.layout import spec

__all__ = ["PARAMETERS", "simulate_batch"]

Array = npt.NDArray[np.float64]
Kind = Literal["pid", "hsic", "extended-hsic"]

#: The parameters each kind takes, as arrays of shape (N,) (or scalars, broadcast).
PARAMETERS: dict[str, tuple[str, ...]] = {
    "pid": ("kp", "ki", "kd", "u_max"),
    "hsic": ("kp", "ki", "kd", "u_max", "e1", "e2", "e3", "e4", "de1", "de2", "de3", "de4"),
    "extended-hsic": (
        "kp", "ki", "kd", "u_max", "e1", "e2", "e3", "e4", "de1", "de2", "de3", "de4",
        "kp_pd", "kd_pd", "kp_p", "memory_gain", "memory_decay", "inhibit_samples",
    ),
}  # fmt: skip


def _columns(kind: str, params: Mapping[str, Any]) -> dict[str, Array]:
    if kind not in PARAMETERS:
        raise ParameterError("kind", kind, f"must be one of {', '.join(PARAMETERS)}")
    unknown = sorted(set(params) - set(PARAMETERS[kind]))
    if unknown:
        raise ParameterError(unknown[0], params[unknown[0]], f"unknown parameter for {kind}")
    missing = [k for k in PARAMETERS[kind] if k not in params]
    if missing:
        raise ParameterError(missing[0], None, f"is required for {kind}")
    cols = np.broadcast_arrays(
        *(np.atleast_1d(np.asarray(params[k], dtype=np.float64)) for k in PARAMETERS[kind])
    )
    out = dict(zip(PARAMETERS[kind], (np.array(c, dtype=np.float64) for c in cols), strict=True))
    for k, v in out.items():
        if not np.isfinite(v).all():
            raise ParameterError(k, "array", "must be finite")
    if (out["u_max"] <= 0).any():
        raise ParameterError("u_max", out["u_max"][out["u_max"] <= 0][0], "must be > 0")
    return out


def _row(kind: str, c: dict[str, Array], i: int, dt: float) -> Array:
    """Return row i's parameters' array of the controller ``kind``."""
    v = {k: float(x[i]) for k, x in c.items()}
    if kind == "pid":
        return pid.params(v["kp"], v["ki"], v["kd"], dt, v["u_max"])
    e = (v["e1"], v["e2"], v["e3"], v["e4"])
    de = (v["de1"], v["de2"], v["de3"], v["de4"])
    try:
        if kind == "hsic":
            return hsic.params(v["kp"], v["ki"], v["kd"], dt, v["u_max"], e, de)
        gains = {"pd": (v["kp_pd"], 0.0, v["kd_pd"]), "p": (v["kp_p"], 0.0, 0.0)}
        return extended.params(
            v["kp"], v["ki"], v["kd"], dt, v["u_max"], e, de, gains, v["memory_gain"], v["memory_decay"],
            round(v["inhibit_samples"]),
        )  # fmt: skip
    except ParameterError as exc:
        raise ParameterError(exc.field, f"row {i}: {exc.value!r}", exc.rule) from None


@kernel
def closed_loops(
    b: Array, a: Array, r: Array, P: Array, S: Array, update: Any, reset: Any, mode_slot: int, errors: Array,
) -> None:  # fmt: skip
    """Run :func:`~polishbot.control.example.closed_loop` for each row of ``P`` (state ``S``),
    its errors r − y into the row of ``errors``."""
    n = r.shape[0]
    y, u, mode = np.empty(n), np.empty(n), np.empty(n)
    for i in range(P.shape[0]):
        closed_loop(b, a, r, P[i], S[i], update, reset, mode_slot, y, u, mode)
        for k in range(n):
            errors[i, k] = r[k] - y[k]


def simulate_batch(
    kind: Kind,
    params: Mapping[str, Any],
    plant: DiscretePlant,
    reference: Any,
    return_errors: bool = False,
) -> Array:
    """Return the mean |r − y| of each parameter set, shape (N,) (or the errors, (N, n)).

    Parameters
    ----------
    kind : {"pid", "hsic", "extended-hsic"}
        The controller; its parameters are listed in ``PARAMETERS[kind]`` (thresholds as
        e1..e4 and de1..de4; the extended controller's PID mode uses kp, ki, kd, its PD mode
        kp_pd and kd_pd, its P mode kp_p).
    params : mapping of name to array_like of shape (N,) or scalar
    plant : DiscretePlant
        Strictly proper (b_0 = 0), as in the scalar loop.
    reference : array_like, shape (n,)
        r(k) for k = 1..n.
    """
    c = _columns(kind, params)
    r = np.ascontiguousarray(reference, dtype=np.float64)
    if r.ndim != 1 or not np.isfinite(r).all():
        raise ParameterError("reference", "array", "must be a finite 1-D sequence")
    reg = plugins.controller(kind)
    n_rows = c["kp"].size
    P = np.ascontiguousarray(np.stack([_row(kind, c, i, plant.dt) for i in range(n_rows)]))
    S = np.zeros((n_rows, spec(reg.state).size))
    errors = np.empty((n_rows, r.size))
    call(
        closed_loops, plant.num, plant.den, r, P, S, Fn(plugins.CONTROLLER_UPDATE, reg.update),
        Fn(plugins.CONTROLLER_RESET, reg.reset), spec(reg.state).start("mode"), errors,
    )  # fmt: skip
    if return_errors:
        return errors
    return np.mean(np.abs(errors), axis=1)  # type: ignore[no-any-return]
