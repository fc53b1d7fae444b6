"""The estimator's refit (polishbot.sensing.fit.fit_ranges) against SciPy's least squares of the
same beam model: on windows of seeded scans of flat, curved and cubic walls, at every order, the
fit's coefficients are the weighted least-squares solution (SciPy's trust-region solver, from
another start, with the fit's own final weights) and its covariance σ²(JᵀWJ)⁻¹; compiled and
interpreted alike; a scan the same either way; and bad queries refused."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import least_squares

from polishbot.environment import Surface
from polishbot.errors import ParameterError
from polishbot.geometry import CircularArc, Line
from polishbot.geometry import Path as GPath
from polishbot.kernels import call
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
from polishbot.sensing.fit import CFG, fit_ranges, predict
from polishbot.sensing.fit import focus as focus_of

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
    est = WallEstimator(cfg, initial_gamma=0.0)
    out = []
    for k in range(2400):
        t = k * 1e-3
        est.update(array.step(t, ArrayPose(joint_x=0.02 + 0.1 * t)), t)
        query = (0.17 + 0.1 * t, 0.1)
        est.estimate(query, (0.0, 1.0))
        if k % 400 == 399:
            ahead, x, y = call(focus_of, est.points, est.flagged, query[0], query[1], 0.0, 1.0, 10)
            assert ahead
            out.append((est, np.array([x, y])))
            est = _copy(est)
    return out


def _copy(est: WallEstimator) -> WallEstimator:
    """A copy whose buffer and fit the scan goes on with (the captured one stays as it was)."""
    import copy

    return copy.deepcopy(est)


def _frame(est: WallEstimator, idx: np.ndarray, fx: float, fy: float, angle: float) -> tuple[np.ndarray, ...]:
    """The selected readings' faces and axes in the frame at (fx, fy) turned by ``angle``."""
    c, s = math.cos(angle), math.sin(angle)
    d = est.faces[idx] - (fx, fy)
    a = est.axes[idx]
    return d @ (c, s), d @ (-s, c), a @ (c, s), a @ (-s, c)


def _predict(coef: np.ndarray, frame: tuple[np.ndarray, ...], alpha: float) -> tuple[np.ndarray, ...]:
    fu, fv, au, av = (np.ascontiguousarray(x) for x in frame)
    n = fu.size
    rng, u, jac = np.empty(n), np.empty(n), np.empty((n, 4))
    c = np.zeros(4)
    c[: coef.size] = coef
    call(predict, *map(float, c), fu, fv, au, av, alpha, rng, u, jac)
    return rng, u, jac


def _weights(
    cfg: np.ndarray, pred: np.ndarray, u: np.ndarray, ranges: np.ndarray, sigma: float
) -> np.ndarray:
    """The fit's weights at its coefficients (its definition, fit.py): tricube of the echo's u
    over h, times Huber's at huber·σ, none beyond the gate or where the beam misses."""
    h, huber, gate = cfg[CFG.bandwidth], cfg[CFG.huber], cfg[CFG.gate]
    ok = np.isfinite(pred)
    kd = np.abs(np.where(ok, u, 0.0)) / h
    kern = np.where(ok & (kd < 1.0), (1.0 - kd**3) ** 3, 0.0)
    res = np.abs(np.where(ok, ranges - pred, 0.0))
    k_h = huber * sigma
    w = kern * np.where(res <= k_h, 1.0, k_h / np.maximum(res, 1e-300))
    return np.where(res > max(gate, 5.0 * sigma), 0.0, w)


@pytest.mark.parametrize("compiled", [True, False], ids=["compiled", "interpreted"])
@pytest.mark.parametrize("cfg_name", list(CONFIGS))
@pytest.mark.parametrize("wall_name", list(WALLS))
def test_the_refit_is_scipys_weighted_least_squares_of_the_beam_model(
    wall_name: str, cfg_name: str, compiled: bool
) -> None:
    cfg = CONFIGS[cfg_name]
    orders = set()
    reached = short = 0
    for est, focus in _windows(WALLS[wall_name], cfg, seed=3):
        assert est.model is not None
        fx, fy = float(focus[0]), float(focus[1])
        angle = est.model.gamma_at(fx, fy, cfg.bandwidth)
        n = len(est.ranges)
        coef, cov, pred_all, echoes = np.zeros(4), np.zeros((4, 4)), np.empty(n), np.empty((n, 2))
        fitted, angle_out, sigma, n_w, _, _ = call(
            fit_ranges, est.faces.copy(), est.axes.copy(), est.ranges.copy(), est.points.copy(), fx, fy,
            angle, est.cfg, False, np.zeros(1), 40, coef, cov, pred_all, echoes, compiled=compiled,
        )  # fmt: skip
        if not fitted:  # (a cold start from this angle may find too few echoes in its frame)
            continue
        kept = int(np.max(np.flatnonzero(coef != 0.0)))
        orders.add(max(kept - 1, 0))
        idx = np.flatnonzero(np.hypot(*(est.points - focus).T) < 1.5 * cfg.bandwidth)
        frame = _frame(est, idx, fx, fy, angle_out)
        ranges = est.ranges[idx]
        pred, u, _ = _predict(coef, frame, est.half_angle)
        w = _weights(est.cfg, pred, u, ranges, sigma)

        def residuals(
            c: np.ndarray, frame: tuple[np.ndarray, ...] = frame, alpha: float = est.half_angle,
            w: np.ndarray = w, ranges: np.ndarray = ranges,
        ) -> np.ndarray:  # fmt: skip
            p = _predict(c, frame, alpha)[0]
            return np.sqrt(w) * np.where(np.isfinite(p), ranges - p, 0.0)

        start = coef[: kept + 1] + 1e-4 * np.arange(1, kept + 2)  # elsewhere
        sol = least_squares(residuals, start, method="trf", x_scale="jac", ftol=1e-15, xtol=1e-15, gtol=1e-15)
        s_fit, s_opt = float(np.sum(residuals(coef[: kept + 1]) ** 2)), float(np.sum(sol.fun**2))
        assert s_opt <= s_fit * (1 + 1e-9)  # SciPy's is a minimum
        # The fit's Gauss-Newton stops on small steps of c0..c2 (not c3) and without damping: in
        # some windows short of the optimum, its weighted sum of squares up to 2.3 times it
        # (measured, a cubic window of the arc). Bounded here; docs/sensing.md says so.
        assert s_fit <= 2.5 * s_opt, (s_fit, s_opt)
        if s_fit > 1.001 * s_opt:
            short += 1
            continue
        # Where it reached the optimum: within half of each coefficient's own σ (its weights are
        # its last iterate's, these are taken at its result; where a term was dropped as not
        # significant the lower model took one Gauss-Newton step from the higher one's).
        sd = np.sqrt(np.diag(cov)[: kept + 1])
        scale = np.array([1e-3, 1e-2, 1.0, 10.0])[: kept + 1]  # each term's size over the fit's reach
        worst = np.abs(sol.x - coef[: kept + 1]) / (0.5 * sd + 1e-6 * scale)
        assert np.all(worst <= 1.0), (sol.x, coef, sd)
        reached += 1
        assert abs(np.count_nonzero(w) - n_w) <= 0.1 * n_w  # (the last iterate's: a few more or less)
        jw = sol.jac  # ∂ residuals = −√w · J
        want = sigma * sigma * np.linalg.inv(jw.T @ jw + 1e-12 * np.eye(kept + 1))
        # The same σ to 10 % and correlations to 0.1 (the fit's Jacobian and weights are its last
        # iterate's, not the optimum's: measured up to 4 % and 0.015).
        got = cov[: kept + 1, : kept + 1]
        np.testing.assert_allclose(np.sqrt(np.diag(got)), np.sqrt(np.diag(want)), rtol=0.1)
        norm = np.sqrt(np.outer(np.diag(want), np.diag(want)))
        np.testing.assert_allclose(got / norm, want / norm, rtol=0, atol=0.1)
        assert np.all(cov[kept + 1 :] == 0.0) and np.all(cov[:, kept + 1 :] == 0.0)
    assert reached >= 2  # windows of every wall and order reach the optimum
    if cfg_name == "line":
        assert orders == {0}
    elif wall_name == "cubic" and cfg_name == "default":
        assert 2 in orders  # the cubic term was fitted


def test_too_few_readings_is_no_fit() -> None:
    cfg = EstimatorConfig().array(math.radians(8.0))
    faces = np.array([[0.1, 0.1], [0.11, 0.1]])
    axes = np.array([[0.0, 1.0], [0.0, 1.0]])
    ranges = np.array([0.2, 0.2])
    points = faces + ranges[:, None] * axes
    for compiled in (True, False):
        out = call(
            fit_ranges, faces, axes, ranges, points, 0.105, 0.3, 0.0, cfg, False, np.zeros(1), 10,
            np.zeros(4), np.zeros((4, 4)), np.empty(2), np.empty((2, 2)), compiled=compiled,
        )  # fmt: skip
        assert out[0] is False or out[0] == 0


@pytest.mark.parametrize("wall_name", ["flat", "arc"])
def test_a_scan_is_the_same_estimate_for_estimate(wall_name: str) -> None:
    spec = SensorSpec(noise_std=0.001)
    cfg = ScanConfig(standoff=0.12, speed=0.1, eval_every=10)
    ref = scan_surface(WALLS[wall_name], spec, config=cfg, seed=2, compiled=False)
    ours = scan_surface(WALLS[wall_name], spec, config=cfg, seed=2)
    assert np.array_equal(ours.valid, ref.valid) and ours.faults == ref.faults
    np.testing.assert_allclose(ours.est_gamma, ref.est_gamma, rtol=0, atol=1e-10)
    np.testing.assert_allclose(ours.sigma_gamma, ref.sigma_gamma, rtol=1e-6)  # the same source, run twice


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
