"""Polishing the whole inner surface: meridian passes, the deputy body indexing the shell between
them, and the removal map over the surface.

The arm polishes in its xoy plane, along one meridian of the shell from pole to pole (the job of
:mod:`polishbot.sim.job`). For full coverage the deputy body turns the shell about x by
Δφ = 2π / passes between passes; all passes run from the near pole to the far one, and between
two passes the tool leaves the wall and the arm returns along x while the shell indexes (the
gap is the longer of the two; the return is an S-curve of the big arm at ``return_speed_m_s``).

Each meridian is its own real wall: the scenario's deviations drawn with the seed
``deviations.seed + i`` (bumps, waviness phase), shifted by the shell's runout on the deputy
body, e·cos(φ_i + φ_e) along y. The passes are independent closed loops (each starts at rest
against the wall at the near pole), so they may run in parallel processes; the results do not
depend on how many.

The removal map: pass i removes D_i(s) along its meridian (Preston: Σ F_n·v·dt per bin of arc
length, as in the single job), spread across its track by the profile of a Hertzian contact
integrated along the travel, 1 − (w/a)² for |w| < a (a = half the track width), w = ρ(s)·Δφ the
distance along the parallel circle of radius ρ(s) (the wall point's distance from the x axis).
Its uniformity (min / max) is taken outside the pole caps (ρ < a), where every pass overlaps;
meridian passes at one feed remove ∝ 1/ρ, so it is low, and ``removal_uniformity_widest_band``
(where ρ is within 5 % of its largest, the cylinder) shows how well the tracks join.
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import numpy.typing as npt

from polishbot import __version__
from polishbot.environment import Surface
from polishbot.planning import Path, plan_scurve
from polishbot.sim.deputy import DeputyBody, IndexMove
from polishbot.sim.job import JobResult, run_job
from polishbot.sim.scenario import Scenario

__all__ = ["CoverageResult", "radius", "removal_map", "run_coverage"]

Array = npt.NDArray[np.float64]
#: Resolution of the removal map: arc length [m] and angle [rad] per cell.
MAP_DS = 0.005
MAP_DPHI = math.radians(1.0)


@dataclass(frozen=True)
class CoverageResult:
    """The passes (each a :class:`JobResult`), their angles [rad] and start times [s], the
    index moves between them, the removal map and the aggregate metrics (units in the keys)."""

    scenario: Scenario
    passes: tuple[JobResult, ...]
    angles: Array
    start_times: Array
    moves: tuple[IndexMove, ...]
    return_time: float
    #: (arc length bin centres [m], angle bin centres [rad], removal [N] per cell (s, φ)).
    removal_map: tuple[Array, Array, Array] = (np.zeros(0), np.zeros(0), np.zeros((0, 0)))
    metrics: dict[str, Any] = field(default_factory=dict)

    @property
    def map_radius(self) -> Array:
        """Return ρ(s) [m] at the removal map's arc-length bins (see :func:`radius`)."""
        return radius(self.passes[0], self.removal_map[0])

    @property
    def outside_pole_caps(self) -> npt.NDArray[np.bool_]:
        """Return which rows (arc-length bins) of the removal map lie outside the pole caps,
        ρ ≥ a, a half the track's width."""
        return self.map_radius >= 0.5 * self.scenario.coverage.footprint_width_m


def radius(job: JobResult, s: Array) -> Array:
    """Return ρ(s) [m], the distance of the drawing's wall from the x axis (the shell's axis,
    y = 0) at arc lengths s [m] of the job's path."""
    return np.abs(np.interp(s, job.trajectory.s, job.trajectory.point[:, 1]))


def pass_scenario(scenario: Scenario, i: int) -> Scenario:
    """Return the scenario of pass i: its meridian's deviations and runout (see the module doc)."""
    cov = scenario.coverage
    phi = 2.0 * math.pi * i / cov.passes
    dev = scenario.deviations
    offset_y = dev.offset_y + cov.runout_m * math.cos(phi + cov.runout_phase_rad)
    return scenario.model_copy(
        update={"deviations": dev.replace(seed=dev.seed + i, offset_y=offset_y), "seed": scenario.seed + i}
    )


def _run_pass(args: tuple[Scenario, int, Surface | None, Path | None]) -> JobResult:
    scenario, i, actual, drawing = args
    return run_job(pass_scenario(scenario, i), actual_surface=actual, drawing=drawing)


def run_coverage(
    scenario: Scenario,
    actual_surface: Surface | None = None,
    jobs: int = 1,
    progress: Callable[[int, int], None] | None = None,
    drawing: Path | None = None,
) -> CoverageResult:
    """Return the full-coverage job: ``scenario.coverage.passes`` meridian passes.

    ``jobs`` processes run the passes (0: one per CPU); ``progress(done, total)`` is called
    as passes complete. ``actual_surface`` replaces every meridian's real wall.
    """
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
    result = CoverageResult(scenario, tuple(results), angles, np.array(starts), tuple(moves), return_time)
    removal = removal_map(result)
    object.__setattr__(result, "removal_map", removal)
    object.__setattr__(result, "metrics", _metrics(result))
    return result


def removal_map(result: CoverageResult) -> tuple[Array, Array, Array]:
    """Return (s bin centres [m], φ bin centres [rad], removal [N] per (s, φ) cell)."""
    cov = result.scenario.coverage
    a = 0.5 * cov.footprint_width_m
    first = result.passes[0]
    s_centres = np.asarray(first.removal[0], dtype=np.float64)
    phi = (np.arange(round(2.0 * math.pi / MAP_DPHI)) + 0.5) * MAP_DPHI
    rho = radius(first, s_centres)
    out = np.zeros((len(s_centres), len(phi)))
    for p, phi_i in zip(result.passes, result.angles, strict=True):
        depth = np.asarray(p.removal[1], dtype=np.float64)
        m = min(len(depth), len(s_centres))
        dphi = np.remainder(phi - phi_i + math.pi, 2.0 * math.pi) - math.pi
        w = rho[:m, None] * np.abs(dphi[None, :])
        out[:m] += depth[:m, None] * np.clip(1.0 - (w / a) ** 2, 0.0, None)
    return s_centres, np.asarray(phi, dtype=np.float64), out


def _min_over_max(cells: Array) -> float:
    """Return min / max of the removal over ``cells`` (0 if empty or nothing removed)."""
    return float(cells.min() / cells.max()) if cells.size and cells.max() > 0 else 0.0


def _combine_rms(values: list[float | None], weights: list[int]) -> float | None:
    """Return the RMS over passes from each one's RMS, weighted by its samples (None if none)."""
    pairs = [(v, w) for v, w in zip(values, weights, strict=True) if v is not None]
    if not pairs:
        return None
    w = np.asarray([p[1] for p in pairs], dtype=np.float64)
    return float(np.sqrt(np.sum(w * np.asarray([p[0] for p in pairs]) ** 2) / np.sum(w)))


def _max_of(values: list[float | None]) -> float | None:
    known = [v for v in values if v is not None]
    return max(known) if known else None


def _metrics(res: CoverageResult) -> dict[str, Any]:
    per = [p.metrics for p in res.passes]
    counts = [int(p.log.polishing.sum()) for p in res.passes]
    stopped = [(i, pm) for i, pm in enumerate(per) if pm["status"] == "aborted"]
    m = res.removal_map[2]
    rho = res.map_radius
    uniformity = _min_over_max(m[res.outside_pole_caps])
    # Where ρ is within 5 % of its largest (the cylinder of the shell): how well the tracks join.
    uniformity_band = _min_over_max(m[rho >= 0.95 * float(rho.max())])
    faults: dict[str, int] = {}
    for pm in per:
        for k, v in pm["faults"].items():
            faults[k] = faults.get(k, 0) + int(v)
    gam = [(pm["gamma_estimation_rms_deg"], c) for pm, c in zip(per, counts, strict=True)]
    gam_ok = [(g, c) for g, c in gam if g is not None]
    last = res.passes[-1].metrics["cycle_time_s"]
    return {
        "status": "aborted" if stopped else "completed",
        "abort_reason": {**stopped[0][1]["abort_reason"], "pass": stopped[0][0]} if stopped else None,
        "force_peak_N": max(pm["force_peak_N"] for pm in per),
        "first_touch_peak_N": max(pm["first_touch_peak_N"] for pm in per),
        "cycle_time_s": float(res.start_times[-1] + last),
        "passes": len(res.passes),
        "polishing_time_s": float(sum(pm["cycle_time_s"] for pm in per)),
        "index_time_s": float(sum(mv.duration for mv in res.moves)),
        "return_time_s": res.return_time,
        "deputy_tracking_error_max_rad": max((mv.max_error for mv in res.moves), default=0.0),
        "path_error_rms_mm": _combine_rms([pm["path_error_rms_mm"] for pm in per], counts),
        "path_error_max_mm": _max_of([pm["path_error_max_mm"] for pm in per]),
        "force_error_rms_N": _combine_rms([pm["force_error_rms_N"] for pm in per], counts),
        "force_error_max_N": _max_of([pm["force_error_max_N"] for pm in per]),
        "contact_fraction": float(np.average([pm["contact_fraction"] for pm in per], weights=counts)),
        "gamma_estimation_rms_deg": _combine_rms([g for g, _ in gam_ok], [c for _, c in gam_ok]),
        "tool_angle_error_rms_deg": _combine_rms([pm["tool_angle_error_rms_deg"] for pm in per], counts),
        "jerk_rms_m_s3": _combine_rms([pm["jerk_rms_m_s3"] for pm in per], counts),
        "jerk_peak_m_s3": max(pm["jerk_peak_m_s3"] for pm in per),
        "residual_vibration_mm": [
            max(v) for v in zip(*(pm["residual_vibration_mm"] for pm in per), strict=True)
        ],
        "peak_actuator_ratio": max(pm["peak_actuator_ratio"] for pm in per),
        "saturation_time_s": float(sum(pm["saturation_time_s"] for pm in per)),
        "removal_uniformity": uniformity,
        "removal_uniformity_widest_band": uniformity_band,
        "faults": faults,
        "seed": res.scenario.seed,
        "version": __version__,
    }
