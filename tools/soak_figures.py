#!/usr/bin/env python3
"""The soak's figure and summary, from its sweep's results.

    polishbot sweep examples/sweeps/soak.toml --out docs/data/soak
    python tools/soak_figures.py [docs/data/soak]

Prints how the runs ended (completed, stopped by the supervisor and why, failed), whether any
number in any row is NaN or infinite, and the spread of the key metrics; writes
docs/figures/soak.png (histograms over the seeds).
"""

from __future__ import annotations

import math
import sys
from collections import Counter
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
import pyarrow.parquet as pq

ROOT = Path(__file__).resolve().parents[1]


def main(argv: list[str]) -> int:
    folder = Path(argv[0]) if argv else ROOT / "docs" / "data" / "soak"
    rows = pq.read_table(folder / "results.parquet").to_pylist()
    ends = Counter(
        r["status"] if r["status"] != "aborted" else f"stopped ({r.get('abort_reason.what')})" for r in rows
    )
    bad = [
        (r["seed"], k) for r in rows for k, v in r.items() if isinstance(v, float) and not math.isfinite(v)
    ]
    failed = [r for r in rows if r["error"]]
    print(f"{len(rows)} runs: " + ", ".join(f"{n} {k}" for k, n in sorted(ends.items())))
    print(f"failed runs: {len(failed)}; non-finite numbers in the rows: {len(bad)}")
    keys = ("force_error_rms_N", "force_peak_N", "path_error_rms_mm", "faults.dropout", "faults.outlier")
    for k in keys:
        x = np.array([r[k] for r in rows if r.get(k) is not None], dtype=float)
        print(
            f"  {k}: median {np.median(x):.4g}, 5–95 % [{np.percentile(x, 5):.4g}, {np.percentile(x, 95):.4g}]"
        )
    fig, axes = plt.subplots(1, 3, figsize=(12, 3.4))
    stopped = np.array([r["status"] != "completed" for r in rows])
    for ax, (k, label) in zip(
        axes,
        (("force_error_rms_N", "force error RMS [N]"), ("force_peak_N", "force peak [N]"),
         ("path_error_rms_mm", "path error RMS [mm]")),
        strict=True,
    ):  # fmt: skip
        x = np.array([r[k] for r in rows], dtype=float)
        bins = np.linspace(x.min(), x.max(), 30) if x.max() > x.min() else 10
        ax.hist([x[~stopped], x[stopped]], bins=bins, stacked=True, label=["completed", "stopped"])
        ax.set_xlabel(label)
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("runs")
    axes[0].legend(fontsize=8)
    fig.suptitle(
        f"The soak: {len(rows)} seeds, 40 % dropouts, 20 % spikes, blackouts, a 0.5 mm step", fontsize=10
    )
    fig.tight_layout()
    out = ROOT / "docs" / "figures" / "soak.png"
    fig.savefig(out, dpi=110)
    print(f"wrote {out}")
    return 0 if not bad and not failed else 1


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
