"""Fast argument handling for functions of one state (3,) or a batch (N, 3) (private).

A single state is unpacked to Python floats, so that the generated ``math`` code runs without
numpy overhead; a batch is unpacked to columns for the generated ``numpy`` code.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import numpy.typing as npt

from polishbot.errors import ParameterError

Array = npt.NDArray[np.float64]


def split(name: str, value: Any) -> tuple[bool, Any, Any, Any]:
    """Return (batched, c0, c1, c2): the three coordinates of ``value`` as floats or columns.

    Raises
    ------
    ParameterError
        (a ``ValueError``) naming ``name`` if the shape is not (3,) or (N, 3), or an entry is
        NaN or infinite.
    """
    if type(value) is np.ndarray and value.shape == (3,):
        a, b, c = value.tolist()
        if not (math.isfinite(a) and math.isfinite(b) and math.isfinite(c)):
            raise ParameterError(name, [a, b, c], "must be finite (no NaN or inf)")
        return False, a, b, c
    arr = np.asarray(value, dtype=np.float64)
    if arr.shape == (3,):
        return split(name, arr)
    if arr.ndim != 2 or arr.shape[1] != 3:
        raise ParameterError(name, f"array of shape {arr.shape}", "must have shape (3,) or (N, 3)")
    if not np.isfinite(arr).all():
        bad = int(np.flatnonzero(~np.isfinite(arr).all(axis=1))[0])
        raise ParameterError(name, f"row {bad} = {arr[bad].tolist()}", "must be finite (no NaN or inf)")
    return True, arr[:, 0], arr[:, 1], arr[:, 2]


_F64 = np.dtype(np.float64)


def same_batch(names: tuple[str, ...], flags: tuple[bool, ...], columns: tuple[Any, ...]) -> None:
    """Raise if the arguments mix a single state and a batch, or batches of different lengths."""
    if len(set(flags)) > 1:
        raise ParameterError(
            ", ".join(names), "a mix of (3,) and (N, 3)", "must all be one state or all batches"
        )
    if flags[0]:
        sizes = {len(c) for c in columns}
        if len(sizes) > 1:
            raise ParameterError(", ".join(names), f"batch sizes {sorted(sizes)}", "must be equal")


def vector(batched: bool, a: Any, b: Any, c: Any) -> Array:
    """Return the three results as an array of shape (3,) or (N, 3)."""
    if batched:
        out = np.empty((len(a), 3))
        out[:, 0] = a
        out[:, 1] = b
        out[:, 2] = c
        return out
    return np.array((a, b, c), dtype=np.float64)
