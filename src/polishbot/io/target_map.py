"""Target removal maps from CSV files, as metrology delivers them (SI inside: m, rad, m of depth).

Two headers:

* ``s_mm,phi_deg,depth_um``: s the arc length along the meridian from the near pole [mm], φ the
  shell's angle about x [deg] in [0, 360) (periodic: 360 is 0), the depth to remove there [µm];
  rows in any order. A complete grid of any spacing, a few meridian traces (each a fixed φ) or
  scattered points.
* ``x_mm,y_mm,z_mm,depth_um``: a point cloud in the drawing's frame (x along the axis, as the
  drawing's x_mm; φ = atan2(z, y)), mapped onto the drawing's surface of revolution by the
  nearest point of its meridian. Points farther from it than ``[coverage]
  target_offset_max_mm`` are left out and reported; a cloud with none near is refused.

How each shape is made into the planner's grid, and what "covered" means, is
:mod:`polishbot.sim.coverage.metrology`'s; ``[coverage] target_interpolation`` chooses
(``auto``: a complete grid bilinear unless it has at most :data:`MAX_TRACES` angles, traces when
every angle holds one, otherwise the RBF).

Errors name the file, the line where there is one, and the problem (a
:class:`TargetFileError`, which the CLI prints as one line with exit code 2).
"""

from __future__ import annotations

import math
import os
from dataclasses import replace
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from polishbot import units
from polishbot.errors import PolishbotError
from polishbot.io.profile_csv import read_csv_lines
from polishbot.sim.coverage import TargetMap

if TYPE_CHECKING:
    from polishbot.geometry.curves import Path as WallPath
    from polishbot.sim.job.scenario import Scenario

__all__ = ["TargetFileError", "load_scenario_target", "load_target_map", "write_target_map"]

HEADER = ("s_mm", "phi_deg", "depth_um")
CLOUD_HEADER = ("x_mm", "y_mm", "z_mm", "depth_um")
#: The deepest removal a map may ask for [µm] (as ``[coverage] target_depth_um``).
MAX_DEPTH_UM = 1.0e4
#: The most points a map may hold (a point every 2 mm² of a 20 m² surface).
MAX_POINTS = 10_000_000
#: Auto: traces are at most this many angles (every 30° or coarser), each with at least MIN_TRACE
#: points; a complete grid with so few angles is read as traces too (a spline around).
MAX_TRACES = 12
MIN_TRACE = 3
METHODS = ("auto", "bilinear", "traces", "rbf")


class TargetFileError(PolishbotError, ValueError):
    """A target map that cannot be used; the message names the file and the problem."""


def load_scenario_target(
    scenario: Scenario, path: str | os.PathLike[str], drawing: WallPath | None = None
) -> TargetMap:
    """Return the map at ``path`` for ``scenario``'s job: onto its drawing (``drawing``, the file's
    path read by the caller, or the scenario's shell; none for an unknown drawing) with its
    ``[coverage]`` interpolation, smoothing and offset."""
    wall = None
    if scenario.workpiece.drawing != "unknown":
        from polishbot.sim.job import drawing_path

        wall = drawing_path(scenario, drawing)
    cov = scenario.coverage
    return load_target_map(
        path,
        wall,
        interpolation=cov.target_interpolation,
        smoothing=cov.target_smoothing,
        offset_max=units.mm_to_m(cov.target_offset_max_mm),
    )


def load_target_map(
    path: str | os.PathLike[str],
    wall: WallPath | None = None,
    *,
    interpolation: str = "auto",
    smoothing: float = 0.0,
    offset_max: float = 0.005,
) -> TargetMap:
    """Return the target map in the CSV at ``path``, checked (finite numbers, depths ≥ 0 and not
    all zero, φ in [0, 360), s in [0, the meridian's length], no node twice) and made into a grid
    (see the module). ``wall`` is the drawing's meridian; without it (an unknown drawing) only a
    complete grid can be read. ``offset_max`` [m]: a cloud's farthest point kept."""
    p = Path(path)
    if interpolation not in METHODS:
        raise TargetFileError(f"{p}: interpolation {interpolation!r}: one of {', '.join(METHODS)}")
    rows = read_csv_lines(p, TargetFileError)
    head_line, head = rows[0]
    key = tuple(h.strip().lower() for h in head)
    if key not in (HEADER, CLOUD_HEADER):
        raise TargetFileError(
            f"{p}: line {head_line}: columns {','.join(head)!r}; expected {','.join(HEADER)} "
            f"(on the meridian) or {','.join(CLOUD_HEADER)} (a point cloud)"
        )
    values = _numbers(p, rows[1:], len(key))
    lines = [line for line, _ in rows[1:]]
    if key == CLOUD_HEADER:
        if wall is None:
            raise TargetFileError(
                f"{p}: a point cloud is mapped onto the drawing, and the drawing is unknown"
            )
        if interpolation in ("bilinear", "traces"):
            raise TargetFileError(
                f"{p}: target_interpolation = {interpolation!r} is for maps on (s, φ); "
                "a cloud is scattered (rbf)"
            )
        s_mm, phi_deg, depth_um, lines, off = _onto_wall(p, values, lines, wall, offset_max)
    else:
        s_mm, phi_deg, depth_um = values[:, 0], values[:, 1], values[:, 2]
        off = None
    _check(p, lines, s_mm, phi_deg, depth_um, None if wall is None else wall.length)
    target = _made(p, lines, s_mm, phi_deg, depth_um, wall, interpolation, smoothing, key == CLOUD_HEADER)
    return target if off is None else replace(target, off_surface=off)


def _numbers(p: Path, rows: list[tuple[int, list[str]]], width: int) -> np.ndarray:
    """Return the rows as numbers (n, width), each finite, or raise naming the line."""
    if not rows:
        raise TargetFileError(f"{p}: the file holds no points")
    if len(rows) > MAX_POINTS:
        raise TargetFileError(f"{p}: {len(rows)} points, at most {MAX_POINTS}")
    if all(len(row) == width for _, row in rows):
        try:  # the fast path; a bad cell is found, with its line, below
            out = np.array([row for _, row in rows], dtype=np.float64)
            if np.all(np.isfinite(out)):
                return out
        except ValueError:
            pass
    out = np.empty((len(rows), width))
    for k, (line, row) in enumerate(rows):
        if len(row) != width:
            raise TargetFileError(f"{p}: line {line}: expected {width} values, found {len(row)}")
        try:
            out[k] = [float(v) for v in row]
        except ValueError:
            raise TargetFileError(f"{p}: line {line}: not a number: {','.join(row)!r}") from None
        if not np.all(np.isfinite(out[k])):
            raise TargetFileError(f"{p}: line {line}: NaN or infinite value")
    return out


def _check(
    p: Path, lines: list[int], s_mm: np.ndarray, phi_deg: np.ndarray, depth_um: np.ndarray,
    length: float | None,
) -> None:  # fmt: skip
    """Refuse, naming the first line, a depth outside [0, MAX_DEPTH_UM], φ outside [0, 360), s
    below 0 or beyond the meridian, and a map with nothing to remove."""
    depth_rule = f"must lie in [0, {MAX_DEPTH_UM:g}]"
    tests = (
        (~((depth_um >= 0.0) & (depth_um <= MAX_DEPTH_UM)), "depth_um", depth_um, depth_rule),
        (~((phi_deg >= 0.0) & (phi_deg < 360.0)), "phi_deg", phi_deg, "must lie in [0, 360)"),
        (s_mm < 0.0, "s_mm", s_mm, "must be >= 0 (from the near pole)"),
    )
    for bad, name, col, rule in tests:
        if bad.any():
            k = int(np.flatnonzero(bad)[0])
            raise TargetFileError(f"{p}: line {lines[k]}: {name} = {col[k]:g} {rule}")
    if length is not None:
        beyond = units.mm_to_m(s_mm) > length * (1 + 1e-9) + 1e-9
        if beyond.any():
            k = int(np.flatnonzero(beyond)[0])
            raise TargetFileError(
                f"{p}: line {lines[k]}: s_mm = {s_mm[k]:g} lies beyond the meridian "
                f"({units.m_to_mm(length):.1f} mm long)"
            )
    if not np.any(depth_um > 0.0):
        raise TargetFileError(f"{p}: every depth is 0: there is nothing to remove")


def _onto_wall(
    p: Path, xyzd: np.ndarray, lines: list[int], wall: WallPath, offset_max: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray, list[int], dict[str, Any] | None]:
    """Return a cloud's points on the meridian (s [mm], φ [deg], depth [µm]) and their lines,
    those beyond ``offset_max`` [m] left out and reported (count, the farthest's line and
    distance); raise where none lies near the surface (with the hint that metres under an mm
    header give a cloud a thousand times too small)."""
    from polishbot.sim.coverage.metrology import onto_meridian

    bad = ~((xyzd[:, 3] >= 0.0) & (xyzd[:, 3] <= MAX_DEPTH_UM))
    if bad.any():
        k = int(np.flatnonzero(bad)[0])
        raise TargetFileError(
            f"{p}: line {lines[k]}: depth_um = {xyzd[k, 3]:g} must lie in [0, {MAX_DEPTH_UM:g}]"
        )
    pts = units.mm_to_m(xyzd[:, :3])
    s, phi, dist = onto_meridian(pts, wall)
    near = dist <= offset_max
    if not near.any():
        k = int(np.argmin(dist))
        extent = float(np.max(np.abs(pts)))
        size = float(np.max(np.abs(wall.point(np.linspace(0.0, wall.length, 64)))))
        hint = ""
        if extent < 0.02 * size:
            hint = (
                f"; the cloud spans {units.m_to_mm(extent):.4g} mm, the drawing "
                f"{units.m_to_mm(size):.4g} mm: metres under an x_mm header would give that"
            )
        raise TargetFileError(
            f"{p}: every point lies off the drawing's surface by more than target_offset_max_mm = "
            f"{units.m_to_mm(offset_max):g}: the nearest, line {lines[k]}, by "
            f"{units.m_to_mm(float(dist[k])):.4g} mm{hint}"
        )
    off = None
    if not near.all():
        k = int(np.argmax(dist))
        off = {
            "points_off_surface": int((~near).sum()),
            "points": len(dist),
            "farthest_line": lines[k],
            "farthest_mm": float(units.m_to_mm(float(dist[k]))),
            "offset_max_mm": float(units.m_to_mm(offset_max)),
        }
    kept = [line for line, ok in zip(lines, near.tolist(), strict=True) if ok]
    return (
        units.m_to_mm(s[near]), units.rad_to_deg(phi[near]), xyzd[near, 3], kept, off
    )  # fmt: skip


def _made(
    p: Path, lines: list[int], s_mm: np.ndarray, phi_deg: np.ndarray, depth_um: np.ndarray,
    wall: WallPath | None, interpolation: str, smoothing: float, cloud: bool,
) -> TargetMap:  # fmt: skip
    """Return the checked points made into the planner's grid by the chosen method."""
    from polishbot.sim.coverage import metrology

    # A node twice on (s, φ): the same measurement given twice, or two that disagree.
    order = np.lexsort((phi_deg, s_mm))
    same = (np.diff(s_mm[order]) == 0.0) & (np.diff(phi_deg[order]) == 0.0)
    if same.any() and not cloud:
        k = int(order[np.flatnonzero(same)[0] + 1])
        raise TargetFileError(
            f"{p}: line {lines[k]}: the node s_mm = {s_mm[k]:g}, phi_deg = {phi_deg[k]:g} appears twice"
        )
    s_nodes, phi_nodes = np.unique(s_mm), np.unique(phi_deg)
    complete = len(s_nodes) * len(phi_nodes) == len(s_mm) and not same.any()
    if len(s_nodes) == 1:
        raise TargetFileError(
            f"{p}: every point lies at s_mm = {s_nodes[0]:g}: one ring does not cover the surface"
        )
    source = str(p)
    method = interpolation
    if method == "auto":
        counts = np.unique(phi_deg, return_counts=True)[1]
        if complete and not cloud and (len(phi_nodes) > MAX_TRACES or wall is None):
            method = "bilinear"
        elif not cloud and len(phi_nodes) <= MAX_TRACES and counts.min() >= MIN_TRACE:
            method = "traces"
        else:
            method = "rbf"
    if method == "bilinear":
        if not complete:
            missing = len(s_nodes) * len(phi_nodes) - len(s_mm)
            raise TargetFileError(
                f"{p}: the grid is incomplete: {missing} of its {len(s_nodes) * len(phi_nodes)} nodes are "
                "missing (target_interpolation = 'auto' or 'rbf' reads scattered points)"
            )
        depth = np.empty((len(s_nodes), len(phi_nodes)))
        depth[np.searchsorted(s_nodes, s_mm), np.searchsorted(phi_nodes, phi_deg)] = depth_um
        return metrology.grid_target(
            units.mm_to_m(s_nodes), units.deg_to_rad(phi_nodes), units.um_to_m(depth), source
        )
    if wall is None:
        raise TargetFileError(
            f"{p}: a map that is not a complete grid is resampled onto the drawing, "
            "and the drawing is unknown"
        )
    if method == "traces":
        traces = []
        for phi in phi_nodes:
            on = phi_deg == phi
            if on.sum() < 2:
                k = int(np.flatnonzero(on)[0])
                raise TargetFileError(
                    f"{p}: line {lines[k]}: the trace at phi_deg = {phi:g} has one point; a trace needs two"
                )
            idx = np.flatnonzero(on)[np.argsort(s_mm[on])]
            traces.append((idx, units.mm_to_m(s_mm[idx]), units.um_to_m(depth_um[idx])))
        return metrology.traces_target(
            units.deg_to_rad(phi_nodes), [t[1] for t in traces], [t[2] for t in traces], wall.length, source
        )
    if len(s_mm) < 4:
        raise TargetFileError(
            f"{p}: {len(s_mm)} points{' on the surface' if cloud else ''}: scattered points need "
            "at least 4 (not on one line or one ring)"
        )
    rho_s = np.linspace(0.0, wall.length, max(2, math.ceil(wall.length / 1e-3) + 1))
    rho_v = np.abs(wall.point(rho_s)[:, 1])
    try:
        return metrology.scattered_target(
            units.mm_to_m(s_mm), units.deg_to_rad(phi_deg), units.um_to_m(depth_um),
            lambda s: np.interp(s, rho_s, rho_v), wall.length, smoothing, source,
        )  # fmt: skip
    except ValueError as exc:
        raise TargetFileError(f"{p}: {exc}") from None


def write_target_map(target: TargetMap, path: str | os.PathLike[str]) -> Path:
    """Write ``target`` as ``s_mm,phi_deg,depth_um`` (atomically)."""
    from polishbot.io.atomic import write_text_atomic

    s_mm = units.m_to_mm(target.s)
    phi_deg = units.rad_to_deg(target.phi)
    d_um = units.m_to_um(target.depth)
    lines = [",".join(HEADER)]
    for a, s in enumerate(s_mm):
        for b, phi in enumerate(phi_deg):
            lines.append(f"{s:.9g},{phi:.9g},{d_um[a, b]:.9g}")
    return write_text_atomic(path, "\n".join(lines) + "\n")
