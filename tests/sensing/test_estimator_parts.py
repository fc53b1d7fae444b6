"""Small parts of the estimator and the planner by their definitions: the median on odd and even
counts, the contact target's geometry, the trapezoid's phase lengths in closed form."""

from __future__ import annotations

import math

import numpy as np
import pytest

from polishbot.planning import plan_trapezoid
from polishbot.sensing.estimator import WallEstimate
from polishbot.sensing.fit import _median


@pytest.mark.parametrize("values", [[3.0, 1.0, 2.0], [4.0, 1.0, 3.0, 2.0], [5.0], [2.0, -1.0]])
def test_median_on_odd_and_even_counts(values: list[float]) -> None:
    x = sorted(values)
    n = len(x)
    expected = x[n // 2] if n % 2 else 0.5 * (x[n // 2 - 1] + x[n // 2])
    assert _median(np.asarray(values)) == expected


@pytest.mark.parametrize(("gamma", "beta"), [(0.3, math.pi / 2), (-1.0, math.pi / 2 + 0.2), (2.0, 1.3)])
def test_contact_target_carries_the_estimate_and_psi(gamma: float, beta: float) -> None:
    """The target is the estimated wall point and angle, with the paper's ψ = γ + π/2 − β."""
    est = WallEstimate(True, (0.8, 0.31), 0.1, gamma, 0.0, 0.01, 1e-4, 0.9, False, 40)
    tgt = est.contact_target(beta)
    assert (tgt.x, tgt.y, tgt.gamma, tgt.beta) == (0.8, 0.31, gamma, beta)
    assert tgt.psi == pytest.approx(gamma + math.pi / 2 - beta, abs=1e-15)


@pytest.mark.parametrize(
    ("length", "v0", "vf", "vmax", "amax"), [(0.4, 0.0, 0.0, 0.05, 1.0), (0.3, 0.02, 0.04, 0.06, 0.5)]
)
def test_trapezoid_phase_lengths_in_closed_form(
    length: float, v0: float, vf: float, vmax: float, amax: float
) -> None:
    """Unlimited jerk: T2 = (v_p − v0)/a, T6 = (v_p − vf)/a, l2 and l6 the ramps' mean speeds times
    their times, l4 the rest at v_p; the jerk phases have no length."""
    p = plan_trapezoid(length, v0, vf, vmax, amax)
    vp = p.peak_velocity
    t2, t6 = (vp - v0) / amax, (vp - vf) / amax
    l2, l6 = 0.5 * (v0 + vp) * t2, 0.5 * (vp + vf) * t6
    assert p.phase_durations[1] == pytest.approx(t2, rel=1e-12)
    assert p.phase_durations[5] == pytest.approx(t6, rel=1e-12)
    assert p.phase_lengths[1] == pytest.approx(l2, rel=1e-12)
    assert p.phase_lengths[5] == pytest.approx(l6, rel=1e-12)
    assert p.phase_lengths[3] == pytest.approx(length - l2 - l6, rel=1e-12)
    assert p.phase_durations[3] == pytest.approx((length - l2 - l6) / vp, rel=1e-12)
    for k in (0, 2, 4, 6):
        assert p.phase_durations[k] == 0.0 and p.phase_lengths[k] == 0.0


@pytest.mark.slow
def test_the_estimators_sigmas_are_calibrated_on_a_flat_wall() -> None:
    """σ_γ and σ_d against the estimates' own errors over seeds (flat wall, Gaussian noise only):
    about 68 % of the errors within 1σ and 95 % within 2σ if the σ are right. Measured: 81 % and
    98 % for γ, 78 % and 97 % for d (the σ are some 20 % conservative: the noise scale's floor is
    the sensors' σ). A σ forced to zero, halved or doubled leaves this band."""
    from polishbot.environment import Surface
    from polishbot.geometry import Line
    from polishbot.geometry import Path as GPath
    from polishbot.sensing import ScanConfig, SensorSpec, scan_surface

    flat = Surface.from_path(GPath((Line((0.0, 0.3), (0.4, 0.3)),)))
    spec = SensorSpec(noise_std=0.001, dropout=0.0, spike=0.0, quantization=0.0)
    z_g, z_d = [], []
    for seed in range(8):
        r = scan_surface(flat, spec, config=ScanConfig(standoff=0.12, speed=0.1, eval_every=10), seed=seed)
        ok = r.valid & (r.t > 0.5) & (r.t < r.t[-1] - 0.1)  # after the warm-up, before the end
        assert ok.sum() > 200
        z_g.append(r.gamma_error[ok] / r.sigma_gamma[ok])
        z_d.append(r.distance_error[ok] / r.sigma_distance[ok])
    for z in (np.concatenate(z_g), np.concatenate(z_d)):
        within1, within2 = np.mean(np.abs(z) <= 1.0), np.mean(np.abs(z) <= 2.0)
        assert 0.6 <= within1 <= 0.92, within1
        assert within2 >= 0.9, within2
        assert 0.6 <= float(np.std(z)) <= 1.25


@pytest.mark.slow
def test_the_robust_noise_scale_follows_noise_larger_than_assumed() -> None:
    """The sensors 3 mm noisy where the estimator assumes 1 mm: its robust scale (1.4826 times the
    residuals' median, never below the assumption) takes the larger noise, so its σ_γ still covers
    the errors (within 1σ about as often as on the right assumption); a scale held at the
    assumption would claim a third of the spread."""
    from polishbot.environment import Surface
    from polishbot.geometry import Line
    from polishbot.geometry import Path as GPath
    from polishbot.sensing import EstimatorConfig, ScanConfig, SensorSpec, scan_surface

    flat = Surface.from_path(GPath((Line((0.0, 0.3), (0.4, 0.3)),)))
    spec = SensorSpec(noise_std=0.003, dropout=0.0, spike=0.0, quantization=0.0)
    z = []
    for seed in range(6):
        r = scan_surface(
            flat, spec, config=ScanConfig(standoff=0.12, speed=0.1, eval_every=10),
            estimator=EstimatorConfig(noise_std=0.001), seed=seed,
        )  # fmt: skip
        ok = r.valid & (r.t > 0.5) & (r.t < r.t[-1] - 0.1)
        z.append(r.gamma_error[ok] / r.sigma_gamma[ok])
    within1 = float(np.mean(np.abs(np.concatenate(z)) <= 1.0))
    assert 0.55 <= within1 <= 0.95, within1
