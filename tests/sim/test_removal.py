"""Preston's removal swept over the surface: a straight pass against the closed-form profile of
its track, the removed volume against k_p times the work, a dwell at rest, the target's
interpolation."""

from __future__ import annotations

import math

import numpy as np
import pytest

from polishbot.sim.coverage import TargetMap
from polishbot.sim.coverage.removal import RemovalGrid, footprint_segments, line_depth, swept_depth

A, KP, F, RHO = 0.03, 1e-10, 20.0, 0.3


def _grid(ds: float = 0.002, dphi_deg: float = 0.25) -> RemovalGrid:
    return RemovalGrid.regular(1.0, lambda s: np.full_like(s, RHO), ds, math.radians(dphi_deg))


def _sweep(grid: RemovalGrid, s: np.ndarray, phi: np.ndarray, force: float) -> np.ndarray:
    step = np.hypot(np.diff(s), RHO * np.diff(phi))
    work = np.concatenate([force * step, [0.0]])  # F·|v|·dt, the pad sliding as its footprint moves
    ends = footprint_segments(s, phi, work, 0.0025, np.full(len(s), RHO))
    return swept_depth(grid, *ends, A, KP)


@pytest.mark.parametrize("direction", ["meridian", "parallel"])
def test_a_straight_pass_removes_the_closed_form_profile_of_its_track(direction: str) -> None:
    """At constant force and speed, a pass removes k_p·(3F/(4a))·(1 − w²/a²) at w off its line
    (Hertz's pressure integrated along the travel, written independently of the sweep's
    clipped antiderivative); to 1e-6 of the peak, away from the pass's ends."""
    grid = _grid()
    n = 3000
    if direction == "meridian":
        s, phi = np.linspace(0.1, 0.9, n), np.full(n, 1.0)
        row = int(np.argmin(np.abs(grid.s - 0.5)))
        got, w = _sweep(grid, s, phi, F)[row], RHO * (grid.phi - 1.0)
    else:
        s, phi = np.full(n, 0.5), np.linspace(0.5, 2.5, n)
        col = int(np.argmin(np.abs(grid.phi - 1.5)))
        got, w = _sweep(grid, s, phi, F)[:, col], grid.s - 0.5
    peak = KP * 3.0 * F / (4.0 * A)
    expected = peak * np.clip(1.0 - (w / A) ** 2, 0.0, None)
    np.testing.assert_allclose(got, expected, rtol=0, atol=1e-6 * peak)
    np.testing.assert_allclose(line_depth(w, F, A, KP), expected, rtol=1e-12)
    assert got.max() > 0.99 * peak


def test_the_volume_removed_is_k_p_times_the_work() -> None:
    """Σ depth × cell area = k_p·∫F_n·|v_rel| dt (Preston integrated over the surface), for a
    pass whose footprint stays on the map, to 0.5 % (the cells' quadrature of the profile)."""
    grid = _grid(0.001, 0.1)
    n = 2000
    s = np.linspace(0.3, 0.6, n)
    phi = np.linspace(0.5, 1.2, n)
    step = np.hypot(np.diff(s), RHO * np.diff(phi))
    work = np.concatenate([F * 1.7 * step, [0.0]])  # a spindle: |v_rel| = 1.7 × the footprint's speed
    depth = swept_depth(grid, *footprint_segments(s, phi, work, 0.0025, np.full(n, RHO)), A, KP)
    cell = (grid.s[1] - grid.s[0]) * RHO * (grid.phi[1] - grid.phi[0])
    assert float(np.sum(depth) * cell) == pytest.approx(KP * float(np.sum(work)), rel=5e-3)


def test_a_footprint_at_rest_places_its_dwell_as_the_pressure() -> None:
    """A tool at rest (the spindle sliding) removes k_p·p(r)·|v_rel|·t: Hertz's p₀·√(1 − r²/a²),
    p₀ = 3F/(2πa²), at the cell centres."""
    grid = _grid(0.002, 0.25)
    n = 50
    s, phi = np.full(n, 0.5), np.full(n, 1.0)
    work = np.full(n, F * 2.0 * 1e-3)  # |v_rel| 2 m/s for 1 ms per sample
    work[-1] = 0.0
    depth = swept_depth(grid, *footprint_segments(s, phi, work, 0.0025, np.full(n, RHO)), A, KP)
    r2 = (grid.s[:, None] - 0.5) ** 2 + (RHO * (grid.phi[None, :] - 1.0)) ** 2
    p0 = 3.0 * F / (2.0 * math.pi * A * A)
    expected = KP * p0 * np.sqrt(np.clip(1.0 - r2 / A**2, 0.0, None)) * 2.0 * 1e-3 * (n - 1)
    np.testing.assert_allclose(depth, expected, rtol=1e-9, atol=1e-18)


def test_a_target_map_interpolates_periodically_in_phi() -> None:
    """Bilinear in s, periodic in φ: a cell between the last and first φ columns mixes them."""
    t = TargetMap(np.array([0.0, 1.0]), np.radians([0.0, 90.0, 180.0, 270.0]),
                  np.array([[1.0, 2.0, 3.0, 4.0], [1.0, 2.0, 3.0, 4.0]]) * 1e-6, "test")  # fmt: skip
    grid = RemovalGrid(np.array([0.5]), np.radians([315.0, 45.0]), np.array([0.2]))
    np.testing.assert_allclose(t.on(grid), [[2.5e-6, 1.5e-6]])
    assert TargetMap.uniform(3e-7).on(grid) == pytest.approx(np.full((1, 2), 3e-7))


def _centre_line(feeds: list[float], scheduled: bool = False) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Return (s [m], depth on the track's centre line [m], the force set point there [N]) of one
    closed-loop meridian pass of the default job at ``feeds``."""
    from polishbot.sim.coverage import pass_removal, removal_grid
    from polishbot.sim.coverage.passes import meridian_force_profile
    from polishbot.sim.job import plan_job, run_pass
    from polishbot.sim.job.scenario import Scenario

    sc = Scenario()
    sc = sc.model_copy(update={"planning": sc.planning.replace(feeds_m_s=feeds)})
    if scheduled:
        sc = sc.model_copy(update={"coverage": sc.coverage.replace(meridian_force="scheduled")})
    plan, path = plan_job(sc)
    traj = plan.sample(1e-3, hold=sc.simulation.settle_s)
    profile = meridian_force_profile(sc, traj) if scheduled else None
    job = run_pass(sc, path, traj, plan=plan, force_profile=profile)
    grid = removal_grid(sc, job)
    depth = pass_removal(job, 0.0, grid)
    col = int(np.argmin(np.abs(np.remainder(grid.phi + math.pi, 2 * math.pi) - math.pi)))
    force = np.interp(grid.s, traj.s, np.asarray(profile) if profile else np.full(len(traj.s), 20.0))
    return grid.s, depth[:, col], force


def test_a_meridian_pass_removes_the_same_at_any_feed_and_in_proportion_to_the_force() -> None:
    """Closed loop, the default job: at half the feed a pass removes the same depth along its
    track's centre (Preston: k_p·∫p dx, the speed cancels), within 2 % (the force loop's own
    transients at the junctions differ with the feed); scheduled to F ∝ ρ, the depth follows
    the force, depth / F constant within 2 %, away from the pass's ends."""
    s, fast, _ = _centre_line([0.1, 0.1, 0.1])
    _, slow, _ = _centre_line([0.05, 0.05, 0.05])
    body = (s > 0.1) & (s < s[-1] - 0.1)
    np.testing.assert_allclose(slow[body], fast[body], rtol=2e-2)
    _, sched, force = _centre_line([0.1, 0.1, 0.1], scheduled=True)
    ratio = (sched / force)[body] / (fast / 20.0)[body]
    np.testing.assert_allclose(ratio, 1.0, rtol=2e-2)
    assert force[body].min() < 15.0 < 25.0 < force[body].max()  # the schedule is not idle


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_the_compiled_sweep_equals_its_numpy_reference(seed: int) -> None:
    """Random helical paths over a shell whose ρ falls to 2 mm at the poles (the columns within
    reach wrap round the circle), with dwells and segments of no work: every cell to 1e-12 of
    the deepest."""
    rng = np.random.default_rng(seed)
    grid = RemovalGrid.regular(1.0, lambda s: 0.002 + 0.3 * np.sin(np.pi * s), 0.005, 2 * np.pi / 180)
    n = 2000
    s = np.clip(np.cumsum(rng.uniform(0.0, 0.0006, n)), 0.0, 1.0)
    phi = np.cumsum(rng.uniform(-0.01, 0.05, n))
    s[300:400], phi[300:400] = s[300], phi[300]  # a dwell
    work = rng.uniform(0.0, 1.0, n - 1)
    work[::7] = 0.0
    ref = swept_depth(grid, s, phi, work, A, KP, compiled=False)
    got = swept_depth(grid, s, phi, work, A, KP)
    assert ref.max() > 0.0
    np.testing.assert_allclose(got, ref, rtol=0.0, atol=1e-12 * ref.max())


def test_a_long_path_swept_in_parts_on_threads_is_the_path_swept_whole() -> None:
    """A path of more segments than removal.SWEEP_PARTS parts of SWEEP_PART_SEGMENTS is swept in
    parts on threads and the maps summed: the whole path's map (one kernel call) to 1e-12 of the
    deepest cell, the segments at the parts' ends included, and the same bits every time."""
    from polishbot.kernels import call
    from polishbot.sim.coverage import removal
    from polishbot.sim.coverage.removal import swept_depth_kernel

    rng = np.random.default_rng(5)
    grid = RemovalGrid.regular(1.0, lambda s: 0.002 + 0.3 * np.sin(np.pi * s), 0.01, 4 * np.pi / 180)
    n = removal.SWEEP_PARTS * removal.SWEEP_PART_SEGMENTS + 1
    s = np.clip(np.cumsum(rng.uniform(0.0, 1.0 / n, n)), 0.0, 1.0)
    phi = np.cumsum(rng.uniform(-0.01, 0.05, n))
    work = rng.uniform(0.0, 1.0, n - 1)
    whole = np.zeros(grid.shape)
    call(swept_depth_kernel, grid.s, grid.phi, grid.rho, s, phi, work, A, KP, whole)
    got = swept_depth(grid, s, phi, work, A, KP)
    np.testing.assert_allclose(got, whole, rtol=0.0, atol=1e-12 * whole.max())
    assert np.array_equal(swept_depth(grid, s, phi, work, A, KP), got)
    # One segment at a part's end alone: its depth is in the parts' sum.
    lone = np.zeros(n - 1)
    lone[n // 2 - 1 : n // 2 + 1] = 1.0
    part_ends = np.zeros(grid.shape)
    call(swept_depth_kernel, grid.s, grid.phi, grid.rho, s, phi, lone, A, KP, part_ends)
    assert part_ends.max() > 0.0
    np.testing.assert_allclose(
        swept_depth(grid, s, phi, lone, A, KP), part_ends, rtol=0.0, atol=1e-12 * part_ends.max()
    )


@pytest.mark.parametrize("compiled", [True, False])
def test_a_sweep_of_bad_input_is_refused_by_name_before_any_work(compiled: bool) -> None:
    """Ends that do not match the work, a NaN or inf anywhere (the compiled sweep would add NaN
    where the numpy loop raises), a footprint of no width: each refused, naming the value."""
    grid = RemovalGrid.regular(0.1, np.full(20, RHO), 0.005, 0.1)
    s, phi, work = np.linspace(0.0, 0.05, 4), np.zeros(4), np.ones(3)
    with pytest.raises(ValueError, match="3 ends and 3 angles for 3 segments"):
        swept_depth(grid, np.zeros(3), np.zeros(3), work, A, KP, compiled=compiled)
    for name in ("s", "phi", "work"):
        for value in (math.nan, math.inf):
            arrays = {"s": s.copy(), "phi": phi.copy(), "work": work.copy()}
            arrays[name][1] = value
            with pytest.raises(ValueError, match=rf"{name}\[1\] = {value} must be finite"):
                swept_depth(grid, arrays["s"], arrays["phi"], arrays["work"], A, KP, compiled=compiled)
    with pytest.raises(ValueError, match=r"half_width = 0\.0 must be finite and > 0"):
        swept_depth(grid, s, phi, work, 0.0, KP, compiled=compiled)
