"""Polishing the whole inner surface: meridian passes, the deputy body indexing the shell between
them, and the removal map over the surface.

The arm polishes in its xoy plane, along one meridian of the shell from pole to pole (the job of
:mod:`polishbot.sim.job.job`). For full coverage the deputy body turns the shell about x by
Δφ = 2π / passes between passes; all passes run from the near pole to the far one, and between
two passes the tool leaves the wall and the arm returns along x while the shell indexes (the
gap is the longer of the two; the return is an S-curve of the big arm at ``return_speed_m_s``).

Each meridian is its own real wall: the scenario's deviations drawn with the seed
``deviations.seed + i`` (bumps, waviness phase), shifted by the shell's runout on the deputy
body, e·cos(φ_i + φ_e) along y. The passes are independent closed loops (each starts at rest
against the wall at the near pole), so they may run in parallel processes; the results do not
depend on how many.

The removal map [m of depth] over (s, φ): Preston's law with the tool's Hertzian influence
function swept along the path its footprint drew, at the force and the sliding speed the loop
logged (:mod:`polishbot.sim.coverage.removal`); pass i's footprint runs along its meridian at φ_i. Its
uniformity (min / max) is taken outside the pole caps (ρ < a, a half the track's width), where
every pass overlaps; meridian passes remove ∝ 1/ρ (the depth of one pass does not depend on its
feed), so it is low, and ``removal_uniformity_widest_band`` (where ρ is within 5 % of its
largest, the cylinder) shows how well the tracks join; ``meridian_force = "scheduled"`` sets the
force ∝ ρ within its range (:func:`meridian_force_profile`). The spiral (``strategy = "spiral"``,
:mod:`polishbot.sim.coverage.spiral`) is the even alternative; its result is a
:class:`CoverageResult` too.
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor

import numpy as np

from polishbot.environment import Surface
from polishbot.planning import Path, PathTrajectory, plan_scurve
from polishbot.sim.coverage.indexing import DeputyBody, IndexMove
from polishbot.sim.coverage.result import CoverageResult, coverage_result
from polishbot.sim.coverage.spiral import run_spiral
from polishbot.sim.coverage.target import TargetMap, coverage_target
from polishbot.sim.job.job import plan_job, run_job, run_pass
from polishbot.sim.job.result import JobResult
from polishbot.sim.job.scenario import Scenario

__all__ = ["meridian_force_profile", "pass_scenario", "run_coverage"]


def pass_scenario(scenario: Scenario, i: int) -> Scenario:
    """Return the scenario of pass i: its meridian's deviations and runout (see the module doc)."""
    cov = scenario.coverage
    phi = 2.0 * math.pi * i / cov.passes
    dev = scenario.deviations
    offset_y = dev.offset_y + cov.runout_m * math.cos(phi + cov.runout_phase_rad)
    return scenario.model_copy(
        update={"deviations": dev.replace(seed=dev.seed + i, offset_y=offset_y), "seed": scenario.seed + i}
    )


def meridian_force_profile(scenario: Scenario, traj: PathTrajectory) -> list[float]:
    """Return the force set point [N] per sample of a meridian pass scheduled to even its
    removal: F(s) = (1 + m)·F_d·ρ(s)/ρ_max within F_d·(1 ± m) (m the force modulation), so that
    F/ρ, which a pass removes, is constant wherever the range allows (ρ ≥ ρ_max·(1 − m)/(1 + m))."""
    cov, fd = scenario.coverage, scenario.control.desired_force_N
    m = cov.force_modulation
    rho = np.abs(traj.point[:, 1])
    force = np.clip((1.0 + m) * fd * rho / float(rho.max()), (1.0 - m) * fd, (1.0 + m) * fd)
    return [float(f) for f in force]


def _run_pass(args: tuple[Scenario, int, Surface | None, Path | None]) -> JobResult:
    scenario, i, actual, drawing = args
    sc = pass_scenario(scenario, i)
    if scenario.coverage.meridian_force == "constant":
        return run_job(sc, actual_surface=actual, drawing=drawing)
    plan, path = plan_job(sc, drawing)
    traj = plan.sample(sc.simulation.control_period_s, hold=sc.simulation.settle_s)
    profile = meridian_force_profile(sc, traj)
    return run_pass(sc, path, traj, actual, plan=plan, force_profile=profile)


def run_coverage(
    scenario: Scenario,
    actual_surface: Surface | None = None,
    jobs: int = 1,
    progress: Callable[[int, int], None] | None = None,
    drawing: Path | None = None,
    target: TargetMap | None = None,
) -> CoverageResult:
    """Return the full-coverage job: ``scenario.coverage.passes`` meridian passes, or the spiral
    (``strategy = "spiral"``, :func:`polishbot.sim.coverage.spiral.run_spiral`).

    ``jobs`` processes run the passes (0: one per CPU); ``progress(done, total)`` is called
    as passes complete (the spiral's: as its samples do). ``actual_surface`` replaces every
    meridian's real wall. ``target`` is the map a ``[coverage] target`` file names (read it
    with :func:`polishbot.io.load_target_map`); a uniform target comes from the scenario.
    """
    target = coverage_target(scenario, target)
    if scenario.coverage.strategy == "spiral":
        return run_spiral(scenario, actual_surface, progress, drawing, target)
    cov = scenario.coverage
    n = cov.passes
    workers = (os.cpu_count() or 1) if jobs == 0 else max(1, jobs)
    args = [(scenario, i, actual_surface, drawing) for i in range(n)]
    results: list[JobResult] = []
    if workers > 1 and n > 1:
        with ProcessPoolExecutor(min(workers, n)) as pool:
            for res in pool.map(_run_pass, args):
                results.append(res)
                if progress is not None:
                    progress(len(results), n)
    else:
        for a in args:
            results.append(_run_pass(a))
            if progress is not None:
                progress(len(results), n)
    dt = scenario.simulation.control_period_s
    deputy = DeputyBody(scenario.deputy, dt)
    stroke = float(abs(results[0].log.q[-1, 0] - results[0].log.q[0, 0]))
    back = plan_scurve(
        stroke, 0.0, 0.0, cov.return_speed_m_s, scenario.planning.amax_m_s2, scenario.planning.jmax_m_s3
    )
    return_time = float(back.duration)
    starts = [0.0]
    moves: list[IndexMove] = []
    for i in range(n - 1):
        t_end = starts[-1] + results[i].metrics["cycle_time_s"]
        move = deputy.index(2.0 * math.pi / n, t_end)
        moves.append(move)
        starts.append(t_end + max(move.duration, return_time))
    angles = 2.0 * math.pi * np.arange(n) / n
    return coverage_result(
        scenario, tuple(results), angles, np.array(starts), tuple(moves), return_time, target
    )
