"""The closed-loop simulation, in four parts (each a subpackage, its dependencies pointing down
the list):

``plant``      the arm on its wall: dynamics, the tool–wall contact and its laws, the wall's
               flexible mode, RK4 between control samples (:mod:`polishbot.sim.plant`)
``loop``       the closed loop, a chain of sampled blocks — sensing, the force loop, the joints,
               the supervisor and its limits, the deputy body — in phases approach, landing,
               polish and retract, one kernel (:mod:`polishbot.sim.loop`)
``job``        the job: its scenario, the scan of an unknown wall, one pass, its metrics, the
               compare matrix (:mod:`polishbot.sim.job`)
``coverage``   the whole surface: meridian passes, the spiral, the dwell plan to a target map,
               the removal (:mod:`polishbot.sim.coverage`)

The names most used are here too: ``run_job``, ``run_coverage``, ``Scenario``, ``JobResult``,
``CoverageResult``, ``run_closed_loop``, ``LoopLog``, ``ArmPlant``.
"""

from __future__ import annotations

import importlib
from typing import Any

__all__ = [
    "ArmPlant", "CoverageResult", "JobResult", "LoopLog", "Scenario", "run_closed_loop",
    "run_coverage", "run_job",
]  # fmt: skip

_WHERE = {
    "ArmPlant": "polishbot.sim.plant.arm",
    "CoverageResult": "polishbot.sim.coverage.result",
    "JobResult": "polishbot.sim.job.result",
    "LoopLog": "polishbot.sim.loop.log",
    "Scenario": "polishbot.sim.job.scenario",
    "run_closed_loop": "polishbot.sim.loop.run",
    "run_coverage": "polishbot.sim.coverage.passes",
    "run_job": "polishbot.sim.job.job",
}


def __getattr__(name: str) -> Any:
    """Return one of the names above from its module (imported at the first use)."""
    if name not in _WHERE:
        raise AttributeError(f"module 'polishbot.sim' has no attribute {name!r}")
    return getattr(importlib.import_module(_WHERE[name]), name)
