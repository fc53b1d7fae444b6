"""Benchmark: the real-time factor of the default job, and where the time goes.

Runs the embedded default scenario (the shell, head–cylinder–head) once under cProfile, then
prints the real-time factor (simulated seconds per wall second) and the functions that take the
most time. Reference in the same run: the plant alone (RK4 at the scenario's substeps per 1 ms,
the loop's plain-float path) over the same number of control samples, the floor of any closed
loop built on it.

Target (issue 6): real-time factor >= 20.

Run:  python benchmarks/bench_simulate.py
"""

from __future__ import annotations

import cProfile
import io
import pstats
import time

import numpy as np

from polishbot.environment import Surface
from polishbot.robot import inverse_kinematics
from polishbot.sim.job import run_job
from polishbot.sim.plant import ArmPlant
from polishbot.sim.scenario import Scenario, default_scenario_text


def main() -> None:
    scenario = Scenario.from_toml_text(default_scenario_text(), "default")
    t0 = time.perf_counter()
    result = run_job(scenario)
    wall = time.perf_counter() - t0
    prof = cProfile.Profile()
    prof.enable()
    run_job(scenario)
    prof.disable()
    sim_time = float(result.log.t[-1])
    n = len(result.log.t)

    plant = ArmPlant(scenario.robot, Surface.shell(x0=scenario.shell.x0_m))
    q = inverse_kinematics(scenario.robot, 0.9, 0.313, 0.0)
    y = [float(v) for v in np.concatenate([q, np.zeros(5)])]
    u = (0.0, 0.0, 0.0)
    substeps = result.steps.substeps if result.steps is not None else 1
    t1 = time.perf_counter()
    for _ in range(n):
        y = plant.step_floats(y, u, 1e-3, substeps)
        plant.fast.observe(y)
    plant_wall = time.perf_counter() - t1

    rtf = sim_time / wall
    print(f"default job: {sim_time:.2f} s simulated in {wall:.2f} s wall: real-time factor {rtf:.2f}")
    print(
        f"plant alone, {n} steps of {substeps} RK4 substep(s) and an observation: {plant_wall:.2f} s: "
        f"real-time factor {sim_time / plant_wall:.2f}; the job takes {wall / plant_wall:.2f}x the plant"
    )
    print(f"per control sample: job {wall / n * 1e6:.0f} µs, plant {plant_wall / n * 1e6:.0f} µs")
    print("target: real-time factor >= 20")
    out = io.StringIO()
    print("where the time goes (a second run, under cProfile):")
    pstats.Stats(prof, stream=out).sort_stats("tottime").print_stats(12)
    print(out.getvalue())


if __name__ == "__main__":
    main()
