"""Benchmark: one control period of the plant (``advance``: RK4 in 4 steps, the contact at each
of its 16 evaluations) and one observation (``observe``), called from a compiled loop as the
closed loop calls them; alongside, their reference: the same kernels in the interpreter.

The arm is the default robot's, near the default job's shell (``Surface.shell()``), in contact.
Each figure is the best of five timings of a compiled loop of 200 000 calls (the interpreted:
2000), in ns per call.

Run:  python benchmarks/bench_plant.py
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

import numpy as np

from polishbot import plugins
from polishbot.environment import Surface
from polishbot.kernels import Fn, call, kernel
from polishbot.layout import new
from polishbot.robot import RobotParams
from polishbot.sim.plant.arm import N_Y, OBS, WORK_ROWS, ArmPlant, advance, observe, plant_state


@kernel
def periods(n: int, y: np.ndarray, y0: np.ndarray, u: np.ndarray, dt: float, sub: int, P: np.ndarray,
            inputs: np.ndarray, cp: np.ndarray, law: Any, V: np.ndarray, T: np.ndarray, hint: np.ndarray,
            W: np.ndarray, obs: np.ndarray) -> None:  # fmt: skip
    """Advance y by ``n`` periods, each from y0 (the same period again and again)."""
    for _ in range(n):
        for i in range(y.shape[0]):
            y[i] = y0[i]
        advance(y, u, dt, sub, P, inputs, cp, law, V, T, hint, W, obs)


@kernel
def observations(n: int, y: np.ndarray, P: np.ndarray, inputs: np.ndarray, cp: np.ndarray, law: Any,
                 V: np.ndarray, T: np.ndarray, hint: np.ndarray, obs: np.ndarray) -> None:  # fmt: skip
    """Observe y ``n`` times, the nearest point searched afresh every tenth (as the loop does)."""
    for i in range(n):
        observe(y, P, inputs, cp, law, V, T, hint, i % 10 == 0, obs)


def best_ns(run: Callable[[int], None], n: int) -> float:
    """Return the best of five timings of ``run(n)``, per call [ns]."""
    run(2)
    best = np.inf
    for _ in range(5):
        t0 = time.perf_counter()
        run(n)
        best = min(best, time.perf_counter() - t0)
    return float(best / n * 1e9)


def main() -> None:
    plant = ArmPlant(RobotParams(), Surface.shell())
    y0 = plant_state([0.0, 0.3, -0.5])
    y, u = y0.copy(), np.array([1.0, 0.5, -0.2])
    law = Fn(plugins.CONTACT_FORCE, plant.law.force)
    common = (plant.params, plant.inputs, plant.law_params, law, plant.vertices, plant.tangents, plant.hint)
    work, obs = np.empty((WORK_ROWS, N_Y)), new(OBS)

    def step(compiled: bool) -> Callable[[int], None]:
        return lambda n: call(periods, n, y, y0, u, 1e-3, 4, *common, work, obs, compiled=compiled)

    def look(compiled: bool) -> Callable[[int], None]:
        return lambda n: call(observations, n, y0, *common, obs, compiled=compiled)

    print("the plant's kernels, ns per call (best of 5)")
    print(f"{'kernel':42s} {'compiled':>10s} {'interpreted':>12s} {'ratio':>8s}")
    for name, make in (("advance: a period, RK4 in 4 steps", step), ("observe", look)):
        c, i = best_ns(make(True), 200_000), best_ns(make(False), 2000)
        print(f"{name:42s} {c:10.0f} {i:12.0f} {c / i:8.4f}")
    print("ratio = compiled / interpreted (the same source; lower is faster)")


if __name__ == "__main__":
    main()
