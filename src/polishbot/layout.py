"""Named slots of the flat float arrays that kernels work on: state by name.

Every block declares its parameters, its state and its outputs once, as a :func:`layout` of
:class:`Field` s (a name, a unit, the logical dtype, a sentence, and a length where a field is a
vector). The layout is a named tuple of slot numbers that numba takes as constants, so a kernel
reads ``s[TRACK.slope]`` where it used to read ``s[1]``; the array itself is float64 (a count,
a code or a flag is stored as a float: exact up to 2⁵³). Every other use of the array's slots —
the log's columns, the CSV, Parquet and MCAP fields, the metrics' inputs, a test's expected
values — comes from the same declaration through :func:`spec`, :func:`new` and :func:`unpack`,
never from a literal index.

Example::

    >>> TRACK = layout("Track", Field("value", "m", "the tracked offset"),
    ...                Field("held", "m", "estimates held back", length=3))
    >>> TRACK.value, TRACK.held, spec(TRACK).size
    (0, 1, 4)
    >>> s = new(TRACK, value=0.25)
    >>> unpack(TRACK, s)["value"]
    0.25
"""

from __future__ import annotations

import keyword
import re
from collections import namedtuple
from collections.abc import Iterator
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

__all__ = ["DTYPES", "Field", "Spec", "layout", "new", "spec", "table", "unpack"]

#: The logical dtypes a field may declare, by name, and numpy's.
DTYPES = {"f8": np.float64, "i8": np.int64, "i1": np.int8, "bool": np.bool_}
#: A field's unit: a compact symbol or product of symbols (``m``, ``N·m/rad``, ``u/(e·s)``), a
#: vector's units separated by commas, ``""`` for a count, a flag or a ratio; never a sentence.
_UNIT = re.compile(r"\S{0,24}")


@dataclass(frozen=True)
class Field:
    """One named slot (or run of ``length`` slots) of a layout."""

    name: str
    unit: str
    doc: str
    dtype: str = "f8"
    length: int = 1
    #: The field's columns in the run folder's files, one per element: (name, unit at the
    #: edge) (none: not written there).
    columns: tuple[tuple[str, str], ...] = ()

    def __post_init__(self) -> None:
        if not self.name.isidentifier() or keyword.iskeyword(self.name) or self.name.startswith("_"):
            raise ValueError(
                f"a field's name must be a Python identifier not starting with '_': {self.name!r}"
            )
        if self.dtype not in DTYPES:
            raise ValueError(
                f"field {self.name!r}: dtype must be one of {', '.join(DTYPES)}, not {self.dtype!r}"
            )
        if not (isinstance(self.length, int) and self.length >= 1):
            raise ValueError(f"field {self.name!r}: length must be an integer >= 1, not {self.length!r}")
        if self.columns and len(self.columns) != self.length:
            raise ValueError(f"field {self.name!r}: {len(self.columns)} columns for {self.length} elements")
        if not all(_UNIT.fullmatch(part.strip()) for part in self.unit.split(",")):
            raise ValueError(
                f"field {self.name!r}: unit {self.unit!r} is not a unit (a symbol or a product of them, "
                "without spaces; a vector's separated by commas)"
            )

    @property
    def units(self) -> tuple[str, ...]:
        """Return the SI unit of each element (the unit, or a comma-separated list of them)."""
        parts = tuple(u.strip() for u in self.unit.split(","))
        return parts if len(parts) == self.length else (self.unit,) * self.length


@dataclass(frozen=True)
class Spec:
    """A layout's fields, where each starts, and its size in slots."""

    title: str
    fields: tuple[Field, ...]
    starts: tuple[int, ...]
    size: int

    def __iter__(self) -> Iterator[Field]:
        return iter(self.fields)

    def field(self, name: str) -> Field:
        """Return the field ``name`` (KeyError naming the layout if it has none)."""
        for f in self.fields:
            if f.name == name:
                return f
        raise KeyError(f"{self.title} has no field {name!r}")

    def start(self, name: str) -> int:
        """Return the first slot of field ``name``."""
        return self.starts[self.fields.index(self.field(name))]

    @property
    def names(self) -> tuple[str, ...]:
        """Return the fields' names, in order."""
        return tuple(f.name for f in self.fields)


def layout(title: str, *fields: Field) -> Any:
    """Return the named tuple of the fields' first slots (numba reads it as constants); its
    :class:`Spec` is ``spec(result)``."""
    names = [f.name for f in fields]
    if len(set(names)) != len(names):
        dup = sorted({n for n in names if names.count(n) > 1})
        raise ValueError(f"{title}: fields named twice: {', '.join(dup)}")
    starts, at = [], 0
    for f in fields:
        starts.append(at)
        at += f.length
    typename = "".join(w[:1].upper() + w[1:] for w in re.split(r"[^0-9A-Za-z]+", title) if w) or "Layout"
    if not typename.isidentifier():
        typename = "L" + typename
    cls = namedtuple(typename, names)  # type: ignore[misc]
    cls._spec = Spec(title, tuple(fields), tuple(starts), at)  # type: ignore[attr-defined]
    return cls(*starts)


def spec(lay: Any) -> Spec:
    """Return the :class:`Spec` of a layout made by :func:`layout`."""
    return type(lay)._spec  # type: ignore[no-any-return]


def new(lay: Any, **values: Any) -> npt.NDArray[np.float64]:
    """Return a zeroed array of the layout with the given fields set (a vector field takes a
    sequence of its length)."""
    sp = spec(lay)
    arr = np.zeros(sp.size)
    for name, value in values.items():
        f = sp.field(name)
        i = sp.start(name)
        arr[i : i + f.length] = value
    return arr


def unpack(lay: Any, arr: npt.NDArray[np.float64]) -> dict[str, Any]:
    """Return the fields of one array of the layout by name, each as its logical dtype (a
    Python float, int or bool; an array for a vector field)."""
    sp = spec(lay)
    values = np.asarray(arr).tolist()
    out: dict[str, Any] = {}
    for f, i in zip(sp.fields, sp.starts, strict=True):
        if f.length == 1:
            v = values[i]
            out[f.name] = v if f.dtype == "f8" else (v != 0.0 if f.dtype == "bool" else int(v))
        else:
            out[f.name] = np.asarray(arr[i : i + f.length]).astype(DTYPES[f.dtype])
    return out


def table(lay: Any, rows: npt.NDArray[np.float64]) -> dict[str, npt.NDArray[Any]]:
    """Return the columns of a table whose rows are the layout's (n, size), by field name, each
    as its logical dtype ((n,) or (n, length))."""
    sp = spec(lay)
    out: dict[str, npt.NDArray[Any]] = {}
    for f, i in zip(sp.fields, sp.starts, strict=True):
        dt = DTYPES[f.dtype]
        col = rows[:, i] if f.length == 1 else rows[:, i : i + f.length]
        out[f.name] = col.astype(dt) if dt is not np.float64 else col.copy()
    return out
