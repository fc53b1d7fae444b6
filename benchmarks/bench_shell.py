"""The default job's real-time factor with the wall as the thin shell (steel, 3 mm, cached)
against the same job on the one constant [wall_mode], run in turn (best of five each); and a new
geometry's solve, timed. The issue's targets: the shell costs at most 20 % of the real-time
factor; a new geometry solves in at most 60 s on 2 cores.

Run:  python benchmarks/bench_shell.py
"""

from __future__ import annotations

import os
import tempfile
import time
import tomllib

from polishbot.shell import solve_shell
from polishbot.sim.job import run_job
from polishbot.sim.job.scenario import Scenario, default_scenario_text
from polishbot.sim.job.wall import shell_spec


def main() -> None:
    os.environ.setdefault("POLISHBOT_SHELL_CACHE", tempfile.mkdtemp(prefix="polishbot-shell-"))
    base = tomllib.loads(default_scenario_text())
    shell = {**base, "shell": {**base["shell"], "thickness_m": 0.003}}
    cases = {name: Scenario.model_validate(doc) for name, doc in (("wall_mode", base), ("shell", shell))}
    spec = shell_spec(cases["shell"])
    assert spec is not None
    t0 = time.perf_counter()
    solve_shell(spec, use_cache=False)
    print(
        f"a new geometry's solve (the default vessel, steel 3 mm): {time.perf_counter() - t0:.2f} s"
        " (target <= 60 s)"
    )
    for sc in cases.values():
        run_job(sc)  # compiled, and the shell cached
    best = dict.fromkeys(cases, float("inf"))
    sim_time = {}
    for _ in range(5):
        for name, sc in cases.items():
            t0 = time.perf_counter()
            res = run_job(sc)
            best[name] = min(best[name], time.perf_counter() - t0)
            sim_time[name] = float(res.log.t[-1])
    rtf = {name: sim_time[name] / best[name] for name in cases}
    for name in cases:
        print(f"{name:>9}: real-time factor {rtf[name]:.1f} (best of 5, {best[name]:.3f} s)")
    print(
        f"the shell's cost: {100 * (1 - rtf['shell'] / rtf['wall_mode']):.1f} % of the real-time factor"
        " (target <= 20 %)"
    )


if __name__ == "__main__":
    main()
