"""Target removal maps from CSV files: ``s_mm,phi_deg,depth_um``, one row per node of a regular
grid, s the arc length along the meridian from the near pole [mm], φ the shell's angle about x
[deg] in [0, 360) (periodic: 360 is 0), the depth to remove there [µm]. The rows may come in any
order; every (s, φ) of the grid must be there once. A measured form error to correct is the
typical case.

Errors name the file, the line where there is one, and the problem (a
:class:`TargetFileError`, which the CLI prints as one line with exit code 2).
"""

from __future__ import annotations

import math
import os
from pathlib import Path

import numpy as np

from polishbot import units
from polishbot.errors import PolishbotError
from polishbot.io.profile_csv import read_csv_lines
from polishbot.sim.coverage import TargetMap

__all__ = ["TargetFileError", "load_target_map", "write_target_map"]

HEADER = ("s_mm", "phi_deg", "depth_um")
#: The deepest removal a map may ask for [µm] (as ``[coverage] target_depth_um``).
MAX_DEPTH_UM = 1.0e4
#: Tolerance on the spacing of a regular grid's nodes, relative to the spacing (values rounded in print).
SPACING_TOL = 1e-3


class TargetFileError(PolishbotError, ValueError):
    """A target map that cannot be used; the message names the file and the problem."""


def _axis(values: np.ndarray, p: Path, name: str) -> np.ndarray:
    """Return the sorted distinct nodes of one axis, checked for a regular spacing."""
    nodes = np.unique(values)
    if len(nodes) >= 3:
        steps = np.diff(nodes)
        if np.max(np.abs(steps - steps[0])) > SPACING_TOL * max(float(steps[0]), 1e-12) + 1e-9:
            k = int(np.argmax(np.abs(steps - steps[0])))
            raise TargetFileError(
                f"{p}: {name}: the grid is irregular: nodes {nodes[k]:g} and {nodes[k + 1]:g} are "
                f"{steps[k]:g} apart, the first two {steps[0]:g}"
            )
    return nodes


def load_target_map(path: str | os.PathLike[str], meridian_length: float | None = None) -> TargetMap:
    """Return the target map in the CSV at ``path`` (SI inside: m, rad, m of depth), checked:
    finite numbers, depths ≥ 0 and not all zero, φ in [0, 360), s in [0, ``meridian_length``]
    (when given, [m]), a regular and complete grid."""
    p = Path(path)
    rows = read_csv_lines(p, TargetFileError)
    head_line, head = rows[0]
    if tuple(h.strip().lower() for h in head) != HEADER:
        raise TargetFileError(
            f"{p}: line {head_line}: columns {','.join(head)!r}; expected {','.join(HEADER)}"
        )
    values = []
    for line, row in rows[1:]:
        if len(row) != 3:
            raise TargetFileError(f"{p}: line {line}: expected 3 values, found {len(row)}")
        try:
            s_mm, phi_deg, depth_um = (float(v) for v in row)
        except ValueError:
            raise TargetFileError(f"{p}: line {line}: not a number: {','.join(row)!r}") from None
        if not all(math.isfinite(v) for v in (s_mm, phi_deg, depth_um)):
            raise TargetFileError(f"{p}: line {line}: NaN or infinite value")
        if not 0.0 <= depth_um <= MAX_DEPTH_UM:
            raise TargetFileError(
                f"{p}: line {line}: depth_um = {depth_um:g} must lie in [0, {MAX_DEPTH_UM:g}]"
            )
        if not 0.0 <= phi_deg < 360.0:
            raise TargetFileError(f"{p}: line {line}: phi_deg = {phi_deg:g} must lie in [0, 360)")
        if s_mm < 0.0:
            raise TargetFileError(f"{p}: line {line}: s_mm = {s_mm:g} must be >= 0 (from the near pole)")
        if meridian_length is not None and units.mm_to_m(s_mm) > meridian_length * (1 + 1e-9) + 1e-9:
            raise TargetFileError(
                f"{p}: line {line}: s_mm = {s_mm:g} lies beyond the meridian "
                f"({units.m_to_mm(meridian_length):.1f} mm long)"
            )
        values.append((s_mm, phi_deg, depth_um))
    if not values:
        raise TargetFileError(f"{p}: the file holds no nodes")
    arr = np.array(values)
    s_nodes = _axis(arr[:, 0], p, "s_mm")
    phi_nodes = _axis(arr[:, 1], p, "phi_deg")
    if len(phi_nodes) >= 2:
        step = phi_nodes[1] - phi_nodes[0]
        wrap = phi_nodes[0] + 360.0 - phi_nodes[-1]
        if abs(wrap - step) > SPACING_TOL * step + 1e-9:
            raise TargetFileError(
                f"{p}: phi_deg: the grid is irregular around 360: from {phi_nodes[-1]:g} back to "
                f"{phi_nodes[0]:g} is {wrap:g}, the nodes are {step:g} apart"
            )
    i = np.searchsorted(s_nodes, arr[:, 0])
    j = np.searchsorted(phi_nodes, arr[:, 1])
    depth = np.full((len(s_nodes), len(phi_nodes)), np.nan)
    seen = np.zeros(depth.shape, dtype=bool)
    for k, (a, b) in enumerate(zip(i.tolist(), j.tolist(), strict=True)):
        if seen[a, b]:
            raise TargetFileError(
                f"{p}: line {rows[1 + k][0]}: the node s_mm = {arr[k, 0]:g}, phi_deg = {arr[k, 1]:g} "
                "appears twice"
            )
        seen[a, b] = True
        depth[a, b] = arr[k, 2]
    if not seen.all():
        a, b = np.argwhere(~seen)[0]
        raise TargetFileError(
            f"{p}: the grid is incomplete: {int((~seen).sum())} of its {seen.size} nodes are missing, "
            f"the first s_mm = {s_nodes[a]:g}, phi_deg = {phi_nodes[b]:g}"
        )
    if not np.any(depth > 0.0):
        raise TargetFileError(f"{p}: every depth is 0: there is nothing to remove")
    return TargetMap(units.mm_to_m(s_nodes), units.deg_to_rad(phi_nodes), units.um_to_m(depth), str(p))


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
