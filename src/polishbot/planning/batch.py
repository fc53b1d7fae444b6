"""Batched S-curve planning: many sections at once, the same results as :func:`plan_scurve`.

For users who plan thousands of profiles (tuning, look-ahead, sweeps). The inputs are converted
and broadcast over numpy arrays; then one compiled loop checks every row and runs the scalar
planner's own source (:func:`polishbot.planning.scurve._plan_terms`) on it, on as many threads
as there are cores for a large batch.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from polishbot._threads import run_parts
from polishbot.errors import ParameterError
from polishbot.planning.scurve import (
    Array,
    InfeasibleProfileError,
    SCurveProfile,
    _build,
    _plan_batch_kernel,
    plan_scurve,
)

__all__ = ["SCurveBatch", "plan_scurve_batch"]


@dataclass(frozen=True)
class SCurveBatch:
    """N planned sections as arrays (SI). Row i equals ``plan_scurve`` of the i-th inputs.

    Attributes
    ----------
    distance, v0, vf, vmax, amax, jmax : ndarray, shape (N,)
        The inputs, broadcast.
    phase_durations, phase_lengths : ndarray, shape (N, 7)
        T1..T7 [s] and l1..l7 [m].
    peak_velocity : ndarray, shape (N,)
        [m/s]
    rise_up, rise_down : ndarray, shape (N,)
        The speed changes vp − v0 and vp − vf, formed without rounding vp [m/s].
    """

    distance: Array
    v0: Array
    vf: Array
    vmax: Array
    amax: Array
    jmax: Array
    phase_durations: Array
    phase_lengths: Array
    peak_velocity: Array
    rise_up: Array
    rise_down: Array

    @property
    def duration(self) -> Array:
        """Return the total time of each section [s], shape (N,)."""
        return self.phase_durations.sum(axis=1)  # type: ignore[no-any-return]

    def __len__(self) -> int:
        return len(self.distance)

    def profile(self, i: int) -> SCurveProfile:
        """Return section ``i`` as an :class:`SCurveProfile` (for sampling)."""
        return _build(
            float(self.distance[i]),
            float(self.v0[i]),
            float(self.vf[i]),
            float(self.peak_velocity[i]),
            float(self.vmax[i]),
            float(self.amax[i]),
            float(self.jmax[i]),
            float(self.rise_up[i]),
            float(self.rise_down[i]),
        )


def plan_scurve_batch(distance: Any, v0: Any, vf: Any, vmax: Any, amax: Any, jmax: Any) -> SCurveBatch:
    """Return the time-optimal profiles of N sections; arguments broadcast to shape (N,) [SI].

    The same results as :func:`~polishbot.planning.plan_scurve` row by row, bit for bit (the
    same compiled source). Raises the same errors, for the first offending row; the message
    gives the row's index.
    """
    names = ("distance", "v0", "vf", "vmax", "amax", "jmax")
    given = []
    for name, x in zip(names, (distance, v0, vf, vmax, amax, jmax), strict=True):
        try:
            given.append(np.atleast_1d(np.asarray(x, dtype=np.float64)))
        except (TypeError, ValueError):
            raise ParameterError(name, x, "must be real numbers") from None
    try:
        arrays = np.broadcast_arrays(*given)
    except ValueError:
        shapes = ", ".join(f"{n} {a.shape}" for n, a in zip(names, given, strict=True))
        raise ParameterError("distance", shapes, "the inputs must broadcast to one shape") from None
    if arrays[0].ndim != 1:
        raise ParameterError("distance", f"shape {arrays[0].shape}", "inputs must broadcast to one dimension")
    n = arrays[0].shape[0]
    cols = np.empty((6, n))
    for k in range(6):
        cols[k] = arrays[k]
    speeds, durations, lengths, peaks = np.empty((2, n)), np.empty((n, 7)), np.empty((n, 7)), np.empty((3, n))
    outs = (speeds, durations, lengths, peaks)
    firsts = run_parts(n, lambda start, stop: _plan_batch_kernel(cols, start, stop, *outs))
    bad = [i for i in firsts if i >= 0]
    if bad:
        _raise_for_row(min(bad), *cols)
    return SCurveBatch(
        cols[0],
        speeds[0],
        speeds[1],
        cols[3],
        cols[4],
        cols[5],
        durations,
        lengths,
        peaks[0],
        peaks[1],
        peaks[2],
    )


def _raise_for_row(i: int, *columns: Array) -> None:
    """Raise the scalar planner's error for row ``i``, with the row's index in the message."""
    try:
        plan_scurve(*(float(c[i]) for c in columns))
    except (ParameterError, InfeasibleProfileError) as exc:
        raise _with_row(exc, i) from None
    raise AssertionError(f"row {i} was flagged but plans")  # pragma: no cover


def _with_row(exc: Exception, i: int) -> Exception:
    """Return ``exc`` with the batch row index added to its message."""
    if isinstance(exc, InfeasibleProfileError):
        return InfeasibleProfileError(
            exc.condition, f"row {i}: {exc.args[0].split(': ', 1)[1]}", exc.values, exc.nearest_vf
        )
    if isinstance(exc, ParameterError):
        return ParameterError(f"{exc.field}[{i}]", exc.value, exc.rule)
    return exc
