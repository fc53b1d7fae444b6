"""Benchmark: the loop's blocks compiled against their interpreted reference, in the same run.

- the default job on the interpreted loop (``[simulation] loop = "reference"``; the compiled loop
  runs these blocks' source inside its own kernel) with the joint block and the supervisor
  compiled and interpreted, five runs of each in turn, the best of each;
- one supervisor step, compiled and interpreted;
- the beam's edge rays (a beam with no wall vertex inside: the small shell of the spiral's
  tests, seen past its end), compiled and through ``Surface.intersect_ray``.

Run:  python benchmarks/bench_blocks.py
"""

from __future__ import annotations

import math
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import fmt, per_call
from polishbot.sensing._cone_kernel import edge_rays

from polishbot.environment import Surface
from polishbot.sensing.array import _edge_only
from polishbot.sim import closed_loop
from polishbot.sim.job import run_job
from polishbot.sim.job.scenario import Scenario, default_scenario_text
from polishbot.sim.loop.blocks.joints import JointBlock
from polishbot.sim.loop.blocks.supervisor import Supervisor, SupervisorLimits


def _job_ab(rounds: int = 5) -> tuple[float, float]:
    scenario = Scenario.from_toml_text(default_scenario_text(), "default")
    scenario = scenario.model_copy(update={"simulation": scenario.simulation.replace(loop="reference")})
    run_job(scenario)  # the kernels loaded
    best = {True: math.inf, False: math.inf}
    for _ in range(rounds):
        for compiled in (True, False):
            # The loop builds its blocks by these names; each variant forces the flag.
            closed_loop.JointBlock = lambda r, m, b, d, q, _c=None, c=compiled: JointBlock(r, m, b, d, q, c)  # type: ignore[misc]
            closed_loop.Supervisor = lambda lim, _c=None, c=compiled: Supervisor(lim, c)  # type: ignore[misc]
            t0 = time.perf_counter()
            run_job(scenario)
            best[compiled] = min(best[compiled], time.perf_counter() - t0)
    closed_loop.JointBlock, closed_loop.Supervisor = JointBlock, Supervisor  # type: ignore[misc]
    return best[True], best[False]


def main() -> None:
    on, off = _job_ab()
    print("default job, the joint block and the supervisor (5 runs of each in turn, best of each):")
    print(f"  compiled {on:.2f} s, interpreted {off:.2f} s: compiled takes {on / off:.2f}x")

    limits = SupervisorLimits(
        force_max=40.0, penetration_max=0.002, tool_angle_max=0.2, contact_loss_s=0.03,
        joint_ranges=((0.0, 1.5), (-1.2, 1.5), (-3.5, 0.5)),
    )  # fmt: skip
    args = (0.0, "polish", (0.7, 0.5, -1.2), 20.0, 0.0, 0.0, 0.9, 0.25, 0.0, True, 0.0)
    sup_c, sup_i = Supervisor(limits, compiled=True), Supervisor(limits, compiled=False)
    t_c = per_call(lambda: sup_c.step(*args))  # type: ignore[arg-type]
    t_i = per_call(lambda: sup_i.step(*args))  # type: ignore[arg-type]
    print(f"one supervisor step: compiled {fmt(t_c)}, interpreted {fmt(t_i)} ({t_c / t_i:.2f}x)")

    wall = Surface.shell(radius=0.12, cylinder_length=0.05, x0=0.6)
    face, axis = np.array([0.3, 0.05]), np.array([-1.0, 0.2]) / math.hypot(1.0, 0.2)  # past the end
    alpha = math.radians(8.0)
    e_c = per_call(lambda: edge_rays(wall.vertices, face[0], face[1], axis[0], axis[1], alpha, 1.5))
    e_i = per_call(lambda: _edge_only(wall, face, axis, alpha, 1.5))
    n = len(wall.vertices)
    print(f"a beam's edge rays ({n} vertices): compiled {fmt(e_c)}, by intersect_ray {fmt(e_i)}")
    print(f"  compiled takes {e_c / e_i:.2f}x")


if __name__ == "__main__":
    main()
