"""The whole surface: meridian passes with the deputy body indexing the shell between them
(:mod:`~polishbot.sim.coverage.passes`, :mod:`~polishbot.sim.coverage.indexing`), the spiral
(:mod:`~polishbot.sim.coverage.spiral`) and its dwell plan to a target map
(:mod:`~polishbot.sim.coverage.dwell`, :mod:`~polishbot.sim.coverage.target`), the removal by
Preston's law (:mod:`~polishbot.sim.coverage.removal`) and the result
(:mod:`~polishbot.sim.coverage.result`)."""

from polishbot.sim.coverage.passes import run_coverage
from polishbot.sim.coverage.result import CoverageResult, pass_removal, radius, removal_grid, removal_map
from polishbot.sim.coverage.target import TargetMap

__all__ = [
    "CoverageResult",
    "TargetMap",
    "pass_removal",
    "radius",
    "removal_grid",
    "removal_map",
    "run_coverage",
]
