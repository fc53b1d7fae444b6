"""The tracks of the sensed wall (polishbot.sim.loop.blocks.tracker) against what they are
meant to be: with no process noise and a wide gate the recursive filter is the batch Bayesian
least-squares line through the estimates with the prior (solved here in closed form); an
outlier is held back; estimates that agree elsewhere restart it once they span enough path; the
spacing rule; a snap; the output's rate, step, limit and low-pass; compiled as interpreted."""

from __future__ import annotations

import math

import numpy as np
import pytest

from polishbot.kernels import call
from polishbot.sim.loop.blocks.tracker import STATE, Track, TrackParams, track_update


def _batch(
    s: np.ndarray, z: np.ndarray, r: np.ndarray, p0: float, p1: float
) -> tuple[np.ndarray, np.ndarray]:
    """The posterior (mean, covariance) of (value at 0, slope) given z_i = v + b·s_i + noise
    (variances r) and the prior N(0, diag(p0, p1))."""
    H = np.column_stack([np.ones_like(s), s])
    info = np.diag([1.0 / p0, 1.0 / p1]) + H.T @ (H / r[:, None])
    cov = np.linalg.inv(info)
    return cov @ (H.T @ (z / r)), cov


def test_without_process_noise_the_track_is_the_batch_least_squares_line() -> None:
    params = TrackParams(0.05, 0.5, 0.0, 1e-6, gate=1e6, min_spacing=0.0)
    track = Track(params, 1e-3)
    rng = np.random.default_rng(3)
    s = np.cumsum(rng.uniform(0.002, 0.01, 60))
    z = 0.004 - 0.02 * s + rng.normal(0.0, 3e-4, s.size)
    sig = rng.uniform(2e-4, 6e-4, s.size)
    for k in range(s.size):
        assert track.update(s[k], z[k], sig[k])
        mean, cov = _batch(s[: k + 1], z[: k + 1], sig[: k + 1] ** 2, 0.05**2, 0.5**2)
        # Moved to the last estimate's s: value = v0 + b·s, its variance by the same map.
        m = np.array([[1.0, s[k]], [0.0, 1.0]])
        want, P = m @ mean, m @ cov @ m.T
        assert track.value == pytest.approx(want[0], rel=1e-9, abs=1e-12)
        assert track.slope == pytest.approx(want[1], rel=1e-9, abs=1e-12)
        assert (track.p00, track.p01, track.p11) == pytest.approx((P[0, 0], P[0, 1], P[1, 1]), rel=1e-7)
        assert track.predicted(s[k] + 0.01) == pytest.approx(want[0] + 0.01 * want[1], rel=1e-9, abs=1e-12)


def test_the_slope_random_walk_grows_the_variance_by_its_integral() -> None:
    """Predicted over ds with intensity q, P grows by q·(ds³/3, ds²/2, ds) (the continuous white
    noise on the slope, integrated): the innovation's variance of the next update."""
    q, ds = 2.0, 0.03
    params = TrackParams(0.05, 0.5, q, 1e-6, gate=1e6, min_spacing=0.0)
    track = Track(params, 1e-3)
    track.update(0.0, 0.0, 1e-3)
    p00, p01, p11 = track.p00, track.p01, track.p11
    pred = (p00 + 2 * ds * p01 + ds * ds * p11 + q * ds**3 / 3, p01 + ds * p11 + q * ds**2 / 2, p11 + q * ds)
    r = 1e-3**2
    z = 1e-3
    track.update(ds, z, 1e-3)
    k0 = pred[0] / (pred[0] + r)
    assert track.p00 == pytest.approx((1 - k0) * pred[0], rel=1e-10)
    assert track.value == pytest.approx(k0 * z, rel=1e-10)


def test_an_outlier_is_held_back_and_agreeing_ones_elsewhere_restart_the_track() -> None:
    params = TrackParams(0.05, 0.5, 1e-3, 3e-4, gate=4.0, reset_after=4, reset_span=0.01, min_spacing=0.001)
    track = Track(params, 1e-3)
    for k in range(20):
        assert track.update(0.002 * k, 0.0, 3e-4)
    # One far off: held back, the track keeps its prediction.
    assert not track.update(0.05, 0.01, 3e-4)
    assert track.rejected == 1 and track.value == pytest.approx(0.0, abs=1e-6)
    # Three more at the same new place, over 6 mm of path: still held (span < 10 mm) ...
    for at in (0.052, 0.054, 0.056):
        assert not track.update(at, 0.01, 3e-4)
    assert track.resets == 0
    # ... the next, 4 in a row spanning 10 mm and more, restarts the track on their mean.
    assert track.update(0.066, 0.01, 3e-4)
    assert track.resets == 1 and track.value == pytest.approx(0.01, abs=1e-12) and track.slope == 0.0


def test_estimates_closer_than_the_spacing_are_not_taken_and_the_contact_overrides() -> None:
    params = TrackParams(0.05, 0.5, 1e-3, 3e-4, min_spacing=0.001)
    track = Track(params, 1e-3)
    assert track.update(0.1, 0.002, 3e-4)
    assert not track.update(0.1005, 0.002, 3e-4)  # 0.5 mm on: the same stretch of wall
    assert track.accepted == 1
    # The tool's own contact, far from the track, is authoritative: taken at once, as it says.
    assert track.update(0.1006, 0.02, 1e-5, authoritative=True)
    assert track.value == 0.02 and track.p00 == pytest.approx(1e-10)


def test_the_output_is_low_passed_rate_and_step_limited_and_bounded() -> None:
    dt, tc = 1e-3, 0.05
    params = TrackParams(0.05, 0.5, 0.0, 3e-4, max_rate=0.05, output_time_constant=tc, limit=0.004)
    track = Track(params, dt)
    track.snap(0.0, 0.01, 1e-4)  # beyond the limit: the output is clipped to it
    assert track.output == 0.004 and track.step(0.0) == 0.004
    track.snap(0.0, -0.001, 1e-4)
    alpha = 1 - math.exp(-dt / tc)
    track.s[STATE.output] = out = 0.003  # 4 mm from the goal: rate-limited first, then low-passed
    limited = 0
    for _ in range(400):
        move = alpha * (-0.001 - out)
        limited += abs(move) > 0.05 * dt
        move = max(min(move, 0.05 * dt), -0.05 * dt)
        out += move
        assert track.step(0.0) == pytest.approx(out, rel=1e-12, abs=1e-15)
    assert limited > 10 and abs(out + 0.001) < 1e-5


def test_the_compiled_track_is_the_interpreted_one() -> None:
    params = TrackParams(0.05, 0.5, 1e-2, 3e-4, reset_after=4, reset_span=0.004)
    a, b = Track(params, 1e-3), Track(params, 1e-3)
    rng = np.random.default_rng(5)
    s, wall = 0.0, 0.0
    for i in range(2000):
        s += 1e-3 * rng.uniform(0.2, 1.5)
        if i % 400 == 0:
            wall += rng.choice([-0.02, 0.03])
        z, sigma = wall + rng.normal(0, 3e-4), float(rng.uniform(1e-4, 1e-3))
        got = call(track_update, b.p, b.s, b.held, s, z, sigma, False)
        assert a.update(s, z, sigma) == got
        np.testing.assert_allclose(b.s, a.s, rtol=1e-12, atol=1e-15)
    assert a.resets > 0 and a.rejected > 0
