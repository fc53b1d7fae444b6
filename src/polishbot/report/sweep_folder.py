"""A sweep's output folder: ``results.parquet`` (a row per run), ``stats.csv`` (a row per cell),
the figures and the resolved ``sweep.toml``; each file written atomically."""

from __future__ import annotations

import csv
import io
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from polishbot import __version__
from polishbot.sweep.spec import SweepSpec
from polishbot.sweep.stats import CellStats, cell_stats

__all__ = ["KEY_METRICS", "stats_table", "write_results"]

#: The metrics drawn as figures across the cells, where the runs have them.
KEY_METRICS = (
    "force_error_rms_N",
    "path_error_rms_mm",
    "cycle_time_s",
    "contact_fraction",
    "removal_uniformity",
    "force_peak_N",
)
STAT_FIELDS = ("n", "mean", "std", "ci95_low", "ci95_high")


def _cell_label(v: Any) -> str:
    return "/".join(str(x) for x in v) if isinstance(v, list | tuple) else str(v)


def stats_table(spec: SweepSpec, rows: Sequence[dict[str, Any]]) -> tuple[list[str], list[list[Any]]]:
    """Return the header and rows of stats.csv: the axes, then per metric n, mean, std and the
    95 % CI of the mean."""
    per_cell = cell_stats(rows, spec.axis_names)
    metrics = list(per_cell[0][1]) if per_cell else []
    header = [*spec.axis_names, *(f"{m}.{f}" for m in metrics for f in STAT_FIELDS)]
    body = []
    for cell, st in per_cell:
        line: list[Any] = [_cell_label(v) for v in cell]
        for m in metrics:
            s: CellStats = st[m]
            line += [s.n, *("" if math.isnan(x) else repr(x) for x in (s.mean, s.std, s.ci_low, s.ci_high))]
        body.append(line)
    return header, body


def write_results(spec: SweepSpec, rows: Sequence[dict[str, Any]], out: Path) -> list[str]:
    """Write results.parquet, stats.csv and the figures into ``out``; return the files written."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    from polishbot.io import write_bytes_atomic, write_text_atomic

    names: dict[str, None] = {}
    for row in rows:
        for k in row:
            names.setdefault(k, None)
    table = pa.Table.from_pylist([{k: row.get(k) for k in names} for row in rows])
    table = table.replace_schema_metadata(
        {"polishbot_version": __version__, "sweep": spec.resolved_toml(), "axes": ",".join(spec.axis_names)}
    )
    sink = pa.BufferOutputStream()
    pq.write_table(table, sink, compression="zstd")
    write_bytes_atomic(out / "results.parquet", sink.getvalue().to_pybytes())
    header, body = stats_table(spec, rows)
    text = io.StringIO()
    writer = csv.writer(text, lineterminator="\n")
    writer.writerow(header)
    writer.writerows(body)
    write_text_atomic(out / "stats.csv", text.getvalue())
    written = ["results.parquet", "stats.csv", "sweep.toml"]
    from polishbot.report.sweep_plots import plot_metric

    per_cell = cell_stats(rows, spec.axis_names)
    for metric in KEY_METRICS:
        if per_cell and metric in per_cell[0][1] and any(st[metric].n for _, st in per_cell):
            png = plot_metric(metric, spec.axis_names, per_cell)
            write_bytes_atomic(out / f"{metric}.png", png)
            written.append(f"{metric}.png")
    return written
