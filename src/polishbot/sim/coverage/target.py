"""What full coverage should remove: a target map over the shell's surface, on the removal
map's grid (:mod:`polishbot.sim.coverage.removal`)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from polishbot import units
from polishbot.errors import ParameterError
from polishbot.sim.coverage.removal import RemovalGrid
from polishbot.sim.job.scenario import Scenario

__all__ = ["MAP_DPHI", "MAP_DS", "TargetMap", "coverage_target"]

Array = npt.NDArray[np.float64]
#: Resolution of the removal map: arc length [m] and angle [rad] per cell.
MAP_DS = 0.005
MAP_DPHI = math.radians(1.0)


@dataclass(frozen=True)
class TargetMap:
    """A removal to achieve: depth [m] on a grid of arc length s [m] along the meridian from the
    near pole (increasing, any spacing) and of the shell's angle φ [rad] in [0, 2π), periodic;
    shape (len(s), len(phi)). ``source`` names where it came from (a file, or "uniform");
    ``covered`` which nodes the data reaches (None: all of them), ``method`` how the data was
    made into this grid (:mod:`polishbot.sim.coverage.metrology`)."""

    s: Array
    phi: Array
    depth: Array
    source: str = "uniform"
    covered: npt.NDArray[np.bool_] | None = None
    method: str = "uniform"
    #: A point cloud's points left out, off the drawing's surface (None: none).
    off_surface: dict[str, Any] | None = None

    @property
    def mean_depth(self) -> float:
        """Return the mean depth [m] of the covered nodes."""
        return float(np.mean(self.depth if self.covered is None else self.depth[self.covered]))

    def on(self, grid: RemovalGrid) -> Array:
        """Return the target's depth [m] at the cells of ``grid`` (bilinear, periodic in φ); at the
        cells the data does not cover (:meth:`covered_on`) the covered mean depth."""
        values = _bilinear(self.s, self.phi, self.depth, grid)
        covered = self.covered_on(grid)
        return values if covered.all() else np.where(covered, values, self.mean_depth)

    def covered_on(self, grid: RemovalGrid) -> npt.NDArray[np.bool_]:
        """Return which cells of ``grid`` the data covers: their centres between the first and
        the last arc length of the nodes (every cell for a uniform target), and, where some nodes
        are uncovered, next to covered ones (the covered share of the bilinear weights ≥ ½)."""
        if self.source == "uniform":
            return np.ones(grid.shape, dtype=bool)
        inside = (grid.s >= self.s[0] - 1e-12) & (grid.s <= self.s[-1] + 1e-12)
        out = np.broadcast_to(inside[:, None], grid.shape).copy()
        if self.covered is not None and not self.covered.all():
            out &= _bilinear(self.s, self.phi, self.covered.astype(np.float64), grid) >= 0.5
        return out

    @classmethod
    def uniform(cls, depth: float) -> TargetMap:
        """Return the same depth [m] everywhere."""
        return cls(np.zeros(1), np.zeros(1), np.full((1, 1), float(depth)), "uniform")


def _bilinear(s: Array, phi: Array, values: Array, grid: RemovalGrid) -> Array:
    """Return ``values`` on nodes (s, φ) at the cells of ``grid``: bilinear, periodic in φ,
    held beyond the first and the last s."""
    phi_ext = np.concatenate([phi[-1:] - 2.0 * math.pi, phi, phi[:1] + 2.0 * math.pi])
    d = np.concatenate([values[:, -1:], values, values[:, :1]], axis=1)
    if len(s) == 1:
        along_s = np.repeat(d, len(grid.s), axis=0)
    else:
        along_s = np.stack([np.interp(grid.s, s, d[:, k]) for k in range(d.shape[1])], axis=1)
    if len(phi) == 1:
        return np.repeat(along_s[:, 1:2], len(grid.phi), axis=1)
    return np.stack([np.interp(grid.phi, phi_ext, row) for row in along_s], axis=0)


def coverage_target(scenario: Scenario, target: TargetMap | None) -> TargetMap | None:
    """Return the job's target: ``target`` (a file's map), the scenario's uniform depth, or None;
    raise :class:`ParameterError` if the scenario names a file and no map is given."""
    cov = scenario.coverage
    if target is not None:
        return target
    if cov.target == "uniform":
        assert cov.target_depth_um is not None
        return TargetMap.uniform(units.um_to_m(cov.target_depth_um))
    if cov.target is not None:
        raise ParameterError(
            "coverage.target", cov.target, "is a file: read it with polishbot.io.load_target_map and pass it"
        )
    return None
