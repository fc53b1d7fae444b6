"""The first closed loop: the force error falls under control, no saturation, no NaN."""

from __future__ import annotations

import numpy as np

from polishbot.control import HSIC, PID
from polishbot.environment import Deviations, Surface
from polishbot.planning import Line, Path, PathLimits, plan_path
from polishbot.robot import RobotParams
from polishbot.sim.loop import run_closed_loop

ROBOT = RobotParams()
TRAJ = plan_path(Path((Line((0.8, 0.313), (0.84, 0.313)),)), [0.02], PathLimits(amax=1.0, jmax=20.0)).sample(
    1e-3
)


def test_force_loop_regulates_on_the_drawing() -> None:
    """On the wall as drawn, PID holds 20 N: mean within 0.5 %, RMS error < 0.1 N (2nd half)."""
    log = run_closed_loop(ROBOT, Surface.shell(x0=0.5), TRAJ, PID(0.05, 20.0, 0.0, 1e-3, 20.0))
    half = len(log.t) // 2
    f = log.normal_force[half:]
    assert abs(np.mean(f) - 20.0) < 0.1
    assert np.sqrt(np.mean((f - 20.0) ** 2)) < 0.1
    assert not log.saturated.any()
    assert np.max(log.path_error[half:]) < 1e-3
    for arr in (log.q, log.u, log.normal_force, log.wall_mode):
        assert np.isfinite(arr).all()


def test_force_error_falls_on_a_wall_that_differs_from_the_drawing() -> None:
    """The real wall is 1.5 mm nearer than drawn, and wavy: the first contact bites at ~95 N.
    PID brings the force to 20 N (RMS error in the 2nd half < 0.5 N, from ~24 N in the first
    100 ms); the paper's rule base, with force thresholds not yet tuned, at least halves it."""
    real = Deviations(offset_y=-0.0015, waviness_amplitude=0.0005, waviness_wavelength=0.1, seed=2).apply(
        Surface.shell(x0=0.5)
    )
    for controller, factor, bound in (
        (PID(0.05, 20.0, 0.0, 1e-3, 20.0), 50.0, 0.5),
        (HSIC(0.05, 20.0, 0.0, 1e-3, 20.0, (30.0, 15.0, 5.0, 1.0), (5.0, 2.0, 0.5, 0.1)), 2.0, 15.0),
    ):
        log = run_closed_loop(ROBOT, real, TRAJ, controller)
        early = np.sqrt(np.mean((log.normal_force[:100] - 20.0) ** 2))
        late = np.sqrt(np.mean((log.normal_force[len(log.t) // 2 :] - 20.0) ** 2))
        assert early > 15.0
        assert late < early / factor and late < bound
        assert np.isfinite(log.normal_force).all() and not log.saturated.any()


def test_sensing_in_the_loop_sets_the_tool_angle() -> None:
    """With the array and the estimator in the loop the tool's angle comes from the sensed wall
    once the readings cover the tool's stretch of wall (the last quarter of this 2 s run; a gap
    in the second quarter is a known open point), and nothing becomes NaN."""
    from polishbot.sensing import ArrayGeometry, EstimatorConfig, RangefinderArray, SensorSpec, WallEstimator

    wall = Surface.shell(x0=0.5)
    sensing = (
        RangefinderArray(wall, ArrayGeometry(l0=0.25), SensorSpec(noise_std=0.001, rate_hz=50.0), seed=1),
        # The beams look 74 mm ahead of the tool: at 20 mm/s the readings near the tool are ~4 s old.
        WallEstimator(EstimatorConfig(window_time=6.0, max_points=1500), initial_gamma=0.0),
    )
    log = run_closed_loop(ROBOT, wall, TRAJ, PID(0.05, 20.0, 0.0, 1e-3, 20.0), sensing=sensing)
    assert log.sensed[3 * len(log.t) // 4 :].mean() > 0.9
    assert np.isfinite(log.q).all() and np.isfinite(log.normal_force).all()
    half = len(log.t) // 2
    assert abs(np.mean(log.normal_force[half:]) - 20.0) < 2.0
