"""A job's result: its scenario, planned trajectory, loop log and metrics, built complete."""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Any

from polishbot.environment import Surface
from polishbot.planning import PathPlan, PathTrajectory
from polishbot.sim.job.metrics import contact_footprint, job_metrics
from polishbot.sim.job.scenario import Scenario
from polishbot.sim.loop.log import LoopLog
from polishbot.sim.plant.stepping import StepChoice

__all__ = ["JobResult"]


@dataclass(frozen=True)
class JobResult:
    """The job's scenario, planned trajectory, loop log and metrics (units in the keys)."""

    scenario: Scenario
    trajectory: PathTrajectory
    log: LoopLog
    junction_times: tuple[float, ...]
    metrics: dict[str, Any] = field(default_factory=dict)
    #: Material removal along the path: (bin centres s [m], Σ F_n·v·dt [N·m] per 5 mm bin),
    #: proportional to the depth by Preston's law with an unknown coefficient k.
    removal: tuple[Any, Any] = ((), ())
    #: The real wall the job ran on (the drawing with the deviations, or the given surface).
    real_wall: Surface | None = None
    #: The drawing the job was planned on.
    drawing: Surface | None = None
    #: The scan of an unknown wall, and the profile fitted to it (None with a drawing).
    scan: Any = None
    #: The RK4 substeps used, and what set them (``simulation.substeps = "auto"``).
    steps: StepChoice | None = None
    #: The feed plan (its sections' feeds as used, after the curvature's caps).
    plan: PathPlan | None = None
    #: The thin shell's compliance and modes (:class:`polishbot.shell.ShellSolution`; None: the
    #: wall was the one ``[wall_mode]``).
    shell: Any = None
    #: The Hertz contact's radius [m] and peak pressure [Pa] at every row of the log
    #: (:func:`polishbot.sim.job.metrics.contact_footprint`; None: another contact law).
    footprint: Any = None

    @property
    def status(self) -> str:
        """Return "completed" or "aborted" (by the supervisor)."""
        return self.log.status

    @classmethod
    def measured(
        cls, scenario: Scenario, trajectory: PathTrajectory, log: LoopLog, junction_times: tuple[float, ...],
        polish_time: float, **parts: Any,
    ) -> JobResult:  # fmt: skip
        """Return the result of a pass with its metrics and removal (``polish_time`` [s]: the
        feed's time; ``parts``: the other fields)."""
        bare = cls(scenario, trajectory, log, junction_times, **parts)
        bare = replace(bare, footprint=contact_footprint(bare))
        metrics, removal = job_metrics(bare, polish_time)
        return replace(bare, metrics=metrics, removal=removal)
