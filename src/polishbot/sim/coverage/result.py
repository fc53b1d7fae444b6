"""The result of full coverage: its passes, the index moves between them, the removal map over
the surface and the aggregate metrics, built complete (:func:`coverage_result`)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np
import numpy.typing as npt

from polishbot import __version__, units
from polishbot.planning.spiral import SpiralPlan
from polishbot.sim.coverage.dwell import DwellPlan, track_half_width
from polishbot.sim.coverage.indexing import IndexMove
from polishbot.sim.coverage.removal import RemovalGrid, footprint_segments, swept_depth
from polishbot.sim.coverage.target import MAP_DPHI, MAP_DS, TargetMap
from polishbot.sim.job.metrics import polishing_contact
from polishbot.sim.job.result import JobResult
from polishbot.sim.job.scenario import Scenario
from polishbot.sim.loop.log import DEPUTY_LOG as DL

__all__ = ["CoverageResult", "coverage_result", "pass_removal", "radius", "removal_grid", "removal_map"]

Array = npt.NDArray[np.float64]
#: The longest segment of the footprint's path swept as a straight line [m].
SEGMENT_M = 0.0025
#: The uncovered regions of a target the summary lists, the largest first.
MAX_REGIONS = 8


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
    #: Which of the map's cells the target's data covers (None without a target).
    target_covered: npt.NDArray[np.bool_] | None = None
    #: The spiral's plan (:class:`polishbot.planning.spiral.SpiralPlan`; None for meridians).
    spiral: SpiralPlan | None = None
    #: The spiral's dwell plan to a target map (:class:`polishbot.sim.coverage.dwell.DwellPlan`).
    dwell: DwellPlan | None = None

    @property
    def map_radius(self) -> Array:
        """Return ρ(s) [m] at the removal map's arc-length bins (see :func:`radius`)."""
        return radius(self.passes[0], self.removal_map[0])

    @property
    def outside_pole_caps(self) -> npt.NDArray[np.bool_]:
        """Return which rows (arc-length bins) of the removal map lie outside the pole caps,
        ρ ≥ a, a half the track's width."""
        return self.map_radius >= track_half_width(self.scenario, self.scenario.control.desired_force_N)


def radius(job: JobResult, s: Array) -> Array:
    """Return ρ(s) [m], the distance of the drawing's wall from the x axis (the shell's axis,
    y = 0) at arc lengths s [m] of the job's path."""
    return np.abs(np.interp(s, job.trajectory.s, job.trajectory.point[:, 1]))


def coverage_result(
    scenario: Scenario, passes: tuple[JobResult, ...], angles: Array, start_times: Array,
    moves: tuple[IndexMove, ...], return_time: float, target: TargetMap | None, **parts: Any,
) -> CoverageResult:  # fmt: skip
    """Return the coverage's result with its removal map, its target on the map's cells and its
    metrics (``parts``: the spiral's plan and dwell)."""
    bare = CoverageResult(scenario, passes, angles, start_times, moves, return_time, **parts)
    removal = removal_map(bare)
    on_map = covered = None
    if target is not None:
        grid = RemovalGrid(removal[0], removal[1], bare.map_radius)
        on_map, covered = target.on(grid), target.covered_on(grid)
    measured = replace(bare, removal_map=removal, target=on_map, target_covered=covered)
    return replace(measured, metrics=_metrics(measured, target))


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
    shift = log.deputy[:, DL.shift] if log.deputy is not None else np.zeros(len(fn))
    s, _, _ = wall.closest(log.touch - np.column_stack([np.zeros(len(fn)), shift]))
    slip = log.slip if log.slip is not None else np.zeros((len(fn), 2))
    work = np.where(fn > 0.0, fn * np.hypot(slip[:, 0], slip[:, 1]) * dt, 0.0)
    angle = np.broadcast_to(np.asarray(phi, dtype=np.float64), fn.shape)
    if log.deputy is not None:
        cov = sc.coverage
        angle = material_angle(angle, log.touch[:, 1], cov.runout_m, cov.runout_phase_rad)
    ends_s, ends_phi, seg_work = footprint_segments(s, angle, work, SEGMENT_M, radius(job, s))
    return swept_depth(grid, ends_s, ends_phi, seg_work, removal_half_width(job), sc.tool.preston_m2_N)


def removal_half_width(job: Any) -> float:
    """Return the radius of the pressure's disc the removal sweeps [m]: with the ``hertz``
    contact law its contact radius (the median while the pass polished,
    :func:`~polishbot.sim.job.metrics.polishing_contact`, the summary's ``contact_radius_mm``),
    so that the removal follows the same contact; else half ``[coverage] footprint_width_m``."""
    got = polishing_contact(job)
    if got is not None:
        return got[0]
    return 0.5 * float(job.scenario.coverage.footprint_width_m)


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
        phi = p.log.deputy[:, DL.phi] if p.log.deputy is not None else float(phi_i)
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


def _median_of(values: list[float | None]) -> float | None:
    known = [v for v in values if v is not None]
    return float(np.median(known)) if known else None


def removal_metrics(res: CoverageResult, target: TargetMap | None = None) -> dict[str, Any]:
    """Return the removal's measures outside the pole caps: the mean depth (by area) [µm] and,
    with a target, the achieved less the target over the target's mean [%], RMS (by area) and
    largest, with the share of the area more than 5 % of the mean short of the target, all where
    the target's data covers the surface; and how the target was made (``target``, its
    ``method``) and where its data does not reach (:func:`uncovered_regions`)."""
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
    if res.target is None:
        return out
    covered = np.ones(m.shape, dtype=bool) if res.target_covered is None else res.target_covered
    judged = covered[keep]
    if body.size and judged.any():
        goal, body, area = res.target[keep][judged], body[judged], area[judged]
        goal_mean = float(np.sum(goal * area) / np.sum(area))
        err = (body - goal) / goal_mean
        out["removal_error_rms_pct"] = 100.0 * float(np.sqrt(np.sum(err**2 * area) / np.sum(area)))
        out["removal_error_max_pct"] = 100.0 * float(np.max(np.abs(err)))
        out["removal_short_area_pct"] = 100.0 * float(np.sum(area[err < -0.05]) / np.sum(area))
    if target is not None and target.source != "uniform":
        out["target_interpolation"] = target.method
        if target.off_surface is not None:
            out["target_points_off_surface"] = target.off_surface
        out.update(uncovered_regions(res.removal_map[0], res.removal_map[1], res.map_radius, covered))
    return out


def uncovered_regions(s: Array, phi: Array, rho: Array, covered: npt.NDArray[np.bool_]) -> dict[str, Any]:
    """Return where a target's data does not reach on the map's cells (centres ``s`` [m], ``phi``
    [rad], the wall ``rho`` [m] off the axis at each s): the area [m²] and its share of the
    surface [%], and the connected regions (φ periodic), largest first (at most
    :data:`MAX_REGIONS`), each with its area and its extents in s [mm] and φ [deg] (a region
    across φ = 0 runs from its first angle through 360 to its last)."""
    from scipy import ndimage

    ds = float(s[1] - s[0]) if len(s) > 1 else 0.0
    dphi = 2.0 * math.pi / len(phi)
    cell = np.broadcast_to((rho * ds * dphi)[:, None], covered.shape)
    gap = ~covered
    labels = ndimage.label(gap)[0]
    # φ is periodic: a region touching φ = 0 and 2π is one.
    for a, b in zip(labels[:, 0].tolist(), labels[:, -1].tolist(), strict=True):
        if a and b and a != b:
            labels[labels == b] = a
    regions: list[dict[str, Any]] = []
    for k in np.unique(labels[labels > 0]).tolist():
        rows, cols = np.nonzero(labels == k)
        used = np.zeros(len(phi), dtype=bool)
        used[cols] = True
        # The region's angles: the circle less its widest run of unused columns.
        free = np.flatnonzero(~used)
        if free.size == 0:
            lo, hi = 0.0, 360.0
        else:
            # Start at a free column after a used one, so that no free run wraps around.
            start = int(free[np.flatnonzero(used[(free - 1) % len(phi)])[0]])
            order = np.roll(np.arange(len(phi)), -start)
            runs = np.split(order, np.flatnonzero(np.diff(used[order].astype(int)) != 0) + 1)
            widest = max((r for r in runs if not used[r[0]]), key=len)
            first, last = (int(widest[-1]) + 1) % len(phi), (int(widest[0]) - 1) % len(phi)
            lo = float(units.rad_to_deg(phi[first] - 0.5 * dphi)) % 360.0
            hi = float(units.rad_to_deg(phi[last] + 0.5 * dphi)) % 360.0 or 360.0
        # Extents to 0.01 mm and 0.01° (the cells are 5 mm and 1°).
        regions.append(
            {
                "area_m2": float(np.sum(cell[rows, cols])),
                "s_mm": [
                    round(max(float(units.m_to_mm(s[rows.min()] - 0.5 * ds)), 0.0), 2),
                    round(float(units.m_to_mm(s[rows.max()] + 0.5 * ds)), 2),
                ],
                "phi_deg": [round(lo, 2), round(hi, 2)],
            }
        )
    regions.sort(key=lambda r: -float(r["area_m2"]))
    total = float(np.sum(cell))
    area = float(np.sum(cell[gap]))
    return {
        "target_uncovered_area_m2": area,
        "target_uncovered_area_pct": 100.0 * area / total if total > 0 else 0.0,
        "target_uncovered_regions": regions[:MAX_REGIONS],
        "target_uncovered_region_count": len(regions),
    }


def _metrics(res: CoverageResult, target: TargetMap | None) -> dict[str, Any]:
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
        **removal_metrics(res, target),
        # the wall: the shell's (each pass's the same), the Hertz contact's across the passes
        "shell_modes_hz": per[0]["shell_modes_hz"],
        "shell_modes_waves": per[0]["shell_modes_waves"],
        "contact_radius_mm": _median_of([pm["contact_radius_mm"] for pm in per]),
        "peak_pressure_MPa": _max_of([pm["peak_pressure_MPa"] for pm in per]),
        "faults": faults,
        "seed": res.scenario.seed,
        "version": __version__,
    }
