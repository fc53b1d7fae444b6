"""Sweeps, Monte Carlo and statistics at scale: a sweep file's runs (the axes' product × the
seeds) on Dask distributed, every result kept as it finishes, and statistics per cell.

This layer sits above the numeric core (it runs :func:`polishbot.sim.job.run_job`) and imports
dask only when a sweep runs.
"""

from polishbot.sweep.spec import Run, SweepSpec, load_sweep, sweep_from_mapping
from polishbot.sweep.stats import CellStats, Paired, cell_stats, paired, summarize

__all__ = [
    "CellStats",
    "Paired",
    "Run",
    "SweepSpec",
    "cell_stats",
    "load_sweep",
    "paired",
    "summarize",
    "sweep_from_mapping",
]
