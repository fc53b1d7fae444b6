"""The dwell plan: a synthetic target the plan can reach exactly (the removal of a known force
pattern along a spiral) is reached to 1 %; a smooth target varying by ±25 % in s and φ to 5 %;
its limits are kept and what they leave out of reach is reported."""

from __future__ import annotations

import numpy as np
import pytest

from polishbot.errors import ParameterError
from polishbot.planning import shell_inner_wall_path
from polishbot.sim.coverage.dwell import _predict, plan_dwell
from polishbot.sim.coverage.removal import RemovalGrid
from polishbot.sim.coverage.spiral import _rho_of, plan_coverage_spiral
from polishbot.sim.coverage.target import MAP_DPHI, MAP_DS, TargetMap
from polishbot.sim.job.scenario import Scenario, embedded_scenario_text

FULL = Scenario.from_toml_text(embedded_scenario_text("full-coverage"))
SC = FULL.model_copy(
    update={
        "coverage": FULL.coverage.replace(target="map.csv", target_depth_um=None),
        "shell": FULL.shell.replace(radius_m=0.12, cylinder_length_m=0.05, x0_m=0.6),
    }
)
PATH = shell_inner_wall_path(0.12, 0.05, None, 0.6)
RHO = _rho_of(PATH)
GRID = RemovalGrid.regular(PATH.length, lambda s: np.array([RHO(x) for x in s]), MAP_DS, MAP_DPHI)
A = 0.03


def _error(pred: np.ndarray, target: np.ndarray) -> tuple[float, float]:
    keep = GRID.rho >= A
    area = np.broadcast_to(GRID.rho[:, None], pred.shape)[keep]
    err = (pred - target)[keep] / float(np.sum(target[keep] * area) / np.sum(area))
    return 100 * float(np.sqrt(np.sum(err**2 * area) / np.sum(area))), 100 * float(np.abs(err).max())


def _plan(sc: Scenario, target: TargetMap, pitch=None):  # type: ignore[no-untyped-def]
    return plan_dwell(sc, PATH, target, RHO, lambda p: plan_coverage_spiral(sc, PATH, p), GRID, pitch)


def test_a_target_the_plan_can_reach_is_reached() -> None:
    """The target is the removal of a spiral at p = 10 mm under F = 20·(1 + 0.2 sin φ) N (the
    forward model): on that helix the plan finds a force that removes it to 1 % RMS and 4 % at
    most, within the force's bounds."""
    plan = plan_coverage_spiral(SC, PATH, 0.01)
    rho = np.abs(np.array([RHO(x) for x in plan.s]))
    force = 20.0 * (1.0 + 0.2 * np.sin(plan.phi))
    known = _predict(GRID, plan, force, rho, A, SC.tool.preston_m2_N, 0.0025)
    target = TargetMap(GRID.s, GRID.phi, known, "synthetic")
    dwell = _plan(SC, target, lambda s: 0.01)
    rms, worst = _error(dwell.predicted, target.on(GRID))
    assert rms <= 1.0 and worst <= 4.0
    assert dwell.force.min() >= 10.0 - 1e-9 and dwell.force.max() <= 30.0 + 1e-9
    assert dwell.unreached["area_pct"] == 0.0


def test_a_smooth_target_of_25_percent_in_s_and_phi_is_met_to_5_percent() -> None:
    s = np.linspace(0.0, PATH.length, 41)
    phi = np.radians(np.arange(0.0, 360.0, 10.0))
    depth = 0.2e-6 * (1 + 0.125 * np.cos(4 * np.pi * s / PATH.length)[:, None] + 0.125 * np.sin(phi)[None, :])
    dwell = _plan(SC, TargetMap(s, phi, depth, "map.csv"))
    rms, _ = _error(dwell.predicted, dwell.target)
    assert rms <= 5.0
    assert dwell.pitch.max() <= 0.5 * A + 1e-12


def test_the_pitch_follows_the_targets_mean_around_each_parallel() -> None:
    """A target deeper toward the far pole: p(s) = k_p·F_d / D̄(s) within 2 % on the cylinder."""
    s = np.linspace(0.0, PATH.length, 41)
    phi = np.radians(np.arange(0.0, 360.0, 30.0))
    mean = 0.2e-6 * (1.0 + 0.3 * s / PATH.length)
    dwell = _plan(SC, TargetMap(s, phi, np.repeat(mean[:, None], len(phi), axis=1), "map.csv"))
    mid = np.abs(dwell.pitch_s - 0.5 * PATH.length) < 0.02
    expected = SC.tool.preston_m2_N * 20.0 / np.interp(dwell.pitch_s[mid], s, mean)
    np.testing.assert_allclose(dwell.pitch[mid], expected, rtol=0.02)


def test_what_the_force_range_cannot_reach_is_reported_where_and_by_how_much() -> None:
    """±80 % around the mean with the force allowed only ±10 %: the plan reports the share of the
    area out of reach and its worst cell (the error of the prediction there), not a success."""
    s = np.linspace(0.0, PATH.length, 21)
    phi = np.radians(np.arange(0.0, 360.0, 30.0))
    depth = 0.2e-6 * (1 + 0.8 * np.sin(phi)[None, :] * np.ones((len(s), 1)))
    sc = SC.model_copy(update={"coverage": SC.coverage.replace(force_modulation=0.1)})
    dwell = _plan(sc, TargetMap(s, phi, depth, "map.csv"))
    out = dwell.unreached
    assert out["area_pct"] > 10.0
    assert abs(out["worst_error_pct"]) > 20.0
    assert 0.0 <= out["worst_phi_deg"] < 360.0 and 0.0 <= out["worst_s_mm"] <= PATH.length * 1e3
    assert dwell.force.min() >= 18.0 - 1e-9 and dwell.force.max() <= 22.0 + 1e-9


def test_a_force_range_up_to_the_supervisors_limit_is_refused() -> None:
    sc = SC.model_copy(update={"coverage": SC.coverage.replace(force_modulation=0.99)})
    sc = sc.model_copy(update={"supervisor": sc.supervisor.replace(force_max_N=35.0)})
    with pytest.raises(ParameterError, match="force_max_N") as err:
        _plan(sc, TargetMap.uniform(2e-7))
    assert err.value.field == "coverage.force_modulation"
