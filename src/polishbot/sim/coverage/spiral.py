"""Full coverage by the spiral: the deputy body turns the shell while the arm feeds along the
meridian, in one closed-loop pass, the tool drawing a helix of constant pitch on the surface.

The plan (:mod:`polishbot.planning.spiral`): constant surface speed ρ·φ̇ = v_c
(``[coverage] surface_speed_m_s``), capped at the deputy body's rate ω_max near the poles, with
its acceleration and jerk; the feed geared to the rotation, ṡ = p·φ̇/2π.

The pitch p sets the depth. One turn of a sliding pad removes k_p·(3F/(4a))·(1 − w²/a²) at w off
its line whatever its speed (:mod:`polishbot.sim.coverage.removal`), so the turns p apart remove on
average k_p·F_d/p: a uniform target of depth D takes p = k_p·F_d/D. The speed sets only the
time, the rotation and the feed only the path. The turns join evenly when p is well below the
track's half width a: the ripple of the summed profiles is 4 % at p = a/3, 9 % at p = a/2
(min/max of Σ_k 1 − ((w − kp)/a)²).

The loop (:func:`polishbot.sim.job.run_pass`): the arm's pass along the meridian with the
:class:`~polishbot.sim.loop.blocks.DeputyBlock` in it, the shell's rate entering the contact's
sliding (ρ·φ̇ out of the arm's plane) and the tool's friction loading the deputy body's motor
with about μ·F_n·ρ. The real wall is the drawing with the scenario's deviations, the same on
every meridian (rings, not spots), moved in the arm's plane by the shell's runout on the
turning deputy body, Δy = e·cos(φ + φ_e) (``[coverage] runout_m``, ``runout_phase_rad``): the
force loop, the contact and the sensors see it move.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import replace

import numpy as np

from polishbot import units
from polishbot.environment import Surface
from polishbot.errors import ParameterError
from polishbot.planning import Path
from polishbot.planning.spiral import SpiralLimits, SpiralPlan, Table, plan_spiral, spiral_samples
from polishbot.sim.coverage.dwell import DwellPlan, plan_dwell, track_half_width
from polishbot.sim.coverage.removal import RemovalGrid
from polishbot.sim.coverage.result import CoverageResult, coverage_result
from polishbot.sim.coverage.target import MAP_DPHI, MAP_DS, TargetMap
from polishbot.sim.job.job import drawing_path, run_pass
from polishbot.sim.job.scenario import Scenario
from polishbot.sim.loop.blocks.deputy import DeputyBlock
from polishbot.sim.loop.log import DEPUTY_LOG as DL

__all__ = ["check_spiral_size", "plan_coverage_spiral", "run_spiral", "spiral_pitch"]


def _rho_of(path: Path) -> Table:
    """Return ρ(s) [m] of the drawing's meridian, interpolated on a 1 mm grid."""
    s = np.linspace(0.0, path.length, max(2, math.ceil(path.length / 0.001) + 1))
    return Table(s, np.abs(path.point(s)[:, 1]))


def spiral_pitch(scenario: Scenario, target: TargetMap | None) -> float:
    """Return the helix's pitch [m]: ``[coverage] pitch_m``, or the pitch k_p·F_d/D that removes
    the uniform target's depth D (for a map: at its mean depth, the least force of the dwell
    plan's range). Raises :class:`ParameterError` if the pitch is wider than the track
    (:func:`~polishbot.sim.coverage.dwell.track_half_width`'s twice): a given ``pitch_m``, or a
    target that asks for less than one turn per track width removes."""
    cov = scenario.coverage
    fd, kp = scenario.control.desired_force_N, scenario.tool.preston_m2_N
    if target is not None and target.source != "uniform":
        fd *= 1.0 - cov.force_modulation
    width = 2.0 * track_half_width(scenario, fd)
    track = (
        f"the Hertz contact's, {width:.4g} m"
        if scenario.contact.law == "hertz"
        else f"footprint_width_m, {cov.footprint_width_m:g} m"
    )
    if cov.pitch_m is not None:
        if cov.pitch_m > width:
            raise ParameterError(
                "coverage.pitch_m", cov.pitch_m, f"must be at most the track's width ({track} at {fd:g} N)"
            )
        return cov.pitch_m
    assert target is not None
    depth = target.mean_depth
    pitch = kp * fd / depth
    if pitch > width:
        key = "coverage.target_depth_um" if cov.target == "uniform" else "coverage.target"
        shallowest = units.m_to_um(kp * fd / width)
        raise ParameterError(
            key,
            f"{units.m_to_um(depth):.4g} µm",
            f"is shallower than the spiral can remove evenly: one turn per track width "
            f"({track}) at {fd:g} N removes {shallowest:.4g} µm "
            f"(k_p = {kp:g} m²/N); lower the force or ask for more",
        )
    return pitch


def _limits(scenario: Scenario) -> SpiralLimits:
    """Return the spiral's limits: the deputy body's, the feed within the arm's ``[planning]``."""
    d, pl = scenario.deputy, scenario.planning
    return SpiralLimits(
        d.speed_max_rad_s, d.accel_max_rad_s2, d.jerk_max_rad_s3,
        feed=max(pl.feed_curved_m_s, pl.feed_straight_m_s), feed_accel=pl.amax_m_s2, feed_jerk=pl.jmax_m_s3,
    )  # fmt: skip


def plan_coverage_spiral(
    scenario: Scenario, path: Path, pitch: float | Callable[[float], float]
) -> SpiralPlan:
    """Return the spiral over the whole meridian ``path`` at the scenario's surface speed and the
    deputy body's limits, the feed within the arm's ``[planning]`` limits; ``pitch`` [m] is a
    constant or a function of s."""
    limits = _limits(scenario)
    rho = _rho_of(path)
    pitch_of = pitch if callable(pitch) else Table.constant(pitch)
    try:
        return plan_spiral(
            path.length, rho, pitch_of, scenario.coverage.surface_speed_m_s, limits,
            scenario.simulation.control_period_s,
        )  # fmt: skip
    except ParameterError as exc:
        raise _as_coverage_key(scenario, exc) from None


def check_spiral_size(scenario: Scenario, path: Path, target: TargetMap | None) -> None:
    """Raise :class:`ParameterError` (naming the ``[coverage]`` key) before any work if the
    spiral over ``path`` at its pitch (:func:`spiral_pitch`) would be longer than the loop's
    log holds (:func:`polishbot.planning.spiral.spiral_samples`)."""
    cov, limits = scenario.coverage, _limits(scenario)
    pitch = Table.constant(spiral_pitch(scenario, target))
    try:
        spiral_samples(
            path.length,
            _rho_of(path),
            pitch,
            cov.surface_speed_m_s,
            limits,
            scenario.simulation.control_period_s,
        )
    except ParameterError as exc:
        raise _as_coverage_key(scenario, exc) from None


def _as_coverage_key(scenario: Scenario, exc: ParameterError) -> ParameterError:
    """Return the planner's error named by the ``[coverage]`` key that set the pitch: the pitch
    given, or the target's depth (its value, and the pitch it asks for, in the rule)."""
    cov = scenario.coverage
    if cov.pitch_m is not None:
        return ParameterError("coverage.pitch_m", exc.value, exc.rule)
    rule = f"asks for a pitch of {exc.value}: {exc.rule}" if exc.field == "pitch" else exc.rule
    if cov.target == "uniform":
        return ParameterError("coverage.target_depth_um", f"{cov.target_depth_um:g} µm", rule)
    return ParameterError("coverage.target", cov.target, rule)


def run_spiral(
    scenario: Scenario,
    actual_surface: Surface | None = None,
    progress: Callable[[int, int], None] | None = None,
    drawing: Path | None = None,
    target: TargetMap | None = None,
) -> CoverageResult:
    """Return the spiral's full coverage (see the module): one pass, its removal map, metrics."""
    path = drawing_path(scenario, drawing)
    pitch = spiral_pitch(scenario, target)
    dwell: DwellPlan | None = None
    if target is not None and target.source != "uniform":
        rho = _rho_of(path)
        grid = RemovalGrid.regular(path.length, rho.at, MAP_DS, MAP_DPHI)
        dwell = plan_dwell(
            scenario, path, target, rho, lambda p: plan_coverage_spiral(scenario, path, p), grid
        )
        plan = dwell.spiral
    else:
        plan = plan_coverage_spiral(scenario, path, pitch)
    settle = scenario.simulation.settle_s
    traj = plan.trajectory(path, hold=settle)
    n_hold = len(traj.t) - len(plan.t)
    pad = [0.0] * n_hold
    profile = None
    if dwell is not None:
        profile = dwell.force.tolist() + [float(dwell.force[-1])] * n_hold
    deputy = DeputyBlock(
        scenario.deputy,
        plan.phi.tolist() + [float(plan.phi[-1])] * n_hold,
        plan.rate.tolist() + pad,
        plan.accel.tolist() + pad,
        scenario.simulation.control_period_s,
        scenario.coverage.runout_m,
        scenario.coverage.runout_phase_rad,
    )
    job = run_pass(scenario, path, traj, actual_surface, progress, deputy=deputy, force_profile=profile)
    result = coverage_result(
        scenario, (job,), np.zeros(1), np.zeros(1), (), 0.0, target, spiral=plan, dwell=dwell
    )  # fmt: skip
    dep = job.log.deputy
    assert dep is not None
    pol = job.log.polishing
    m = {
        **result.metrics,
        "strategy": "spiral",
        "spiral_pitch_mm": units.m_to_mm(pitch),
        "spiral_turns": plan.turns,
        "surface_speed_m_s": float(np.max(plan.surface_speed)),
        "deputy_torque_peak_N_m": float(np.max(np.abs(dep[:, DL.torque]))),
        "deputy_torque_max_N_m": scenario.deputy.torque_max_N_m,
        "deputy_load_peak_N_m": float(np.max(np.abs(dep[:, DL.load]))),
        "deputy_saturated_s": float(np.sum(dep[:, DL.saturated]) * scenario.simulation.control_period_s),
        "deputy_tracking_error_max_rad": float(
            np.max(np.abs(dep[pol, DL.phi] - dep[pol, DL.phi_ref]), initial=0.0)
        ),
    }
    if dwell is not None:
        m["spiral_pitch_mm"] = [
            float(units.m_to_mm(dwell.pitch.min())),
            float(units.m_to_mm(dwell.pitch.max())),
        ]
        m["dwell_force_N"] = [float(dwell.force.min()), float(dwell.force.max())]
        m["dwell_unreached"] = dwell.unreached
    return replace(result, metrics=m)
