"""Wall profiles from CSV files: two columns named with their units, ``x_m,y_m`` or ``x_mm,y_mm``,
and optionally a third, ``sigma_m`` or ``sigma_mm``, the 1-σ uncertainty of each point along
the wall's normal (a measured profile, ``measured_profile.csv``, carries it). A spreadsheet's
UTF-8 byte-order mark is accepted.

Errors name the file, the line and the problem (a :class:`ProfileFileError`, which the CLI
prints as one line with exit code 2).
"""

from __future__ import annotations

import csv
import math
import os
from pathlib import Path

import numpy as np

from polishbot import units
from polishbot.environment import Surface
from polishbot.environment.surface import folds_back
from polishbot.errors import PolishbotError
from polishbot.geometry.profile import ProfileError, check_scale, self_intersection

__all__ = [
    "ProfileFileError",
    "load_profile_csv",
    "read_profile_points",
    "read_profile_table",
    "write_profile_csv",
]

HEADERS = {("x_m", "y_m"): 1.0, ("x_mm", "y_mm"): None}
SIGMA = {"sigma_m": 1.0, "sigma_mm": 1e-3}


#: The most points a profile file may hold.
MAX_POINTS = 200_000


class ProfileFileError(PolishbotError, ValueError):
    """A profile file that cannot be used; the message names the file, the line and the problem."""


def read_csv_lines(path: Path, error: type[PolishbotError]) -> list[tuple[int, list[str]]]:
    """Return the non-blank rows of the CSV at ``path`` with their line numbers (a spreadsheet's
    byte-order mark accepted); a file that is missing, unreadable or empty raises ``error``
    naming it."""
    try:
        text = path.read_text(encoding="utf-8-sig")
    except FileNotFoundError:
        raise error(f"{path}: no such file") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise error(f"{path}: cannot be read ({exc})") from None
    rows = csv.reader(text.splitlines())
    lines = [(i + 1, r) for i, r in enumerate(rows) if r and any(c.strip() for c in r)]
    if not lines:
        raise error(f"{path}: line 1: the file is empty")
    return lines


def read_profile_points(path: str | os.PathLike[str]) -> np.ndarray:
    """Return the points (n, 2) [m] of the profile CSV at ``path``, checked."""
    return read_profile_table(path)[0]


def read_profile_table(path: str | os.PathLike[str]) -> tuple[np.ndarray, np.ndarray | None]:
    """Return the points (n, 2) [m] of the profile CSV at ``path`` and their σ (n,) [m] if the
    file has a sigma column (else None), checked."""
    p = Path(path)
    lines = read_csv_lines(p, ProfileFileError)
    head_line, head = lines[0]
    key = tuple(h.strip().lower() for h in head)
    sigma_scale = SIGMA.get(key[2]) if len(key) == 3 else None
    if key[:2] not in HEADERS or len(key) not in (2, 3) or (len(key) == 3 and sigma_scale is None):
        raise ProfileFileError(
            f"{p}: line {head_line}: unknown columns {','.join(head)!r}; expected x_m,y_m or x_mm,y_mm"
            " (and optionally sigma_m or sigma_mm)"
        )
    in_mm = key[:2] == ("x_mm", "y_mm")
    width = len(key)
    pts = []
    sig = []
    for line, row in lines[1:]:
        if len(row) != width:
            raise ProfileFileError(f"{p}: line {line}: expected {width} values, found {len(row)}")
        try:
            vals = [float(v) for v in row]
        except ValueError:
            raise ProfileFileError(f"{p}: line {line}: not a number: {','.join(row)!r}") from None
        if not all(math.isfinite(v) for v in vals):
            raise ProfileFileError(f"{p}: line {line}: NaN or infinite value")
        if width == 3 and vals[2] < 0:
            raise ProfileFileError(f"{p}: line {line}: {key[2]} = {vals[2]!r} must be >= 0")
        pts.append((vals[0], vals[1]))
        if width == 3:
            sig.append(vals[2] * sigma_scale)  # type: ignore[operator]
    if not pts:
        raise ProfileFileError(f"{p}: the file holds no points (empty profile)")
    if len(pts) > MAX_POINTS:
        raise ProfileFileError(f"{p}: {len(pts)} points, at most {MAX_POINTS} (a point every 0.1 mm of 20 m)")
    if len(pts) < 4:
        raise ProfileFileError(f"{p}: line {lines[-1][0]}: {len(pts)} points, at least 4 are needed")
    arr = np.array(pts)
    if in_mm:
        arr = units.mm_to_m(arr)
    try:
        check_scale(
            arr, "" if in_mm else "millimetres under an x_m,y_m header would give that; use x_mm,y_mm"
        )
    except ProfileError as exc:
        raise ProfileFileError(f"{p}: {exc}") from None
    fold = folds_back(arr)
    if fold is not None:
        raise ProfileFileError(
            f"{p}: line {lines[1 + fold][0]}: the profile folds back on itself (or repeats a point)"
        )
    hit = self_intersection(arr)
    if hit is not None:
        raise ProfileFileError(
            f"{p}: line {lines[1 + hit[1]][0]}: the profile crosses itself (its segment from line"
            f" {lines[1 + hit[0]][0]} crosses the one from line {lines[1 + hit[1]][0]})"
        )
    return arr, (np.array(sig) if width == 3 else None)


def load_profile_csv(path: str | os.PathLike[str], smoothing: float = 0.0) -> Surface:
    """Return the wall through the CSV's points, smoothed by a spline (``smoothing`` [m] RMS)."""
    pts = read_profile_points(path)
    return Surface.from_points(pts, smoothing=smoothing, name=Path(path).stem)


def write_profile_csv(
    surface: Surface, path: str | os.PathLike[str], step: float = 0.005, sigma: np.ndarray | None = None
) -> Path:
    """Write ``surface`` sampled every ``step`` [m] as ``x_mm,y_mm`` (atomically); with ``sigma``
    (σ [m] at each of the surface's vertices) a ``sigma_mm`` column too."""
    from polishbot.io.atomic import write_text_atomic

    s = np.arange(0.0, surface.length, step)
    if surface.length - s[-1] < 1e-6 * step:
        s = s[:-1]
    s = np.append(s, surface.length)  # end exactly at the wall's end
    pts = units.m_to_mm(surface.point(s))
    if sigma is None:
        body = "\n".join(f"{x:.4f},{y:.4f}" for x, y in pts)
        return write_text_atomic(path, "x_mm,y_mm\n" + body + "\n")
    sig = units.m_to_mm(np.interp(s, surface.s, sigma))
    body = "\n".join(f"{x:.4f},{y:.4f},{e:.4f}" for (x, y), e in zip(pts, sig, strict=True))
    return write_text_atomic(path, "x_mm,y_mm,sigma_mm\n" + body + "\n")
