"""What full coverage should remove: a target map over the shell's surface, on the removal
map's grid (:mod:`polishbot.sim.coverage.removal`)."""

from __future__ import annotations

import math
from dataclasses import dataclass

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
    """A removal to achieve: depth [m] on a regular grid of arc length s [m] along the meridian
    from the near pole and of the shell's angle φ [rad] in [0, 2π), periodic; shape
    (len(s), len(phi)). ``source`` names where it came from (a file, or "uniform")."""

    s: Array
    phi: Array
    depth: Array
    source: str = "uniform"

    def on(self, grid: RemovalGrid) -> Array:
        """Return the target's depth [m] at the cells of ``grid`` (bilinear, periodic in φ; held
        beyond the first and last s)."""
        phi = np.concatenate([self.phi[-1:] - 2.0 * math.pi, self.phi, self.phi[:1] + 2.0 * math.pi])
        d = np.concatenate([self.depth[:, -1:], self.depth, self.depth[:, :1]], axis=1)
        if len(self.s) == 1:
            along_s = np.repeat(d, len(grid.s), axis=0)
        else:
            along_s = np.stack([np.interp(grid.s, self.s, d[:, k]) for k in range(d.shape[1])], axis=1)
        if len(self.phi) == 1:
            return np.repeat(along_s[:, 1:2], len(grid.phi), axis=1)
        return np.stack([np.interp(grid.phi, phi, row) for row in along_s], axis=0)

    @classmethod
    def uniform(cls, depth: float) -> TargetMap:
        """Return the same depth [m] everywhere."""
        return cls(np.zeros(1), np.zeros(1), np.full((1, 1), float(depth)), "uniform")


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
