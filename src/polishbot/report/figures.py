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

__all__ = ["distinct_cells", "envelope", "png_bytes", "save_png"]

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


def distinct_cells(x: Any, y: Any, kinds: Any, cells: int = 1000) -> np.ndarray:
    """Return, in order, the indices of the first sample of each kind in each cell of a
    ``cells`` × ``cells`` grid over the points' range, and the last sample (for a scatter plot
    of a long run: every occupied pixel of every kind drawn, rare kinds and transients kept)."""
    xa, ya = np.asarray(x, dtype=np.float64), np.asarray(y, dtype=np.float64)
    codes = np.unique(np.asarray(kinds), return_inverse=True)[1].ravel()

    def cell(v: np.ndarray) -> np.ndarray:
        finite = np.isfinite(v)
        if not finite.any():
            return np.zeros(len(v), dtype=np.int64)
        lo, hi = float(v[finite].min()), float(v[finite].max())
        c = np.floor((np.where(finite, v, lo) - lo) / max(hi - lo, 1e-300) * (cells - 1))
        return c.astype(np.int64)

    key = (codes.astype(np.int64) * cells + cell(xa)) * cells + cell(ya)
    first = np.unique(key, return_index=True)[1]
    return np.union1d(first, [len(xa) - 1]) if len(xa) else first


def png_bytes(fig: Figure) -> bytes:
    """Return ``fig`` rendered as PNG, and close it."""
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=DPI, bbox_inches="tight")
    plt.close(fig)
    return buf.getvalue()


def save_png(fig: Figure, path: str | os.PathLike[str]) -> Path:
    """Write ``fig`` as a PNG to ``path`` atomically, close it, and return the path."""
    return write_bytes_atomic(path, png_bytes(fig))
