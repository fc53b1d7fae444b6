"""The estimator's compiled refit held against its numpy reference (``_LocalFit.fit_ranges``):
the same fit to round-off on windows of seeded scans of flat, curved and cubic walls, cold and
warm, with and without an angle to start from, at every order; the same scan estimate by
estimate; and the same refusals of bad queries."""

from __future__ import annotations

import math

import numpy as np
import pytest

from polishbot.environment import Surface
from polishbot.errors import ParameterError
from polishbot.geometry import CircularArc, Line
from polishbot.geometry import Path as GPath
from polishbot.sensing import (
    ArrayPose,
    EstimatorConfig,
    RangefinderArray,
    ScanConfig,
    SensorSpec,
    WallEstimator,
    scan_surface,
)
from polishbot.sensing.array import Reading
from polishbot.sensing.estimator import _LocalFit

FLAT = Surface.from_path(GPath((Line((0.0, 0.3), (0.4, 0.3)),)))
ARC = Surface.from_path(GPath((CircularArc((0.2, 0.0), 0.3, math.pi * 0.7, -0.4 * math.pi),)))
CUBIC = Surface.from_function(lambda s: np.column_stack([s, 0.3 + 20.0 * (s - 0.3) ** 3]), 0.6)
WALLS = {"flat": FLAT, "arc": ARC, "cubic": CUBIC}
CONFIGS = {
    "default": EstimatorConfig(noise_std=5e-4),
    "no cubic": EstimatorConfig(noise_std=5e-4, cubic=False),
    "line": EstimatorConfig(noise_std=5e-4, quadratic=False),
}


def _windows(wall: Surface, cfg: EstimatorConfig, seed: int) -> list[tuple[WallEstimator, np.ndarray]]:
    """The reference estimator's state at several times of a sweep along the wall, each with the
    focus of its next refit."""
    array = RangefinderArray(wall, sensors=SensorSpec(noise_std=5e-4, spike=0.02), seed=seed)
    est = WallEstimator(cfg, initial_gamma=0.0, compiled=False)
    out = []
    for k in range(2400):
        t = k * 1e-3
        est.update(array.step(t, ArrayPose(joint_x=0.02 + 0.1 * t)), t)
        query = (0.17 + 0.1 * t, 0.1)
        est.estimate(query, (0.0, 1.0))
        if k % 400 == 399:
            focus = est._focus(np.array(query), np.array([0.0, 1.0]))
            assert focus is not None
            out.append((est, focus))
            est = _copy(est)
    return out


def _copy(est: WallEstimator) -> WallEstimator:
    """A copy whose buffer and fit the scan goes on with (the captured one stays as it was)."""
    import copy

    return copy.deepcopy(est)


def _assert_same_fit(ref: _LocalFit | None, ours: _LocalFit | None) -> None:
    assert (ref is None) == (ours is None)
    if ref is None or ours is None:
        return
    assert ours.angle == pytest.approx(ref.angle, abs=1e-14)
    np.testing.assert_allclose(ours.coef, ref.coef, rtol=1e-9, atol=1e-13)
    np.testing.assert_allclose(ours.cov, ref.cov, rtol=1e-7, atol=1e-20)
    assert ours.sigma == pytest.approx(ref.sigma, rel=1e-12)
    assert ours.n == ref.n
    assert (ours.u_lo, ours.u_hi) == pytest.approx((ref.u_lo, ref.u_hi), abs=1e-12)
    np.testing.assert_allclose(ours.echoes[0], ref.echoes[0], rtol=0, atol=1e-12)
    np.testing.assert_allclose(ours.echoes[1], ref.echoes[1], rtol=0, atol=1e-12)
    assert np.array_equal(np.isnan(ours.echoes[0]), np.isnan(ref.echoes[0]))


@pytest.mark.parametrize("cfg_name", list(CONFIGS))
@pytest.mark.parametrize("wall_name", list(WALLS))
def test_the_compiled_refit_is_the_reference_to_round_off(wall_name: str, cfg_name: str) -> None:
    cfg = CONFIGS[cfg_name]
    orders = set()
    for est, focus in _windows(WALLS[wall_name], cfg, seed=3):
        around = np.flatnonzero(np.hypot(*(est.points - focus).T) < 2.0 * cfg.bandwidth)
        data = (est.faces[around], est.axes[around], est.ranges[around], est.points[around], focus, cfg)
        assert est.model is not None
        angle = float(est.model.gamma_at(focus[None], cfg.bandwidth)[0])
        for start, init in ((angle, est.model), (angle, None), (None, None)):
            ref = _LocalFit.fit_ranges(*data, start, est.half_angle, init)
            ours = _LocalFit.fit_ranges_compiled(*data, start, est.half_angle, init)
            _assert_same_fit(ref, ours)
            if ref is not None:
                orders.add(int(np.count_nonzero(ref.coef[2:])))
    if cfg_name == "line":
        assert orders == {0}
    elif wall_name == "cubic" and cfg_name == "default":
        assert 2 in orders  # the cubic term was fitted


def test_too_few_readings_is_no_fit_either_way() -> None:
    cfg = EstimatorConfig()
    faces = np.array([[0.1, 0.1], [0.11, 0.1]])
    axes = np.array([[0.0, 1.0], [0.0, 1.0]])
    ranges = np.array([0.2, 0.2])
    points = faces + ranges[:, None] * axes
    focus = np.array([0.105, 0.3])
    for angle in (0.0, None):
        assert _LocalFit.fit_ranges(faces, axes, ranges, points, focus, cfg, angle, 0.14) is None
        assert _LocalFit.fit_ranges_compiled(faces, axes, ranges, points, focus, cfg, angle, 0.14) is None


@pytest.mark.parametrize("wall_name", ["flat", "arc"])
def test_a_scan_is_the_same_estimate_for_estimate(wall_name: str) -> None:
    spec = SensorSpec(noise_std=0.001)
    cfg = ScanConfig(standoff=0.12, speed=0.1, eval_every=10)
    ref = scan_surface(WALLS[wall_name], spec, config=cfg, seed=2, compiled=False)
    ours = scan_surface(WALLS[wall_name], spec, config=cfg, seed=2)
    assert np.array_equal(ours.valid, ref.valid) and ours.faults == ref.faults
    np.testing.assert_allclose(ours.est_gamma, ref.est_gamma, rtol=0, atol=1e-10)
    np.testing.assert_allclose(ours.sigma_gamma, ref.sigma_gamma, rtol=1e-6)


@pytest.mark.parametrize("compiled", [True, False])
@pytest.mark.parametrize(
    ("origin", "direction", "key"),
    [
        ((math.nan, 0.0), (0.0, 1.0), "origin"),
        ((0.1, math.inf), (0.0, 1.0), "origin"),
        ((0.1, 0.0), (0.0, 0.0), "direction"),
        ((0.1, 0.0), (math.nan, 1.0), "direction"),
        ((0.1, 0.0), (math.inf, 1.0), "direction"),
    ],
)
def test_a_bad_query_is_refused_before_any_fit(
    compiled: bool, origin: tuple[float, float], direction: tuple[float, float], key: str
) -> None:
    est = WallEstimator(initial_gamma=0.0, compiled=compiled)
    array = RangefinderArray(FLAT, sensors=SensorSpec(noise_std=5e-4), seed=0)
    for k in range(300):
        est.update(array.step(k * 1e-3, ArrayPose(joint_x=0.1)), k * 1e-3)
    with pytest.raises(ParameterError) as info:
        est.estimate(origin, direction)
    err = info.value
    assert (err.field, err.value) == (key, origin if key == "origin" else direction)
    assert str(err).endswith("must be finite, and the direction not zero")
    assert est.model is None  # refused before the refit it was due


@pytest.mark.parametrize("compiled", [True, False])
@pytest.mark.parametrize(
    ("reading", "t", "half_angle", "key"),
    [
        (Reading(0, 0.0, (math.nan, 0.1), (0.0, 1.0), 0.2, "ok"), 0.0, None, "reading"),
        (Reading(0, 0.0, (0.1, 0.1), (0.0, math.inf), 0.2, "ok"), 0.0, None, "reading"),
        (Reading(0, math.nan, (0.1, 0.1), (0.0, 1.0), 0.2, "ok"), 0.0, None, "reading"),
        (Reading(0, 0.0, (0.1, 0.1), (0.0, 1.0), 0.2, "ok"), math.nan, None, "t"),
        (Reading(0, 0.0, (0.1, 0.1), (0.0, 1.0), 0.2, "ok"), 0.0, math.nan, "half_angle"),
        (Reading(0, 0.0, (0.1, 0.1), (0.0, 1.0), 0.2, "ok"), 0.0, 2.0, "half_angle"),
        (Reading(0, 0.0, (0.1, 0.1), (0.0, 1.0), 0.2, "ok"), 0.0, 0.0, "half_angle"),
        (Reading(0, 0.0, (0.1, 0.1), (0.0, 1.0), 0.2, "ok"), 0.0, 0.5 * math.pi, "half_angle"),
        (Reading(0, 0.0, (0.1, 0.1), (math.inf, 1.0), 0.2, "ok"), 0.0, None, "reading"),
        (Reading(0, 0.0, (0.1, math.nan), (0.0, 1.0), 0.2, "ok"), 0.0, None, "reading"),
    ],
)
def test_a_bad_reading_is_refused_before_it_enters_the_window(
    compiled: bool, reading: Reading, t: float, half_angle: float | None, key: str
) -> None:
    est = WallEstimator(compiled=compiled)
    with pytest.raises(ParameterError) as info:
        est.update([reading], t, half_angle)
    err = info.value
    rule = {
        "reading": "an echo's face, axis and time must be finite (a fault of the array)",
        "t": "must be finite",
        "half_angle": "must be in (0, π/2) rad",
    }[key]
    assert err.field == key and str(err).endswith(rule)
    assert err.value is {"reading": reading, "t": t, "half_angle": half_angle}[key]
    assert len(est.ranges) == 0 and est.half_angle == math.radians(8.0)


def test_a_half_angle_inside_its_range_is_taken() -> None:
    est = WallEstimator()
    est.update([Reading(0, 0.0, (0.1, 0.1), (0.0, 1.0), 0.2, "ok")], 0.0, 1.5)
    assert est.half_angle == 1.5 and len(est.ranges) == 1
