"""The matrix of planners × controllers on one scenario (``polishbot compare``)."""

from __future__ import annotations

import itertools
import os
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from typing import Any

from polishbot.sim.job.job import run_job
from polishbot.sim.job.scenario import Scenario

__all__ = ["KEY_METRICS", "PLANNERS", "MatrixRow", "run_matrix"]

PLANNERS = ("scurve", "trapezoid", "stop")
#: The metrics of the table, in its order.
KEY_METRICS = (
    "cycle_time_s",
    "path_error_rms_mm",
    "path_error_max_mm",
    "force_error_rms_N",
    "force_error_max_N",
    "jerk_peak_m_s3",
    "residual_vibration_mm",
    "peak_actuator_ratio",
    "removal_uniformity",
)


@dataclass(frozen=True)
class MatrixRow:
    """One cell of the matrix: the planner, the controller and the job's metrics."""

    planner: str
    controller: str
    metrics: dict[str, Any]


def _cell(args: tuple[Scenario, str, str]) -> MatrixRow:
    scenario, planner, controller = args
    sc = scenario.model_copy(
        update={
            "planning": scenario.planning.replace(planner=planner),
            "control": scenario.control.replace(controller=controller),
        }
    )
    return MatrixRow(planner, controller, run_job(sc).metrics)


def run_matrix(
    scenario: Scenario,
    planners: Sequence[str] = PLANNERS,
    controllers: Sequence[str] | None = None,
    jobs: int = 1,
    progress: Callable[[int, int], None] | None = None,
) -> list[MatrixRow]:
    """Return the single job's metrics for every planner × controller (each controller with
    its own gains from the scenario; default: every registered controller), in ``jobs``
    processes (0: one per CPU)."""
    if controllers is None:
        from polishbot import plugins

        controllers = list(plugins.controllers())
    cells = [(scenario, p, c) for p, c in itertools.product(planners, controllers)]
    workers = (os.cpu_count() or 1) if jobs == 0 else max(1, jobs)
    rows: list[MatrixRow] = []
    if workers > 1 and len(cells) > 1:
        with ProcessPoolExecutor(min(workers, len(cells))) as pool:
            for row in pool.map(_cell, cells):
                rows.append(row)
                if progress is not None:
                    progress(len(rows), len(cells))
    else:
        for cell in cells:
            rows.append(_cell(cell))
            if progress is not None:
                progress(len(rows), len(cells))
    return rows
