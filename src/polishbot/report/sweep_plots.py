"""A sweep's figures: one metric's mean and 95 % CI per cell."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt

from polishbot.report.figures import png_bytes

__all__ = ["plot_metric"]


def plot_metric(
    metric: str, axes: Sequence[str], per_cell: Sequence[tuple[tuple[Any, ...], dict[str, Any]]]
) -> bytes:
    """Return a PNG of ``metric``'s mean ± 95 % CI in each cell (error bars; n in the labels)."""
    labels, means, lo, hi = [], [], [], []
    for cell, st in per_cell:
        s = st[metric]
        name = ", ".join(f"{a.split('.')[-1]}={v}" for a, v in zip(axes, cell, strict=True)) or "all"
        labels.append(f"{name}\n(n={s.n})")
        means.append(s.mean)
        lo.append(s.mean - s.ci_low)
        hi.append(s.ci_high - s.mean)
    fig, ax = plt.subplots(figsize=(max(5.0, 1.3 * len(labels) + 2), 3.6))
    ax.errorbar(range(len(labels)), means, yerr=[lo, hi], fmt="o", capsize=4)
    ax.set_xticks(range(len(labels)), labels, fontsize=8)
    ax.set_ylabel(metric)
    ax.set_title(f"{metric}: mean and 95 % CI of the mean per cell", fontsize=10)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    return png_bytes(fig)
