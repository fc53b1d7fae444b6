"""Drawings of the workpiece: the shell of the scenario, or a profile file (CSV or DXF), made
the planner's path and checked as a wall profile (:func:`polishbot.geometry.check_profile`)."""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path as FilePath
from typing import Any

import numpy as np

from polishbot.environment import Surface
from polishbot.geometry import Path, ProfileError, check_profile, path_from_measured, path_from_points
from polishbot.io.profile_csv import ProfileFileError, read_profile_table

__all__ = ["Drawing", "load_drawing", "load_real_wall", "load_workpiece_drawing"]

#: The finest vertex spacing of a real wall read from a file [m].
REAL_WALL_SPACING_MIN = 1e-4


@dataclass(frozen=True)
class Drawing:
    """A drawing read from a file: its path (the planner's sections), name, notes and the file's
    absolute path."""

    path: Path
    name: str
    notes: tuple[str, ...] = ()
    file: FilePath | None = None


def load_drawing(
    path: str | os.PathLike[str],
    layer: str | None = None,
    corner_radius: float = 0.05,
    tolerance: float = 1e-6,
) -> Drawing:
    """Return the drawing in the profile file at ``path``: ``.csv`` (``x_m,y_m`` or ``x_mm,y_mm``;
    split into sections where the curvature jumps; with a sigma column, a measured profile,
    planned as the scan-first job plans it: :func:`polishbot.geometry.path_from_measured`) or
    ``.dxf`` (each entity a section; see :mod:`polishbot.io.dxf_drawing`). Raises
    :class:`ProfileFileError` naming the file."""
    from polishbot.io.dxf_drawing import load_dxf_drawing

    file = FilePath(path)
    suffix = file.suffix.lower()
    if suffix == ".dxf":
        dxf = load_dxf_drawing(file, layer=layer, tolerance=tolerance, corner_radius=corner_radius)
        p = dxf.path
        pts = p.point(np.linspace(0.0, p.length, max(int(p.length / 1e-3), 16)))
        try:
            checked = check_profile(pts)
        except ProfileError as exc:
            raise ProfileFileError(f"{file}: {exc}") from None
        if checked.notes:  # the chain ran from the far pole: planned the other way
            raise ProfileFileError(
                f"{file}: the chain's ends could not be oriented pole to pole"
            )  # pragma: no cover
        return Drawing(p, file.stem, dxf.notes, file.resolve())
    if suffix in (".csv", ".txt", ""):
        pts, sigma = read_profile_table(file)
        try:
            checked = check_profile(pts)
        except ProfileError as exc:
            raise ProfileFileError(f"{file}: {exc}") from None
        notes = tuple(f"{file.name}: {n}" for n in checked.notes)
        try:
            if sigma is not None:  # a measured profile: planned as the scan-first job plans it
                sig = sigma[::-1] if checked.notes else sigma
                return Drawing(path_from_measured(checked.points, sig), file.stem, notes, file.resolve())
            return Drawing(path_from_points(checked.points), file.stem, notes, file.resolve())
        except ValueError as exc:
            raise ProfileFileError(f"{file}: {exc}") from None
    raise ProfileFileError(f"{file}: unknown kind of drawing {suffix!r}: use .csv or .dxf")


def load_workpiece_drawing(workpiece: Any, base: str | os.PathLike[str] = ".") -> Drawing | None:
    """Return the drawing a scenario's ``[workpiece]`` names when it is a file (relative to
    ``base``: the scenario file's folder, or the working folder), read by :func:`load_drawing`
    with the section's layer and corner radius; None for "shell" and "unknown"."""
    if not workpiece.is_file:
        return None
    file = (FilePath(base) / workpiece.drawing).resolve()
    return load_drawing(file, layer=workpiece.dxf_layer, corner_radius=workpiece.corner_radius_m)


def load_real_wall(path: str | os.PathLike[str]) -> tuple[Surface, tuple[str, ...]]:
    """Return the real wall of a simulation from a profile CSV (a spline through its points),
    checked as any profile (:func:`polishbot.geometry.check_profile`), and the notes."""
    file = FilePath(path)
    pts, _ = read_profile_table(file)
    try:
        checked = check_profile(pts)
    except ProfileError as exc:
        raise ProfileFileError(f"{file}: {exc}") from None
    # The wall's vertices as fine as the file's points (a weld bead measured every 0.25 mm keeps
    # its shape), within [REAL_WALL_SPACING_MIN, 1 mm].
    step = float(np.median(np.hypot(*np.diff(checked.points, axis=0).T)))
    try:
        surface = Surface.from_points(
            checked.points, spacing=min(1e-3, max(REAL_WALL_SPACING_MIN, step)), name=file.stem
        )
    except ValueError as exc:
        raise ProfileFileError(f"{file}: {exc}") from None
    return surface, tuple(f"{file.name}: {n}" for n in checked.notes)
