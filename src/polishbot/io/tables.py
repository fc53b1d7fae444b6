"""Column tables (time series) as CSV and Parquet, written atomically.

A table is a mapping from column name (the unit in the name, e.g. ``normal_force_N``) to a 1-D
array of numbers, or of strings; all columns have the same length. Both formats are written by
``pyarrow``, imported only here and only when a table is written.
"""

from __future__ import annotations

import csv
import os
from collections.abc import Mapping, Sequence
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import Any

import numpy as np

from polishbot.io.atomic import open_atomic

__all__ = ["arrow_table", "read_table_csv", "write_table_csv", "write_table_parquet"]

Table = Mapping[str, Any]  # (or a pyarrow Table, where the writers take one)


def _columns(table: Table) -> tuple[list[str], list[np.ndarray], int]:
    names = list(table)
    cols = [np.asarray(table[k]) for k in names]
    lengths = {len(c) for c in cols}
    if len(lengths) > 1:
        raise ValueError(f"table columns differ in length: {sorted(lengths)}")
    return names, cols, lengths.pop() if lengths else 0


#: Rows per part of a CSV formatted on its own thread: some 10 MB, which pyarrow's memory pool
#: reuses from part to part (parts of 100 000 rows, each fresh memory, made the kernel fault in
#: a page for every 4 kB written: a second of a full coverage's CSV in system time).
CSV_PART_ROWS = 20_000


def write_table_csv(
    path: str | os.PathLike[str], table: Table, comment: Sequence[str] = (), part_rows: int = CSV_PART_ROWS
) -> Path:
    """Write ``table`` as CSV (a header row of the column names; numbers in their shortest
    exact form), preceded by ``# `` comment lines; return the path. Written by pyarrow's CSV
    writer (a full-coverage run has millions of rows), parts of ``part_rows`` rows formatted
    on as many threads as there are cores and written in order: the bytes of one part."""
    import pyarrow as pa
    import pyarrow.csv as pcsv

    tab = arrow_table(table)
    head = "".join(f"# {line}\n" for line in comment) + ",".join(tab.column_names) + "\n"
    # No quoting: the names and the text columns (controller modes) hold no commas; a value
    # that did would make pyarrow refuse rather than write a broken row.
    options = pcsv.WriteOptions(include_header=False, quoting_style="none")

    def formatted(start: int) -> Any:
        sink = pa.BufferOutputStream()
        pcsv.write_csv(tab.slice(start, part_rows), sink, options)
        return sink.getvalue()  # (a pyarrow Buffer: written without a copy)

    starts = range(0, tab.num_rows, part_rows)
    with open_atomic(path) as fh:
        fh.write(head.encode("utf-8"))
        if len(starts) <= 1:
            fh.write(formatted(0))
        else:
            with ThreadPoolExecutor(min(os.cpu_count() or 1, 4)) as pool:  # pyarrow frees the GIL
                for part in pool.map(formatted, starts):
                    fh.write(part)
    return Path(path)


def arrow_table(table: Table | Any) -> Any:
    """Return ``table`` as a pyarrow Table (as it is if it is one already): what both writers
    take, so that a caller writing both formats converts the table once."""
    import pyarrow as pa

    if isinstance(table, pa.Table):
        return table
    names, cols, _ = _columns(table)
    arrays = [pa.array(c.tolist()) if c.dtype.kind in "OUS" else pa.array(c) for c in cols]
    return pa.Table.from_arrays(arrays, names=names)


def read_table_csv(path: str | os.PathLike[str]) -> dict[str, np.ndarray]:
    """Return the table of a file written by :func:`write_table_csv` (numbers as float64)."""
    lines = [ln for ln in Path(path).read_text(encoding="utf-8").splitlines() if not ln.startswith("#")]
    rows = list(csv.reader(lines))
    names, body = rows[0], rows[1:]
    out: dict[str, np.ndarray] = {}
    for j, name in enumerate(names):
        col = [r[j] for r in body]
        try:
            out[name] = np.array([float(v) for v in col])
        except ValueError:
            out[name] = np.array(col)
    return out


def write_table_parquet(
    path: str | os.PathLike[str], table: Table, metadata: Mapping[str, str] | None = None
) -> Path:
    """Write ``table`` as Parquet (``metadata`` as the file's key-value metadata); return the
    path. Needs ``pyarrow``."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    tab = arrow_table(table)
    if metadata:
        tab = tab.replace_schema_metadata({str(k): str(v) for k, v in metadata.items()})
    # Dictionaries for the text columns (a few modes, repeated) alone: trying them on millions
    # of distinct floats took half the time and made the file larger.
    text = [f.name for f in tab.schema if pa.types.is_string(f.type) or pa.types.is_large_string(f.type)]
    with open_atomic(path) as fh:
        pq.write_table(tab, fh, compression="zstd", use_dictionary=text)
    return Path(path)
