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

The removal map [m of depth] over (s, φ): Preston's law with the tool's Hertzian influence
function swept along the path its footprint drew, at the force and the sliding speed the loop
logged (:mod:`polishbot.sim.removal`); pass i's footprint runs along its meridian at φ_i. Its
uniformity (min / max) is taken outside the pole caps (ρ < a, a half the track's width), where
every pass overlaps; meridian passes remove ∝ 1/ρ (the depth of one pass does not depend on its
feed), so it is low, and ``removal_uniformity_widest_band`` (where ρ is within 5 % of its
largest, the cylinder) shows how well the tracks join; ``meridian_force = "scheduled"`` sets the
force ∝ ρ within its range (:func:`meridian_force_profile`). The spiral (``strategy = "spiral"``,
:mod:`polishbot.sim.spiral_job`) is the even alternative; its result is a
:class:`CoverageResult` too.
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

from polishbot import __version__, units
from polishbot.environment import Surface
from polishbot.errors import ParameterError
from polishbot.planning import Path, PathTrajectory, plan_scurve
from polishbot.sim.deputy import DeputyBody, IndexMove
from polishbot.sim.job import JobResult, plan_job, run_job, run_pass
from polishbot.sim.removal import RemovalGrid, footprint_segments, swept_depth
from polishbot.sim.scenario import Scenario

__all__ = [
    "CoverageResult",
    "TargetMap",
    "pass_removal",
    "radius",
    "removal_grid",
    "removal_map",
    "run_coverage",
]

Array = npt.NDArray[np.float64]
#: Resolution of the removal map: arc length [m] and angle [rad] per cell.
MAP_DS = 0.005
MAP_DPHI = math.radians(1.0)


#: The longest segment of the footprint's path swept as a straight line [m].
SEGMENT_M = 0.0025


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


@dataclass(frozen=True)
class CoverageResult:
    """The passes (each a :class:`JobResult`), their angles [rad] and start times [s], the
    index moves between them, the removal map [m of depth] and the aggregate metrics (units in
    the keys). The spiral's result has one pass (the whole spiral, its deputy body in the log),
    no index moves, its plan and the target on the map's cells."""

    scenario: Scenario
    passes: tuple[JobResult, ...]
    angles: Array
    start_times: Array
    moves: tuple[IndexMove, ...]
    return_time: float
    #: (arc length bin centres [m], angle bin centres [rad], depth removed [m] per cell (s, φ)).
    removal_map: tuple[Array, Array, Array] = (np.zeros(0), np.zeros(0), np.zeros((0, 0)))
    metrics: dict[str, Any] = field(default_factory=dict)
    #: The target's depth [m] at the map's cells (None without a target).
    target: Array | None = None
    #: The spiral's plan (:class:`polishbot.planning.spiral.SpiralPlan`; None for meridians).
    spiral: Any = None
    #: The spiral's dwell plan to a target map (:class:`polishbot.sim.dwell.DwellPlan`).
    dwell: Any = None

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
    (``strategy = "spiral"``, :func:`polishbot.sim.spiral_job.run_spiral`).

    ``jobs`` processes run the passes (0: one per CPU); ``progress(done, total)`` is called
    as passes complete (the spiral's: as its samples do). ``actual_surface`` replaces every
    meridian's real wall. ``target`` is the map a ``[coverage] target`` file names (read it
    with :func:`polishbot.io.load_target_map`); a uniform target comes from the scenario.
    """
    target = coverage_target(scenario, target)
    if scenario.coverage.strategy == "spiral":
        from polishbot.sim.spiral_job import run_spiral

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
    result = CoverageResult(scenario, tuple(results), angles, np.array(starts), tuple(moves), return_time)
    return finish(result, target)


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


def finish(result: CoverageResult, target: TargetMap | None) -> CoverageResult:
    """Return ``result`` with its removal map, its target on the map's cells and its metrics."""
    removal = removal_map(result)
    object.__setattr__(result, "removal_map", removal)
    if target is not None:
        grid = RemovalGrid(removal[0], removal[1], result.map_radius)
        object.__setattr__(result, "target", target.on(grid))
    object.__setattr__(result, "metrics", _metrics(result))
    return result


def removal_grid(scenario: Scenario, job: JobResult) -> RemovalGrid:
    """Return the removal map's cells over the meridian of ``job``'s drawing."""
    length = float(job.trajectory.s[-1]) if job.drawing is None else float(job.drawing.s[-1])
    return RemovalGrid.regular(length, lambda s: radius(job, s), MAP_DS, MAP_DPHI)


def pass_removal(job: JobResult, phi: Array | float, grid: RemovalGrid) -> Array:
    """Return the depth [m] one pass removed on ``grid``: its footprint where the tool touched
    the wall (the drawing's arc length there) at the shell's angle ``phi`` [rad] (one per log
    row, or constant), the work F_n·|v_rel|·dt of every row in contact."""
    log, sc = job.log, job.scenario
    fn = log.normal_force
    dt = sc.simulation.control_period_s
    if log.touch is None or not np.any(fn > 0.0):
        return np.zeros(grid.shape)
    wall = job.drawing if job.drawing is not None else job.real_wall
    assert wall is not None
    # The touch in the wall's own frame (the runout moved the spiral's wall along y).
    shift = log.deputy[:, 6] if log.deputy is not None else np.zeros(len(fn))
    s, _, _ = wall.closest(log.touch - np.column_stack([np.zeros(len(fn)), shift]))
    slip = log.slip if log.slip is not None else np.zeros((len(fn), 2))
    work = np.where(fn > 0.0, fn * np.hypot(slip[:, 0], slip[:, 1]) * dt, 0.0)
    angle = np.broadcast_to(np.asarray(phi, dtype=np.float64), fn.shape)
    if log.deputy is not None:
        cov = sc.coverage
        angle = material_angle(angle, log.touch[:, 1], cov.runout_m, cov.runout_phase_rad)
    ends_s, ends_phi, seg_work = footprint_segments(s, angle, work, SEGMENT_M, radius(job, s))
    return swept_depth(
        grid, ends_s, ends_phi, seg_work, 0.5 * sc.coverage.footprint_width_m, sc.tool.preston_m2_N
    )


def material_angle(phi: Array, y: Array, runout: float, phase: float) -> Array:
    """Return the shell's own angle [rad] of the contact points at world heights ``y`` [m] in the
    arm's plane when the deputy body has turned it by ``phi`` [rad]: φ plus the angle the runout
    (the shell's axis e [m] off the rotation's, at phase φ_e) adds, the contact seen from the
    shell's axis rather than the rotation's. So on a shell turning eccentrically the footprint's
    speed over the map is the contact's sliding speed, φ̇·(ρ + e·cos(φ + φ_e))."""
    if runout == 0.0:
        return np.asarray(phi, dtype=np.float64)
    psi = phi + phase
    seen = np.arctan2(-runout * np.sin(psi), y - runout * np.cos(psi)) - np.arctan2(0.0, y)
    return np.asarray(phi - (np.remainder(seen + np.pi, 2.0 * np.pi) - np.pi), dtype=np.float64)


def removal_map(result: CoverageResult) -> tuple[Array, Array, Array]:
    """Return (s bin centres [m], φ bin centres [rad], depth removed [m] per (s, φ) cell)."""
    grid = removal_grid(result.scenario, result.passes[0])
    out = np.zeros(grid.shape)
    for p, phi_i in zip(result.passes, result.angles, strict=True):
        phi = p.log.deputy[:, 0] if p.log.deputy is not None else float(phi_i)
        out += pass_removal(p, phi, grid)
    return grid.s, grid.phi, out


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


def removal_metrics(res: CoverageResult) -> dict[str, Any]:
    """Return the removal's measures outside the pole caps: the mean depth (by area) [µm] and,
    with a target, the achieved less the target over the target's mean [%], RMS (by area) and
    largest; with the share of the area more than 5 % of the mean short of the target."""
    m = res.removal_map[2]
    keep = res.outside_pole_caps
    rho = res.map_radius
    area = np.broadcast_to(rho[:, None], m.shape)[keep]
    body = m[keep]
    mean = float(np.sum(body * area) / np.sum(area)) if body.size and np.sum(area) > 0 else 0.0
    out: dict[str, Any] = {
        "removal_depth_mean_um": units.m_to_um(mean),
        "removal_depth_min_um": units.m_to_um(float(body.min())) if body.size else 0.0,
        "removal_depth_max_um": units.m_to_um(float(body.max())) if body.size else 0.0,
        "removal_error_rms_pct": None,
        "removal_error_max_pct": None,
        "removal_short_area_pct": None,
    }
    if res.target is not None and body.size:
        goal = res.target[keep]
        goal_mean = float(np.sum(goal * area) / np.sum(area))
        err = (body - goal) / goal_mean
        out["removal_error_rms_pct"] = 100.0 * float(np.sqrt(np.sum(err**2 * area) / np.sum(area)))
        out["removal_error_max_pct"] = 100.0 * float(np.max(np.abs(err)))
        out["removal_short_area_pct"] = 100.0 * float(np.sum(area[err < -0.05]) / np.sum(area))
    return out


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
        "strategy": res.scenario.coverage.strategy,
        "deputy_tracking_error_max_rad": max((mv.max_error for mv in res.moves), default=0.0),
        "deputy_torque_peak_N_m": max((float(np.max(np.abs(mv.torque))) for mv in res.moves), default=0.0),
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
        **removal_metrics(res),
        "faults": faults,
        "seed": res.scenario.seed,
        "version": __version__,
    }
