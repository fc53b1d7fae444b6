"""The job's compiled kernels, compiled on two cores at a fresh install's first run.

numba compiles each kernel at its first call after an install and caches the machine code
(under ``NUMBA_CACHE_DIR`` when it is set, else beside its source, or in the user's cache folder
where that is not writable), so only the first run pays. On one core of the development machine
the job's kernels take 45–50 s to compile, most of it the estimator's refit and the loop.
:func:`warm` splits that work: a second process compiles the estimator's refit and focus on
synthetic readings, then its update and query (which call the refit), while this one compiles
the rangefinders' cone and ray kernels, the plant's, the planner's and the loop's. The loop
takes the estimator's update and query as first-class functions (called through their
addresses), so it compiles against their signatures alone, beside the estimator rather than
after it. ``polishbot simulate`` starts the second process before it checks its input, where
the cache seems empty, to import its modules meanwhile, and lets it compile once the input is
good (:mod:`polishbot._early_compile`); else as soon as the input is checked
(:func:`start_helper`), before the job's and the report's modules are imported (2–3 s). Both
processes write the same cache, and the job then loads every kernel from it. With every kernel
cached already, it only checks the cache (milliseconds), then loads the kernels into this
process from it (tenths of a second) so that a job timed after it does not pay for that.

The cache is inspected through numba's caching internals; where they differ from what this
module expects, the kernels count as cached and compile at their first call, as without it.
"""

from __future__ import annotations

import os
import subprocess
import time
from typing import Any

__all__ = [
    "cached", "start_helper", "warm", "warm_cone", "warm_estimator", "warm_loop", "warm_motion",
    "warm_refit", "warm_sensing",
]  # fmt: skip


def _dispatchers() -> tuple[list[Any], list[Any]]:
    """Return the job's kernels: the motion's (this process) and the sensing's (the helper)."""
    from polishbot.environment import surface
    from polishbot.planning import scurve
    from polishbot.sensing import _cone_kernel, _fit_kernel
    from polishbot.sensing import _estimator_kernel as ek
    from polishbot.sim import _loop_kernel, _plant_kernel

    # The joint block's and the supervisor's own kernels are left to compile at their first call:
    # the compiled loop runs their source inside its own (they serve loop = "reference" alone).
    motion: list[Any] = [_plant_kernel.step, _plant_kernel.observe, scurve._plan_kernel, _loop_kernel.run]
    motion += [surface._nearest_vertices, surface._closest_on_segments, ek._no_update, ek._no_query]
    sensing: list[Any] = [_cone_kernel.cone_range_kernel, _cone_kernel.ray_kernel]
    sensing += [_fit_kernel.refit_window_kernel, _fit_kernel.focus_kernel, ek.est_update, ek.est_query]
    return motion, sensing


def cached(dispatchers: list[Any]) -> bool:
    """Return whether numba's cache holds machine code of every one of ``dispatchers`` for their
    source as it is (True where the cache cannot be inspected)."""
    try:
        return all(bool(d._cache._cache_file._load_index()) for d in dispatchers)
    except Exception:  # numba's internals moved: let the kernels compile at their first call
        return True


def warm_motion() -> None:
    """Compile (or load) the plant's step and observation, the planner's kernel, the nearest
    wall point's and the loop's (:func:`warm_loop`, which compiles its callees with it)."""
    from polishbot.environment import Surface
    from polishbot.planning import plan_scurve
    from polishbot.robot import RobotParams
    from polishbot.sim.plant import ArmPlant

    plant = ArmPlant(RobotParams(), Surface.shell(), compiled=True)
    y = [0.2, 0.1, -1.4, 0.0, 0.0, 0.0, 0.0, 0.0]
    plant.step_floats(y, (0.0, 0.0, 0.0), 1e-3, 3)
    plant.fast.observe(y)
    plan_scurve(0.379, 0.0, 0.05, 0.05, 1.0, 20.0)
    plant.surface.closest([0.5, 0.1])
    warm_loop()


def warm_loop() -> None:
    """Compile (or load) the loop's kernel, which calls the plant's and the estimator's: a pass
    of 30 ms (its refit and focus load from the cache if :func:`warm_sensing` filled it)."""
    from polishbot.control import HSIC
    from polishbot.environment import Surface
    from polishbot.planning import Line, Path, PathLimits, plan_path
    from polishbot.robot import RobotParams
    from polishbot.sim.loop import run_closed_loop
    from polishbot.sim.plant import ArmPlant

    robot = RobotParams()
    plant = ArmPlant(robot, Surface.shell(), compiled=True)
    line = plan_path(Path((Line((0.8, 0.313), (0.8006, 0.313)),)), [0.02], PathLimits(amax=1.0, jmax=20.0))
    hsic = HSIC(6.5, 165.0, 0.0, 1e-3, 20.0, (8.9, 3.0, 0.9, 0.09), (5.0, 2.0, 0.5, 0.1))
    run_closed_loop(robot, plant.surface, line.sample(1e-3), hsic, plant=plant, kernel=True)


def warm_estimator() -> None:
    """Compile (or load) the estimator's update and query for the loop kernel (they call the
    refit: after :func:`warm_refit`, they load it from the cache)."""
    from polishbot.sensing._estimator_kernel import loop_functions

    for function in loop_functions(True):
        function.__wrapper_address__()


def warm_refit() -> None:
    """Compile (or load) the estimator's refit and focus kernels alone: two seconds of synthetic
    readings of a flat wall, the estimate asked for now and then (the rangefinders' kernels are
    left to :func:`warm_cone`)."""
    import math

    from polishbot.sensing.array import Reading
    from polishbot.sensing.estimator import EstimatorConfig, WallEstimator

    est = WallEstimator(EstimatorConfig(noise_std=1e-4), compiled=True)
    for k in range(200):
        t, x = 0.01 * k, 0.5 + 0.002 * k
        readings = []
        for i, tilt in enumerate((0.0, 0.3, -0.3)):  # the three beams at a wall 0.25 m above
            ax, ay = -math.sin(tilt), math.cos(tilt)
            readings.append(
                Reading(i, t, (x, 0.05), (ax, ay), 0.25 / ay + 1e-4 * math.sin(7.0 * k + i), "ok")
            )
        est.update(readings, t)
        if k % 10 == 9:
            est.estimate((x, 0.05), (0.0, 1.0))


def warm_cone() -> None:
    """Compile (or load) the rangefinders' kernels: a cone's range and a ray's, on the shell."""
    from polishbot.environment import Surface
    from polishbot.sensing._cone_kernel import cone_range_kernel, ray_kernel
    from polishbot.sensing.array import COARSE

    wall = Surface.shell()
    cone_range_kernel(wall.vertices, 0.5, 0.05, 0.0, 1.0, 0.1, 0.5, COARSE)
    ray_kernel(wall.vertices, 0.5, 0.0, 0.0, 1.0, 1.0)  # the beams' edge rays


def warm_sensing() -> None:
    """Compile (or load) the rangefinders' and the estimator's kernels: a short scan along the
    shell with the compiled refit."""
    from polishbot.environment import Surface
    from polishbot.sensing._cone_kernel import ray_kernel
    from polishbot.sensing.scan import ScanConfig, scan_surface

    wall = Surface.shell()
    scan_surface(wall, config=ScanConfig(standoff=0.12, speed=2.0, eval_every=10), seed=0)
    ray_kernel(wall.vertices, 0.5, 0.0, 0.0, 1.0, 1.0)  # the beams' edge rays


def start_helper(parallel: bool = True) -> subprocess.Popen[bytes] | None:
    """Start the second process of :func:`warm`, which compiles the estimator's kernels, if
    numba has not cached them, ``parallel`` and the machine has two cores or more; return it
    (None if not started). A caller that starts it early, before its own imports, then passes
    it to :func:`warm`: its imports (2–3 s) overlap the helper's."""
    _, sensing = _dispatchers()
    if not (parallel and (os.cpu_count() or 1) > 1 and not cached(sensing)):
        return None
    # The estimator's refit, then its update and query, which call it; this process meanwhile
    # compiles the rangefinders' kernels, the plant's, the planner's and the loop's, which takes
    # the estimator as first-class functions and so compiles without it.
    from polishbot._early_compile import EarlyHelper, spawn_helper

    return EarlyHelper(spawn_helper()).go()


def warm(parallel: bool = True, load: bool = True, helper: subprocess.Popen[bytes] | None = None) -> float:
    """Compile whichever of the job's kernels numba has not cached: with the sensing's not
    cached, ``parallel`` and two cores or more, the estimator's in a second process (``helper``,
    from :func:`start_helper`, or started here), else here, after the motion's; return the
    seconds it took. With ``load``, then load them all into this process (not counted)."""
    t0 = time.perf_counter()
    motion, sensing = _dispatchers()
    if cached(motion) and cached(sensing):
        if helper is not None:  # (it finds nothing to compile, or has just compiled the last)
            helper.wait()
        took = time.perf_counter() - t0
        if load:  # from the cache: tenths of a second, so that a job timed after does not pay it
            warm_cone()
            warm_motion()
            warm_refit()
            warm_estimator()
        return took
    if helper is None:
        helper = start_helper(parallel)
    warm_cone()
    warm_motion()
    if helper is None:
        warm_refit()
        warm_estimator()
    else:
        # What it failed to cache (or had not cached after ten minutes) compiles at its first
        # call in the job.
        try:
            helper.wait(timeout=600)
        except subprocess.TimeoutExpired:
            helper.kill()
            helper.wait()
    took = time.perf_counter() - t0
    if load and helper is not None:
        # Load the helper's kernels into this process too (from the cache: tenths of a
        # second), so that the job's first samples do not pay for it.
        warm_refit()
        warm_estimator()
    return took
