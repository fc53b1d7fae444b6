"""Plots of the controllers' example: tracking curves (Figs. 9-10) and the e–Δe plane (Fig. 8)."""

from __future__ import annotations

from collections.abc import Sequence

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from polishbot.control.example import LoopResult
from polishbot.report.figures import distinct_cells

__all__ = ["MODE_COLOURS", "plot_phase_plane", "plot_tracking"]

#: Runs longer than this are drawn from their distinct points (:func:`distinct_cells`).
THIN = 100_000
MODE_COLOURS = {
    "bang-bang": "tab:red",
    "pid": "tab:blue",
    "pd": "tab:green",
    "p": "tab:orange",
    "hold": "tab:gray",
    "inhibit": "tab:purple",
    "fault-hold": "black",
}


def plot_tracking(
    results: dict[str, LoopResult], title: str, unit: str = "mm", ax: Axes | None = None
) -> Figure:
    """Return a figure of r and y over t for each controller (like Figs. 9 and 10)."""
    if ax is None:
        fig, ax = plt.subplots(figsize=(8, 4))
    else:
        fig = ax.figure  # type: ignore[assignment]
    first = next(iter(results.values()))
    ax.plot(first.t, first.r, "k--", lw=1.2, label="reference r")
    for name, res in results.items():
        ax.plot(res.t, res.y, lw=1.2, label=f"{name}: y (mean |e| = {res.mae:.3f} {unit})")
    ax.set_xlabel("t [s]")
    ax.set_ylabel(f"position [{unit}]")
    ax.set_title(title)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    return fig


def plot_phase_plane(
    result: LoopResult,
    e_thresholds: Sequence[float],
    de_thresholds: Sequence[float],
    title: str,
    unit: str = "mm",
    ax: Axes | None = None,
) -> Figure:
    """Return the e–Δe plane (Fig. 8): threshold lines and the trajectory coloured by mode."""
    if ax is None:
        fig, ax = plt.subplots(figsize=(7, 6))
    else:
        fig = ax.figure  # type: ignore[assignment]
    e = result.e
    de = np.diff(np.concatenate([[0.0], e]))
    modes = np.array(result.mode)
    # A long run is drawn from the first sample of each mode in each of a 1000 × 1000 grid's
    # cells (the same pixels; the counts in the legend are of all the samples).
    keep = distinct_cells(e, de, modes) if len(e) > THIN else np.arange(len(e))
    ax.plot(e[keep], de[keep], color="0.8", lw=0.6, zorder=1)
    for mode, colour in MODE_COLOURS.items():
        sel = modes == mode
        if sel.any():
            drawn = keep[sel[keep]]
            ax.scatter(e[drawn], de[drawn], s=6, color=colour, label=f"{mode} ({int(sel.sum())})", zorder=2)
    for k, v in enumerate(e_thresholds):
        for sgn in (1, -1):
            ax.axvline(sgn * v, color="k", lw=0.6, ls=":" if k else "-")
    for v in de_thresholds:
        for sgn in (1, -1):
            ax.axhline(sgn * v, color="tab:brown", lw=0.6, ls=":")
    ax.axhline(0, color="k", lw=0.8)
    ax.axvline(0, color="k", lw=0.8)
    ax.set_xlabel(f"e [{unit}]")
    ax.set_ylabel(f"Δe per sample [{unit}]")
    ax.set_title(title)
    if ax.get_legend_handles_labels()[0]:  # (a controller of its own may name no mode drawn here)
        ax.legend(fontsize=8, loc="upper right")
    return fig
