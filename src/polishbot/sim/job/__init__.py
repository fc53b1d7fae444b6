"""The job: its scenario (:mod:`~polishbot.sim.job.scenario`), the scan of an unknown wall
(:mod:`~polishbot.sim.job.scan`), one pass planned, simulated and measured
(:mod:`~polishbot.sim.job.job`, :mod:`~polishbot.sim.job.metrics`, its result
:mod:`~polishbot.sim.job.result`), and the planner × controller matrix
(:mod:`~polishbot.sim.job.compare`)."""

from polishbot.sim.job.job import (
    ScanAbortedError,
    ScanOutcome,
    check_workpiece,
    drawing_path,
    force_controller,
    plan_job,
    run_job,
    run_pass,
    scan_workpiece,
    unknown_real_wall,
)
from polishbot.sim.job.result import JobResult
from polishbot.sim.job.scenario import Scenario, default_scenario_text, embedded_scenario_text

__all__ = [
    "JobResult",
    "ScanAbortedError",
    "ScanOutcome",
    "Scenario",
    "check_workpiece",
    "default_scenario_text",
    "drawing_path",
    "embedded_scenario_text",
    "force_controller",
    "plan_job",
    "run_job",
    "run_pass",
    "scan_workpiece",
    "unknown_real_wall",
]
