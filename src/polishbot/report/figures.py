"""Saving figures: one PNG rendering and one atomic write for every command."""

from __future__ import annotations

import io
import os
from pathlib import Path
from typing import Any

import matplotlib
import numpy as np

matplotlib.use("Agg")
import matplotlib.pyplot as plt
from matplotlib.figure import Figure

from polishbot.io import write_bytes_atomic

__all__ = ["envelope", "png_bytes", "save_png", "thinned"]

DPI = 110
#: Bins of :func:`envelope`: a figure 9 in wide at DPI is about 1000 pixels.
BINS = 2000


def envelope(x: Any, y: Any, bins: int = BINS) -> tuple[np.ndarray, np.ndarray]:
    """Return (x, y) thinned for a line plot: of each of ``bins`` runs of consecutive samples
    the least and the greatest y, in their order, and the last sample (a line through them
    covers the pixels the whole series does, at a figure's width); a series of at most 4·bins
    samples as it is. NaN stays NaN (a bin of NaN only keeps one)."""
    xa, ya = np.asarray(x), np.asarray(y)
    n = len(ya)
    if n <= 4 * bins:
        return xa, ya
    size = -(-n // bins)
    pad = np.full(bins * size - n, ya[-1])
    runs = np.concatenate([ya, pad]).reshape(bins, size)
    base = np.arange(bins) * size
    lo = base + np.argmin(np.where(np.isnan(runs), np.inf, runs), axis=1)
    hi = base + np.argmax(np.where(np.isnan(runs), -np.inf, runs), axis=1)
    keep = np.unique(np.minimum(np.concatenate([[0], lo, hi, [n - 1]]), n - 1))
    return xa[keep], ya[keep]


def thinned(n: int, most: int) -> np.ndarray:
    """Return the indices of every k-th of n samples, k the least that keeps at most ``most``
    (for scatter plots of long runs)."""
    return np.arange(0, n, max(1, -(-n // most)))


def png_bytes(fig: Figure) -> bytes:
    """Return ``fig`` rendered as PNG, and close it."""
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=DPI, bbox_inches="tight")
    plt.close(fig)
    return buf.getvalue()


def save_png(fig: Figure, path: str | os.PathLike[str]) -> Path:
    """Write ``fig`` as a PNG to ``path`` atomically, close it, and return the path."""
    return write_bytes_atomic(path, png_bytes(fig))
