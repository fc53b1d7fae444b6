"""The rangefinder array's physics and the wall estimator: exactness, faults, stale handling."""

from __future__ import annotations

import itertools
import json
import math
from pathlib import Path

import numpy as np
import pytest

from polishbot.cli.main import main
from polishbot.environment import Surface
from polishbot.errors import ParameterError
from polishbot.geometry import CircularArc, Line
from polishbot.geometry import Path as GPath
from polishbot.sensing import (
    ArrayGeometry,
    ArrayPose,
    EstimatorConfig,
    RangefinderArray,
    ScanConfig,
    SensorSpec,
    WallEstimator,
    cone_range,
    scan_surface,
    sensor_poses,
)

SHELL = Surface.shell()
FLAT = Surface.from_path(GPath((Line((0.0, 0.3), (0.4, 0.3)),)))
ARC = Surface.from_path(GPath((CircularArc((0.0, 0.0), 0.5, math.pi * 0.6, -0.2 * math.pi),)))
FAST = ScanConfig(standoff=0.12, speed=0.1, eval_every=10)


def brute_force(surface: Surface, face: np.ndarray, axis: np.ndarray, alpha: float) -> float | None:
    s = np.linspace(0.0, surface.length, 400_001)
    w = surface.point(s) - face
    d = np.hypot(w[:, 0], w[:, 1])
    inside = w @ axis >= math.cos(alpha) * d
    return float(d[inside].min()) if inside.any() else None


@pytest.mark.slow
def test_cone_range_is_the_nearest_wall_point_in_the_beam() -> None:
    """Against a dense brute force (4 µm spacing): agreement to 1e-5 m on random poses."""
    rng = np.random.default_rng(0)
    alpha = math.radians(8.0)
    for _ in range(40):
        face = np.array([rng.uniform(0.0, 1.1), rng.uniform(0.0, 0.2)])
        ang = rng.uniform(0.0, math.pi)
        axis = np.array([math.cos(ang), math.sin(ang)])
        ours = cone_range(SHELL, face, axis, alpha, 5.0)
        ref = brute_force(SHELL, face, axis, alpha)
        assert (ours is None) == (ref is None)
        if ours is not None and ref is not None:
            assert abs(ours[0] - ref) < 1e-5


def test_sensor_geometry() -> None:
    g = ArrayGeometry(a=0.06, l0=0.15, b=0.04, psi=math.radians(30))
    faces, axes = sensor_poses(g, ArrayPose(joint_x=0.5, mount_angle=math.pi / 2))
    np.testing.assert_allclose(faces[0], [0.65, 0.04])
    np.testing.assert_allclose(axes[0], [0.0, 1.0])
    assert math.degrees(math.acos(float(axes[1] @ axes[2]))) == pytest.approx(30.0)
    np.testing.assert_allclose(np.linalg.norm(faces[1] - [0.65, 0.06]), 0.04)


def test_rates_latency_and_seeded_noise() -> None:
    spec = SensorSpec(rate_hz=40.0, latency=0.005, noise_std=0.001)
    a1 = RangefinderArray(SHELL, sensors=spec, seed=5)
    a2 = RangefinderArray(SHELL, sensors=spec, seed=5)
    pose = ArrayPose(joint_x=0.4)
    got1, got2 = [], []
    for k in range(1000):
        got1 += a1.step(k * 1e-3, pose)
        got2 += a2.step(k * 1e-3, pose)
    assert len(got1) == pytest.approx(3 * 40, abs=3)
    assert [r.range for r in got1] == [r.range for r in got2]
    assert all(r.status == "ok" for r in got1)
    with pytest.raises(ParameterError):
        SensorSpec(dropout=1.5)
    with pytest.raises(ParameterError):
        SensorSpec(noise_std=-0.001)
    with pytest.raises(ParameterError):
        SensorSpec(beam_half_angle=math.radians(95))


def test_exact_without_noise_on_flat_and_arc() -> None:
    for surf, tol_deg in ((FLAT, 1e-9), (ARC, 0.05)):
        r = scan_surface(surf, SensorSpec(noise_std=0.0, quantization=0.0), config=FAST, seed=1)
        steady = r.valid & (r.t > 0.3) & (r.t < r.t[-1] - 0.05)  # after the warm-up, before the end
        g = np.abs(r.gamma_error[steady])
        assert np.degrees(g).max() < tol_deg
        assert np.max(np.abs(r.distance_error[steady])) < 1e-3


def test_noisy_flat_wall() -> None:
    r = scan_surface(FLAT, SensorSpec(noise_std=0.001, dropout=0.1, spike=0.02), config=FAST, seed=2)
    summary = r.summary()
    # σ = 1 mm at 100 mm/s gives about 1° RMS here (fewer readings per mm than the default
    # 20 mm/s scan); the bound checks that dropouts and spikes do not derail the estimate.
    assert summary["gamma_rms_deg"] < 1.5
    assert summary["faults"]["dropout"] > 0 and summary["faults"]["outlier"] > 0
    assert np.all(np.isfinite(r.est_gamma[r.valid]))
    assert np.all(np.isfinite(r.est_point[r.valid]))


def test_blackout_goes_stale_holds_and_recovers() -> None:
    r = scan_surface(FLAT, SensorSpec(noise_std=0.001), config=FAST, seed=3, blackout=(1.5, 2.5))
    during = (r.t > 1.7) & (r.t < 2.5)
    after = r.t > 3.0
    assert r.stale[during].all()
    sig = r.sigma_gamma[during]
    assert np.all(np.diff(sig) >= 0) and sig[-1] > sig[0]
    held = r.est_gamma[during]
    assert np.all(held == held[0])
    assert not r.stale[after].any()
    assert np.degrees(np.nanmax(np.abs(r.gamma_error[after]))) < 3.0
    assert r.summary()["faults"]["stale"] >= 1


def test_same_seed_same_scan() -> None:
    spec = SensorSpec(noise_std=0.001, dropout=0.1, spike=0.02)
    a = scan_surface(FLAT, spec, config=FAST, seed=9).summary()
    b = scan_surface(FLAT, spec, config=FAST, seed=9).summary()
    assert a == b


@pytest.mark.slow
def test_cli_sense_json_and_bad_options(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from polishbot.io import write_profile_csv

    csv_path = write_profile_csv(FLAT, tmp_path / "flat.csv")
    png = tmp_path / "scan.png"
    code = main(
        [
            "sense",
            "--surface",
            str(csv_path),
            "--speed-mm-s",
            "100",
            "--seed",
            "1",
            "--json",
            "--plot",
            str(png),
        ]
    )
    out = capsys.readouterr().out
    assert code == 0
    doc = json.loads(out)
    for key in ("samples", "gamma_rms_deg", "gamma_max_deg", "distance_rms_mm", "distance_max_mm", "faults"):
        assert key in doc
    assert png.exists() and png.stat().st_size > 1000
    assert doc["lag_mm"] == 15.0
    for args, word in (
        (["--lag-mm", "-1"], "--lag-mm"),
        (["--lag-mm", "5000"], "shorter than the wall"),
        (["--noise-mm", "-1"], "--noise-mm"),
        (["--dropout", "1.5"], "--dropout"),
        (["--beam-deg", "0"], "--beam-deg"),
    ):
        assert main(["sense", *args]) == 2
        err = capsys.readouterr().err
        assert word in err and err.count("\n") == 1


def test_a_stale_spell_holds_the_last_valid_estimate_not_an_extrapolation() -> None:
    """Echoes from x = 0.1..0.2 m only; a query far beyond them is not valid, and when the
    echoes stop, the held estimate is the last valid one (inside the data), never that one."""
    array = RangefinderArray(FLAT, sensors=SensorSpec(noise_std=0.0005), seed=4)
    est = WallEstimator(initial_gamma=0.0)
    t = 0.0
    for k in range(1000):  # the array sweeps x = 0.1 → 0.2 m
        t = k * 1e-3
        est.update(array.step(t, ArrayPose(joint_x=0.1 + 0.1 * t - 0.15)), t)
    inside = est.estimate((0.15, 0.0), (0.0, 1.0))
    assert inside.valid
    beyond = est.estimate((0.38, 0.0), (0.0, 1.0))
    assert not beyond.valid and beyond.extrapolation > 0.01
    for k in range(1, 400):  # no echoes for 0.4 s: stale
        est.update([], t + k * 1e-3)
    stale = est.estimate((0.38, 0.0), (0.0, 1.0))
    assert stale.stale and stale.valid
    assert stale.point == inside.point


def test_a_fit_that_leaves_the_query_unanswered_counts_toward_a_restart() -> None:
    """Refits that answer the query only by extrapolation (the fit left behind while the query
    moved on: seen in the closed loop near the pole) fail, and three in a row restart the fit
    from the raw echoes; before, a usable σ_γ alone reset the count and the estimator stayed
    stuck for the whole job."""
    array = RangefinderArray(FLAT, sensors=SensorSpec(noise_std=0.0005), seed=4)
    est = WallEstimator(initial_gamma=0.0)
    for k in range(1000):  # echoes from x = 0.1..0.2 m only
        t = k * 1e-3
        est.update(array.step(t, ArrayPose(joint_x=0.1 + 0.1 * t - 0.15)), t)
        est.estimate((0.1 + 0.1 * t, 0.0), (0.0, 1.0))  # where the echoes are
    assert est.faults["restart"] == 0
    answers = []
    for k in range(1000, 2000):  # the echoes go on there; the query is 0.2 m away
        t = k * 1e-3
        est.update(array.step(t, ArrayPose(joint_x=0.2 - 0.05)), t)
        answers.append(est.estimate((0.45, 0.0), (0.0, 1.0)))
    assert est.faults["restart"] >= 1
    assert not any(a.valid for a in answers)
    back = est.estimate((0.2, 0.0), (0.0, 1.0))  # where the echoes are, it answers again
    for k in range(2000, 2500):  # within a few refits (every 24 readings: 0.16 s)
        t = k * 1e-3
        est.update(array.step(t, ArrayPose(joint_x=0.2 - 0.05)), t)
        back = est.estimate((0.2, 0.0), (0.0, 1.0))
    assert back.valid and abs(back.gamma) < math.radians(1.0)


@pytest.mark.parametrize(("cubic", "tol_deg"), [(True, 0.02), (False, None)])
def test_a_wall_whose_curvature_changes_is_fitted_by_the_cubic_term(
    cubic: bool, tol_deg: float | None
) -> None:
    """y = 0.3 + 20 (x − 0.3)³: the curvature changes sign under the query. With echoes on both
    sides a cubic is exact (noiseless); a parabola or a line is off by about a degree."""
    wall = Surface.from_function(lambda s: np.column_stack([s, 0.3 + 20.0 * (s - 0.3) ** 3]), 0.6)
    array = RangefinderArray(wall, sensors=SensorSpec(noise_std=0.0, quantization=0.0), seed=0)
    est = WallEstimator(EstimatorConfig(noise_std=1e-4, cubic=cubic), initial_gamma=0.0)
    for k in range(2000):  # the echoes sweep x = 0.2 → 0.4 m, inside the 3 s window
        t = k * 1e-3
        est.update(array.step(t, ArrayPose(joint_x=0.05 + 0.1 * t)), t)
    e = est.estimate((0.3, 0.0), (0.0, 1.0))
    hit = wall.intersect_ray(np.array([0.3, 0.0]), np.array([0.0, 1.0]), 2.0)
    assert e.valid and hit is not None
    err = abs(math.degrees(e.gamma - float(wall.gamma(hit.s))))
    if tol_deg is not None:
        assert err < tol_deg and abs(e.distance - hit.distance) < 1e-5
    else:
        assert err > 0.5  # the lower orders cannot follow it: the cubic earns its place


def test_a_lagged_scan_profiles_the_wall_behind_the_bisector() -> None:
    """With lag L the scan asks for the wall L behind the array's point: the evaluated wall
    runs from the start to L short of the end, and at each evaluation the truth is the wall
    point L behind (here on a flat wall: x = s)."""
    spec = SensorSpec(noise_std=0.0, quantization=0.0)
    now = scan_surface(FLAT, spec, config=FAST, seed=1)
    lagged = scan_surface(
        FLAT, spec, config=ScanConfig(standoff=0.12, speed=0.1, eval_every=10, lag=0.05), seed=1
    )
    assert now.s[0] == pytest.approx(0.0, abs=1e-9) and now.s[-1] == pytest.approx(0.4, abs=1e-3)
    assert lagged.s[0] == pytest.approx(0.0, abs=2e-3) and lagged.s[-1] == pytest.approx(0.35, abs=1e-3)
    # the same evaluation time, the truth 50 mm behind
    t = lagged.t[10]
    i = int(np.argmin(np.abs(now.t - t)))
    assert now.s[i] - lagged.s[10] == pytest.approx(0.05, abs=1e-6)
    steady = lagged.valid & (lagged.t > 0.8)
    assert np.degrees(np.abs(lagged.gamma_error[steady])).max() < 1e-6


def test_the_window_keeps_exactly_the_recent_readings_even_out_of_order() -> None:
    """Sensors with different latencies deliver out of the order they were taken: the window
    (preallocated buffers, trimmed from the front while in order, compacted otherwise) must hold
    exactly the readings taken within ``window_time`` of now, at most ``max_points`` of them."""
    specs = (
        SensorSpec(noise_std=0.0005, latency=0.030),
        SensorSpec(noise_std=0.0005, latency=0.002),
        SensorSpec(noise_std=0.0005, latency=0.015),
    )
    array = RangefinderArray(FLAT, sensors=specs, seed=5)
    cfg = EstimatorConfig(window_time=0.5, max_points=50)
    est = WallEstimator(cfg, initial_gamma=0.0)
    delivered: list[tuple[float, float]] = []  # (taken at, range) in delivery order
    for k in range(3000):
        t = k * 1e-3
        readings = array.step(t, ArrayPose(joint_x=0.05 + 0.05 * t))
        est.update(readings, t)
        delivered += [(r.t, r.range) for r in readings if r.range is not None]
        if k % 97 == 0 and readings:  # just after a trim (one follows every delivery)
            recent = [(tr, rr) for tr, rr in delivered if tr >= t - cfg.window_time][-cfg.max_points :]
            assert list(zip(est.times.tolist(), est.ranges.tolist(), strict=True)) == recent
    assert not all(a <= b for (a, _), (b, _) in itertools.pairwise(delivered))  # out of order
