"""Dwell planning for the spiral: the pitch along the meridian and the contact force along the
path such that the predicted removal matches a target map.

What can shape the removal. A sliding pad's pass removes k_p·∫p dx across its line, whatever
its speed (:mod:`polishbot.sim.coverage.removal`): the feed and the rotation speed set only the time and
the path, and the dwell *time* of computer-controlled optical surfacing, which shapes the
removal of a tool whose sliding speed is its own (a spinning bonnet), has no hold on it. Two
things do: how densely the path covers the surface, the helix's pitch p(s) (depth ∝ 1/p), and
how hard the tool presses, the force set point F(t) (depth ∝ F). The pitch follows the target's
mean around each parallel, D̄(s): p(s) = k_p·F_d/D̄(s), within [``PITCH_MIN_FRACTION``·a, a/2]
(a the track's half width; above a/2 the turns no longer join evenly). The force carries the
rest, its variation with φ and what the pitch's bounds leave, within F_d·(1 ± m), m the
``[coverage] force_modulation``.

The force is solved by a multiplicative iteration of the Richardson–Lucy / RIFTA kind:
F ← clip(F · T/R) at each sample's place, T the target and R the removal predicted by sweeping
the tool's influence function along the planned path at the current force, on a coarse grid
(10 mm × 4°) and averaged over one pitch along s: the helix's ripple is no error the force can
mend (it is the pitch's, reported by the job's metrics on the map's grid). It keeps the force
within its bounds and positive, and converges in a few iterations for smooth targets. Where
the bounds bind, the target is out of reach: the plan says where, and by how much (the
prediction on the map's grid, averaged over a pitch), and the job's metrics measure the
achieved error; nothing is clipped silently.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from polishbot import units
from polishbot.errors import ParameterError
from polishbot.planning import Path
from polishbot.planning.spiral import SpiralPlan, Table
from polishbot.sim.coverage.removal import RemovalGrid, footprint_segments, swept_depth
from polishbot.sim.coverage.target import TargetMap
from polishbot.sim.job.scenario import Scenario
from polishbot.sim.job.wall import contact_on_wall
from polishbot.sim.plant.contact import hertz_footprints

__all__ = ["DwellPlan", "plan_dwell", "track_half_width"]

Array = npt.NDArray[np.float64]
#: The smallest pitch the planner uses, as a fraction of the track's half width.
PITCH_MIN_FRACTION = 0.1
#: The solver's cells [m, rad] and its iterations.
COARSE_DS, COARSE_DPHI = 0.01, math.radians(4.0)
ITERATIONS = 8
#: A cell more than this off its target (fraction) is out of reach in the plan's report.
REACH_TOL = 0.05


@dataclass(frozen=True)
class DwellPlan:
    """The spiral planned to a target: its plan, the force set point per sample [N], the
    pitch's nodes (s [m], p [m]), the predicted depth and the target on ``grid`` [m], and where
    the limits leave the target out of reach (``unreached``: area share [%], the worst cell's
    s [mm], φ [deg] and error [% of the mean target])."""

    spiral: SpiralPlan
    force: Array
    pitch_s: Array
    pitch: Array
    grid: RemovalGrid
    predicted: Array
    target: Array
    unreached: dict[str, Any]


def _sample_map(grid: RemovalGrid, values: Array, s: Array, phi: Array) -> Array:
    """Return ``values`` on ``grid`` at the points (s, φ), bilinear, periodic in φ."""
    n_phi = len(grid.phi)
    dphi = 2.0 * math.pi / n_phi
    u = np.clip(np.interp(s, grid.s, np.arange(len(grid.s), dtype=np.float64)), 0, len(grid.s) - 1)
    i0 = np.floor(u).astype(int)
    i1 = np.minimum(i0 + 1, len(grid.s) - 1)
    fu = u - i0
    v = np.remainder(phi, 2.0 * math.pi) / dphi - 0.5
    j0 = np.floor(v).astype(int)
    fv = v - j0
    j0 %= n_phi
    j1 = (j0 + 1) % n_phi
    top = values[i0, j0] * (1 - fv) + values[i0, j1] * fv
    bottom = values[i1, j0] * (1 - fv) + values[i1, j1] * fv
    return np.asarray(top * (1 - fu) + bottom * fu, dtype=np.float64)


def _smooth_s(values: Array, window: int) -> Array:
    """Return ``values`` averaged along s (axis 0) over ``window`` cells, centred, ends held."""
    if window <= 1:
        return values
    kernel = np.ones(window) / window
    left = (window - 1) // 2
    padded = np.pad(values, ((left, window - 1 - left), (0, 0)), mode="edge")
    out = np.apply_along_axis(lambda col: np.convolve(col, kernel, mode="valid"), 0, padded)
    return np.asarray(out, dtype=np.float64)


def _predict(
    grid: RemovalGrid, plan: SpiralPlan, force: Array, rho: Array, a: float, kp: float, seg: float
) -> Array:
    """Return the depth [m] the planned path removes at the force per sample (a sliding pad:
    |v_rel| the footprint's speed over the surface)."""
    step = np.hypot(np.diff(plan.s), 0.5 * (rho[1:] + rho[:-1]) * np.diff(plan.phi))
    work = np.concatenate([0.5 * (force[1:] + force[:-1]) * step, [0.0]])
    return swept_depth(grid, *footprint_segments(plan.s, plan.phi, work, seg, rho), a, kp)


def track_half_width(scenario: Scenario, force: float) -> float:
    """Return the track's half width a the spiral is planned on [m] under the contact force
    ``force`` [N]: with the ``hertz`` contact law, the Hertz contact's radius of the tool's sphere
    on a flat wall (the narrowest contact a concave inner wall gives: its curvatures widen it),
    so that the plan and the removal follow the same contact; else half
    ``[coverage] footprint_width_m``."""
    if scenario.contact.law == "hertz":
        curv = 1.0 / scenario.robot.r
        radius, _ = hertz_footprints(contact_on_wall(scenario), max(force, 0.0), curv, curv)
        return float(radius)
    return 0.5 * scenario.coverage.footprint_width_m


def plan_dwell(
    scenario: Scenario,
    path: Path,
    target: TargetMap,
    rho_of: Callable[[float], float],
    plan_for: Callable[[Callable[[float], float]], SpiralPlan],
    grid: RemovalGrid,
    pitch: Callable[[float], float] | None = None,
) -> DwellPlan:
    """Return the spiral planned to ``target`` (see the module).

    ``rho_of(s)`` is the meridian's ρ [m]; ``plan_for(pitch)`` plans the spiral for a pitch
    function of s; ``grid`` is the removal map's (the fine grid); ``pitch(s)`` [m], if given,
    replaces the pitch from the target (the force alone is solved). Raises
    :class:`ParameterError` if the force's range reaches the supervisor's force limit.
    """
    cov, fd = scenario.coverage, scenario.control.desired_force_N
    f_lo, f_hi = fd * (1.0 - cov.force_modulation), fd * (1.0 + cov.force_modulation)
    kp, a = scenario.tool.preston_m2_N, track_half_width(scenario, f_lo)
    sv = scenario.supervisor
    f_max = sv.force_max_N if sv.force_max_N is not None else 2.0 * fd
    if sv.enabled and f_hi >= f_max:
        raise ParameterError(
            "coverage.force_modulation",
            cov.force_modulation,
            f"the force would reach {f_hi:g} N, at the supervisor's force_max_N {f_max:g} N",
        )
    rho_at = rho_of.at if isinstance(rho_of, Table) else lambda s: np.array([rho_of(x) for x in s])
    coarse = RemovalGrid.regular(path.length, rho_at, COARSE_DS, COARSE_DPHI)
    t_coarse = target.on(coarse)
    # The pitch from the target's mean around each parallel, averaged over the track's width (so
    # that the ripple of a helix, or noise in a measured map, does not set it).
    # In the pole caps (not judged) the pitch is held at the nearest row's outside them.
    half = max(1, round(a / COARSE_DS))
    kernel = np.ones(2 * half + 1) / (2 * half + 1)
    outside = np.flatnonzero(coarse.rho >= a)
    rows = t_coarse.mean(axis=1)
    if outside.size:
        rows = np.interp(np.arange(len(rows)), outside, rows[outside])
    mean_s = np.maximum(np.convolve(np.pad(rows, half, mode="edge"), kernel, mode="valid"), 1e-300)
    s_nodes = coarse.s.copy()
    if pitch is None:
        pitch_nodes = np.clip(kp * fd / mean_s, PITCH_MIN_FRACTION * a, 0.5 * a)
    else:
        pitch_nodes = np.array([pitch(float(x)) for x in s_nodes])

    plan = plan_for(Table(s_nodes, pitch_nodes))
    rho = np.abs(rho_at(plan.s))
    force = np.full(len(plan.t), fd)
    # The helix's ripple (period p along s) is no error the force can mend: the prediction is
    # averaged over one pitch along s before it is compared.
    window = max(1, round(float(np.max(pitch_nodes)) / COARSE_DS))
    caps = coarse.rho < a
    for _ in range(ITERATIONS):
        pred = _smooth_s(_predict(coarse, plan, force, rho, a, kp, 0.005), window)
        ratio = np.where(pred > 0.0, t_coarse / np.maximum(pred, 1e-300), 1.0)
        ratio[caps] = 1.0
        force = np.clip(force * _sample_map(coarse, ratio, plan.s, plan.phi), f_lo, f_hi)
    t_fine = target.on(grid)
    pred = _predict(grid, plan, force, rho, a, kp, 0.0025)
    fine_window = max(1, round(float(np.max(pitch_nodes)) / float(grid.s[1] - grid.s[0])))
    reach = _unreached(grid, _smooth_s(pred, fine_window), t_fine, a)
    return DwellPlan(plan, force, s_nodes, pitch_nodes, grid, pred, t_fine, reach)


def _unreached(grid: RemovalGrid, pred: Array, target: Array, a: float) -> dict[str, Any]:
    """Return where the predicted depth misses the target by more than ``REACH_TOL`` of its
    mean, outside the pole caps: the share of the area [%] and the worst cell."""
    keep = grid.rho >= a
    area = np.broadcast_to(grid.rho[:, None], pred.shape)
    mean = float(np.sum((target * area)[keep]) / np.sum(area[keep])) if keep.any() else 1.0
    err = (pred - target) / max(mean, 1e-300)
    err[~keep] = 0.0
    off = np.abs(err) > REACH_TOL
    worst = np.unravel_index(int(np.argmax(np.abs(err))), err.shape)
    return {
        "area_pct": 100.0 * float(np.sum(area[off]) / np.sum(area[keep])) if keep.any() else 0.0,
        "worst_s_mm": float(units.m_to_mm(grid.s[worst[0]])),
        "worst_phi_deg": float(units.rad_to_deg(grid.phi[worst[1]])),
        "worst_error_pct": 100.0 * float(err[worst]),
    }
