"""Saving figures: one PNG rendering and one atomic write for every command."""

from __future__ import annotations

import io
import os
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
from matplotlib.figure import Figure

from polishbot.io import write_bytes_atomic

__all__ = ["png_bytes", "save_png"]

DPI = 110


def png_bytes(fig: Figure) -> bytes:
    """Return ``fig`` rendered as PNG, and close it."""
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=DPI, bbox_inches="tight")
    plt.close(fig)
    return buf.getvalue()


def save_png(fig: Figure, path: str | os.PathLike[str]) -> Path:
    """Write ``fig`` as a PNG to ``path`` atomically, close it, and return the path."""
    return write_bytes_atomic(path, png_bytes(fig))
