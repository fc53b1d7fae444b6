"""Benchmark: the default job's real-time factor on the compiled plant and on its reference, the
plant alone both ways, the kernel's cold and warm start, and where the time goes.

In one run, on this machine:

- the default job (the embedded scenario), best of three, with ``[simulation] plant``,
  ``estimator`` and ``loop = "compiled"`` (numba), once with the loop's blocks in the
  interpreter (their reference: the same bits), once with the estimator's numpy reference, and
  once with every reference (plain Python);
- the plant alone over the same number of control samples (a step and an observation each):
  compiled, in a compiled loop as the loop kernel runs it (the floor of any loop built on it)
  and called from Python (numba's dispatch, most of it), and the reference;
- the kernels' start in a fresh process: the plant's cold (an empty numba cache: compiling)
  and warm (the cache filled); every kernel of the job as ``polishbot simulate`` compiles them
  first (:mod:`polishbot.sim.warmup`), on one process and on two, and cached;
- the compiled job's time split: the loop's kernel, what it hands to Python, and the rest
  (three timed runs, the best);
- the job under cProfile (a fourth run), the functions that take the most time.

Target (issue 13): the default job at a real-time factor >= 100.

Run:  python benchmarks/bench_simulate.py
"""

from __future__ import annotations

import cProfile
import io
import math
import os
import pstats
import subprocess
import sys
import tempfile
import time
from typing import Any

import numpy as np
from numba import njit

from polishbot.environment import Surface
from polishbot.robot import inverse_kinematics
from polishbot.sim import _loop_kernel, _plant_kernel, compiled_loop
from polishbot.sim.job import run_job
from polishbot.sim.job.scenario import Scenario, default_scenario_text
from polishbot.sim.plant import ArmPlant

START = (
    "import time; t = time.perf_counter()\n"
    "from polishbot.sim.plant import ArmPlant\n"
    "from polishbot.environment import Surface\n"
    "from polishbot.robot import RobotParams\n"
    "p = ArmPlant(RobotParams(), Surface.shell())\n"
    "y = [0.2, 0.1, -1.4, 0.0, 0.0, 0.0, 0.0, 0.0]\n"
    "p.step_floats(y, (0.0, 0.0, 0.0), 1e-3, 3)\n"
    "p.fast.observe(y)\n"
    "print(time.perf_counter() - t)\n"
)


#: Every kernel of the job compiled (or loaded), as ``polishbot simulate`` does before the job.
WARM_ALL = (
    "import sys, time; t = time.perf_counter()\n"
    "from polishbot.sim.warmup import warm, warm_estimator, warm_motion, warm_sensing\n"
    "warm() if sys.argv[1] == 'parallel' else (warm_motion(), warm_sensing(), warm_estimator())\n"
    "print(time.perf_counter() - t)\n"
)


def _start(cache: str, code: str = START, *args: str) -> float:
    env = {**os.environ, "NUMBA_CACHE_DIR": cache}
    out = subprocess.run(
        [sys.executable, "-c", code, *args], env=env, capture_output=True, text=True, check=True
    )
    return float(out.stdout.strip())


def _best(scenario: Scenario, runs: int) -> tuple[float, object]:
    best, result = float("inf"), None
    for _ in range(runs):
        t0 = time.perf_counter()
        result = run_job(scenario)
        best = min(best, time.perf_counter() - t0)
    return best, result


@njit(cache=False, error_model="numpy")
def _kernel_steps(y: Any, u: Any, P: Any, V: Any, T: Any, hint: Any, n: int, substeps: int) -> float:
    """n observations and steps as the loop kernel makes them (in place, on its own scratch)."""
    obs, scratch = np.zeros(_plant_kernel.OBS_SIZE), np.zeros(_plant_kernel.OBS_SIZE)
    work = np.empty((_plant_kernel.WORK_ROWS, 8))
    for _ in range(n):
        _plant_kernel.observe_into(y, P, V, T, hint, False, obs)
        _plant_kernel.advance(y, u, 1e-3, substeps, P, V, T, hint, work, scratch)
    return float(y[0] + obs[0])


def _plant_in_kernel(scenario: Scenario, n: int, substeps: int) -> float:
    """The compiled plant alone as the loop kernel runs it: from compiled code, no dispatch."""
    plant = ArmPlant(scenario.robot, Surface.shell(x0=scenario.shell.x0_m), compiled=True)
    q = inverse_kinematics(scenario.robot, 0.9, 0.313, 0.0)
    fast = plant.fast
    args = (np.zeros(3), fast._P, fast._V, fast._T, fast._hint)  # type: ignore[attr-defined]
    _kernel_steps(np.concatenate([q, np.zeros(5)]), *args, 10, substeps)
    y = np.concatenate([q, np.zeros(5)])
    t0 = time.perf_counter()
    _kernel_steps(y, *args, n, substeps)
    return time.perf_counter() - t0


def _plant_alone(scenario: Scenario, n: int, substeps: int, compiled: bool) -> float:
    plant = ArmPlant(scenario.robot, Surface.shell(x0=scenario.shell.x0_m), compiled=compiled)
    q = inverse_kinematics(scenario.robot, 0.9, 0.313, 0.0)
    y = [float(v) for v in np.concatenate([q, np.zeros(5)])]
    u = (0.0, 0.0, 0.0)
    plant.step_floats(y, u, 1e-3, substeps)
    t0 = time.perf_counter()
    for _ in range(n):
        y = plant.step_floats(y, u, 1e-3, substeps)
        plant.fast.observe(y)
    return time.perf_counter() - t0


def _split(scenario: Scenario, runs: int = 3) -> tuple[float, dict[str, float]]:
    """Return the job's wall time and its parts: the loop's kernel, the readings' log it hands
    to Python, and the rest (planning, setup, the log's path error, the metrics), timed by
    wrapping those functions (the best of ``runs`` runs)."""
    names = {
        "run": "the loop's kernel (plant, blocks, sensors, estimator)",
        "_readings_log": "the readings' log (numpy)",
    }
    spent = dict.fromkeys(names, 0.0)
    real = {"run": _loop_kernel.run, **{k: getattr(compiled_loop, k) for k in names if k != "run"}}

    def timed(name: str) -> Any:
        def call(*args: Any, **kwargs: Any) -> Any:
            t0 = time.perf_counter()
            try:
                return real[name](*args, **kwargs)
            finally:
                spent[name] += time.perf_counter() - t0

        return call

    best: tuple[float, dict[str, float]] = (math.inf, {})
    try:
        _loop_kernel.run = timed("run")
        for name in names:
            if name != "run":
                setattr(compiled_loop, name, timed(name))
        for _ in range(runs):
            spent.update(dict.fromkeys(names, 0.0))
            t0 = time.perf_counter()
            run_job(scenario)
            total = time.perf_counter() - t0
            if total < best[0]:
                parts = {names[k]: v for k, v in spent.items()}
                parts["the rest (planning, setup, path error, metrics)"] = total - sum(spent.values())
                best = (total, parts)
    finally:
        _loop_kernel.run = real["run"]
        for name in names:
            if name != "run":
                setattr(compiled_loop, name, real[name])
    return best


def main() -> None:
    scenario = Scenario.from_toml_text(default_scenario_text(), "default")
    sim = scenario.simulation
    reference = scenario.model_copy(
        update={"simulation": sim.replace(plant="reference", estimator="reference", loop="reference")}
    )
    ref_estimator = scenario.model_copy(update={"simulation": sim.replace(estimator="reference")})
    ref_loop = scenario.model_copy(update={"simulation": sim.replace(loop="reference")})
    run_job(scenario)  # the kernels loaded (or compiled) once
    wall, result = _best(scenario, 3)
    wall_loop, _ = _best(ref_loop, 1)
    wall_ref, _ = _best(reference, 1)
    wall_est, _ = _best(ref_estimator, 1)
    assert result is not None
    log = result.log  # type: ignore[attr-defined]
    sim_time, n = float(log.t[-1]), len(log.t)
    substeps = result.steps.substeps if result.steps is not None else 1  # type: ignore[attr-defined]
    plant_c = _plant_alone(scenario, n, substeps, True)
    plant_k = _plant_in_kernel(scenario, n, substeps)
    plant_r = _plant_alone(scenario, n, substeps, False)
    with tempfile.TemporaryDirectory() as cache:
        cold = _start(cache)
        warm = _start(cache)
    with tempfile.TemporaryDirectory() as cache:
        all_one = _start(cache, WARM_ALL, "serial")
    with tempfile.TemporaryDirectory() as cache:
        all_two = _start(cache, WARM_ALL, "parallel")
        all_warm = _start(cache, WARM_ALL, "parallel")
    print(f"default job, {sim_time:.2f} s simulated ({n} control samples, {substeps} RK4 substeps each):")
    rows = (
        ("compiled loop, plant, estimator", wall, "best of 3"),
        ("the loop's reference blocks", wall_loop, "once"),
        ("the estimator's reference", wall_est, "once"),
        ("every reference", wall_ref, "once"),
    )
    for name, seconds, how in rows:
        print(f"  {name:<31} {seconds:6.2f} s wall ({how}), real-time factor {sim_time / seconds:6.1f}")
    print(f"  ratio: the compiled job takes {wall / wall_loop:.2f}x the time of the loop's reference blocks")
    print(f"  ratio: the compiled job takes {wall / wall_ref:.2f}x the time of every reference")
    print("plant alone (a step and an observation per sample, same samples):")
    print(f"  compiled, in a kernel's loop: {plant_k:6.2f} s ({plant_k / n * 1e6:5.1f} µs per sample)")
    print(f"  compiled, called from Python: {plant_c:6.2f} s ({plant_c / n * 1e6:5.1f} µs per sample)")
    print(
        f"  reference:                    {plant_r:6.2f} s ({plant_r / n * 1e6:5.1f} µs per sample), "
        f"{plant_r / plant_c:.1f}x the compiled called from Python"
    )
    print(f"  the compiled job takes {wall / plant_k:.1f}x the compiled plant alone in a kernel's loop")
    print(f"the plant's kernels, a fresh process: cold (compiling) {cold:.2f} s, warm (cached) {warm:.2f} s")
    print(
        f"every kernel of the job (polishbot.sim.warmup): cold {all_one:.2f} s on one process, "
        f"{all_two:.2f} s on two (the estimator in a second one); cached {all_warm:.2f} s"
    )
    print("target (issue 13): real-time factor >= 100")
    total, parts = _split(scenario)
    print(f"the compiled job's time, split (best of 3 timed runs; {total:.2f} s in all):")
    for name, seconds in parts.items():
        print(f"  {name:<44} {seconds:6.3f} s ({seconds / total:5.1%})")
    prof = cProfile.Profile()
    prof.enable()
    run_job(scenario)
    prof.disable()
    out = io.StringIO()
    pstats.Stats(prof, stream=out).sort_stats("tottime").print_stats(14)
    print("where the time goes (a fourth run, under cProfile):")
    print(out.getvalue())


if __name__ == "__main__":
    main()
