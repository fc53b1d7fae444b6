"""Batched S-curve planning: many sections at once, the same results as :func:`plan_scurve`.

For users who plan thousands of profiles (tuning, look-ahead, sweeps). The inputs are converted
and broadcast as numpy views; then one compiled kernel checks every row and runs the scalar
planner's own steps (:func:`polishbot.planning.scurve._plan_terms`) on blocks of rows, each step
a vector loop (:func:`polishbot.planning.scurve._plan_batch_kernel`), on as many threads as
there are cores for a large batch. ``out=`` plans into an earlier batch's arrays.
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields
from typing import Any

import numpy as np

from polishbot._threads import run_parts
from polishbot.errors import ParameterError
from polishbot.planning.scurve import (
    Array,
    InfeasibleProfileError,
    SCurveProfile,
    batch_kernel,
    build_profile,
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
    #: The four tables the arrays above are views of (sections, durations, lengths and peaks, as
    #: :func:`~polishbot.planning.scurve._plan_batch_kernel` fills them), for ``out=``.
    _tables: tuple[Array, ...] = field(default=(), repr=False, compare=False)

    def __reduce__(self) -> tuple[Any, ...]:
        """Pickle and copy the arrays without the tables: a copy's arrays are no longer views of
        them, so a copy is not taken as ``out=``."""
        return (SCurveBatch, tuple(getattr(self, f.name) for f in fields(self) if f.name != "_tables"))

    @property
    def duration(self) -> Array:
        """Return the total time of each section [s], shape (N,)."""
        return self.phase_durations.sum(axis=1)  # type: ignore[no-any-return]

    def __len__(self) -> int:
        return len(self.distance)

    def profile(self, i: int) -> SCurveProfile:
        """Return section ``i`` as an :class:`SCurveProfile` (for sampling)."""
        return build_profile(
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


def plan_scurve_batch(
    distance: Any, v0: Any, vf: Any, vmax: Any, amax: Any, jmax: Any, out: SCurveBatch | None = None
) -> SCurveBatch:
    """Return the time-optimal profiles of N sections; arguments broadcast to shape (N,) [SI].

    The same results as :func:`~polishbot.planning.plan_scurve` row by row, bit for bit (the
    same compiled source). Raises the same errors, for the first offending row; the message
    gives the row's index.

    ``out``, a batch of N sections an earlier call returned, is filled with the results instead
    of new arrays, and returned: for planning in a loop without taking fresh memory each time
    (which costs more than the planning where the system maps it page by page). Its arrays are
    overwritten, and undefined after an error. The inputs may be its own arrays (those are copied
    first).
    """
    names = ("distance", "v0", "vf", "vmax", "amax", "jmax")
    given = []
    for name, x in zip(names, (distance, v0, vf, vmax, amax, jmax), strict=True):
        try:
            a = np.asarray(x, dtype=np.float64)
        except (TypeError, ValueError):
            raise ParameterError(name, x, "must be real numbers") from None
        given.append(a if a.flags.aligned else a.copy())
    sizes = {a.shape[0] for a in given if a.ndim == 1 and a.shape[0] != 1}
    if any(a.ndim > 1 for a in given) or len(sizes) > 1:
        shapes = ", ".join(f"{n} {a.shape}" for n, a in zip(names, given, strict=True))
        try:
            shape = np.broadcast_shapes(*(a.shape for a in given))
        except ValueError:
            raise ParameterError("distance", shapes, "the inputs must broadcast to one shape") from None
        raise ParameterError("distance", f"shape {shape}", "inputs must broadcast to one dimension")
    n = sizes.pop() if sizes else 1
    # The columns as they are, or broadcast views (read-only, stride 0): none is copied.
    columns = [a if a.shape == (n,) else np.broadcast_to(a, (n,)) for a in given]
    if out is None:
        tables = (np.empty((6, n)), np.empty((7, n)), np.empty((7, n)), np.empty((3, n)))
    elif not isinstance(out, SCurveBatch) or len(out._tables) != 4:
        raise ParameterError("out", type(out).__name__, "must be a batch plan_scurve_batch returned")
    elif len(out) != n:
        raise ParameterError("out", f"a batch of {len(out)} sections", f"must hold the {n} sections planned")
    else:
        tables = out._tables
        columns = [c.copy() if any(np.may_share_memory(c, t) for t in tables) else c for c in columns]
    kernel = batch_kernel()
    firsts = run_parts(n, lambda start, stop: kernel(*columns, start, stop, *tables))
    bad = [i for i in firsts if i >= 0]
    if bad:
        _raise_for_row(min(bad), *columns)
    if out is not None:
        return out
    sections, durations, lengths, peaks = tables
    return SCurveBatch(
        sections[0],
        sections[1],
        sections[2],
        sections[3],
        sections[4],
        sections[5],
        durations.T,
        lengths.T,
        peaks[0],
        peaks[1],
        peaks[2],
        _tables=tables,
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
