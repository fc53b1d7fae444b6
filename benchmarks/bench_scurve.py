"""Benchmark: S-curve planning per profile, single call and batched, beside Ruckig.

Ruckig's Python ``calculate`` (offline, state to state, one degree of freedom) plans the same
seeded random cases in the same run, timed in turn with ours. Both of ours run the planner's
compiled kernels (numba; the batch vectorized, on as many threads as cores from 2048 rows a
thread), loaded before the clock starts. The batch is timed into new arrays and into an earlier
batch's (``out=``).
Targets (issue 13): a single call (Python floats in, the profile out) no slower than Ruckig's
``calculate`` with its input filled; batched >= 20x Ruckig's per-profile rate.

Run:  python benchmarks/bench_scurve.py
"""

from __future__ import annotations

import sys
from collections.abc import Callable
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import fmt, interleaved, per_call

from polishbot.planning import min_ramp_distance, plan_scurve, plan_scurve_batch

try:
    import ruckig
except ImportError:  # pragma: no cover
    ruckig = None


def make_cases(n: int, seed: int = 0) -> np.ndarray:
    """Return n random feasible cases (L, v0, vf, vmax, amax, jmax) of every kind."""
    rng = np.random.default_rng(seed)
    vmax = rng.uniform(0.01, 1.0, n)
    amax = rng.uniform(0.1, 5.0, n)
    jmax = rng.uniform(1.0, 200.0, n)
    v0 = rng.uniform(0, 1, n) * vmax * (rng.random(n) < 0.75)
    vf = rng.uniform(0, 1, n) * vmax * (rng.random(n) < 0.75)
    d_min = np.array(
        [min_ramp_distance(min(a, b), max(a, b), c, d) for a, b, c, d in zip(v0, vf, amax, jmax, strict=True)]
    )
    length = d_min + 10 ** rng.uniform(-5, 0.5, n)
    return np.column_stack([length, v0, vf, vmax, amax, jmax])


def main() -> None:
    n = 10_000
    cases = make_cases(n)
    big = np.tile(cases, (10, 1))
    plan_scurve(*cases[0])  # the kernels loaded (or compiled) before the clock starts
    plan_scurve_batch(*cases[:2].T)
    rows_py = cases.tolist()
    columns, columns_big = cases.T, big.T
    reused = plan_scurve_batch(*columns)
    reused_big = plan_scurve_batch(*columns_big)

    def ours() -> None:
        for c in rows_py:
            plan_scurve(*c)

    sides: dict[str, Callable[[], object]] = {
        "single": ours,
        "batch": lambda: plan_scurve_batch(*columns),
        "batch_out": lambda: plan_scurve_batch(*columns, out=reused),
        "batch_big": lambda: plan_scurve_batch(*columns_big),
        "batch_big_out": lambda: plan_scurve_batch(*columns_big, out=reused_big),
    }
    bare = None
    if ruckig is not None:
        inp = ruckig.InputParameter(1)
        otg = ruckig.Ruckig(1)
        traj = ruckig.Trajectory(1)
        inp.current_acceleration = [0.0]
        inp.target_acceleration = [0.0]
        inp.min_velocity = [0.0]

        def theirs() -> None:
            for length, v0, vf, vmax, amax, jmax in rows_py:
                inp.current_position = [0.0]
                inp.current_velocity = [v0]
                inp.target_position = [length]
                inp.target_velocity = [vf]
                inp.max_velocity = [vmax]
                inp.max_acceleration = [amax]
                inp.max_jerk = [jmax]
                otg.calculate(inp, traj)

        sides["theirs"] = theirs

    # Every side in turn, round after round, the best of each: this machine's speed drifts by
    # tens of per cent within a minute, and the sides should see the same machine.
    best = interleaved(sides, rounds=7)
    ref = best["theirs"] / n if ruckig is not None else None
    if ruckig is not None:
        bare = per_call(lambda: otg.calculate(inp, traj))
    paper = per_call(lambda: plan_scurve(0.379, 0.0, 0.05, 0.05, 1.0, 20.0))

    print(f"S-curve planning, {n} random feasible cases; Ruckig {getattr(ruckig, '__version__', 'n/a')}")
    print(f"{'case':<52}{'per profile':>14}{'vs Ruckig':>12}")
    rows = [
        ("plan_scurve, single call (random cases)", best["single"] / n),
        ("plan_scurve, single call (Table 2, section 1)", paper),
        ("plan_scurve_batch, N = 1e4, new arrays", best["batch"] / n),
        ("plan_scurve_batch, N = 1e4, out= an earlier batch", best["batch_out"] / n),
        ("plan_scurve_batch, N = 1e5, new arrays", best["batch_big"] / len(big)),
        ("plan_scurve_batch, N = 1e5, out= an earlier batch", best["batch_big_out"] / len(big)),
    ]
    if ref is not None:
        rows.append(("ruckig calculate (input filled per case)", ref))
        rows.append(("ruckig calculate only (one input, repeated)", bare))
    for name, t in rows:
        ratio = f"{ref / t:10.2f}x" if ref else "       n/a"
        print(f"{name:<52}{fmt(t):>14}{ratio:>12}")
    print("vs Ruckig = Ruckig's time per profile, input filled per case, / ours (higher is faster)")
    print("targets (issue 13): single call no slower than Ruckig (>= 1x); batched >= 20x Ruckig's rate")
    print("new arrays: the results' 184 bytes a section in fresh memory, which this system maps page by page")


if __name__ == "__main__":
    main()
