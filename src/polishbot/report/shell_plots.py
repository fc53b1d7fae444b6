"""The thin shell along its meridian: where it is soft, and how its lowest modes move it."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.figure import Figure

from polishbot import units
from polishbot.environment import Surface
from polishbot.shell import ShellSolution

__all__ = ["plot_shell"]


def plot_shell(solution: ShellSolution, meridian: Surface, modes: int = 4, title: str = "") -> Figure:
    """Return a figure of the shell: its meridian coloured by the compliance under the tool, the
    compliance and the dominant mode's frequency along the meridian, and the ``modes`` lowest
    mode shapes (their normal displacement at the tool's angle, each scaled to its largest)."""
    fig, axes = plt.subplots(3, 1, figsize=(8.0, 9.5), constrained_layout=True)
    s_mm = units.m_to_mm(solution.s)
    pts = units.m_to_mm(meridian.point(solution.s))
    ax = axes[0]
    sc = ax.scatter(pts[:, 0], pts[:, 1], c=np.log10(solution.compliance), s=8, cmap="viridis")
    ax.set_aspect("equal")
    ax.set_xlabel("x [mm]")
    ax.set_ylabel("radius [mm]")
    ax.set_title(title or "the meridian, coloured by log₁₀ of the compliance under the tool [m/N]")
    fig.colorbar(sc, ax=ax, label="log₁₀ compliance [m/N]")
    ax = axes[1]
    ax.semilogy(s_mm, solution.compliance, color="tab:blue")
    ax.set_xlabel("arc length along the inner wall s [mm]")
    ax.set_ylabel("static compliance under the tool [m/N]", color="tab:blue")
    twin = ax.twinx()
    twin.plot(s_mm, solution.frequencies[solution.dominant()], ".", ms=2, color="tab:red")
    twin.set_ylabel("dominant mode there [Hz]", color="tab:red")
    ax = axes[2]
    for j in range(min(modes, solution.frequencies.size)):
        shape = solution.shapes[j]
        ax.plot(
            s_mm, shape / np.max(np.abs(shape)),
            label=f"{solution.frequencies[j]:.0f} Hz, {solution.harmonic[j]} waves around",
        )  # fmt: skip
    ax.axhline(0.0, color="k", lw=0.5)
    ax.set_xlabel("arc length along the inner wall s [mm]")
    ax.set_ylabel("normal displacement (scaled)")
    ax.set_title("the lowest modes along the meridian")
    ax.legend(fontsize=8)
    return fig
