"""Benchmark: inverse and forward dynamics, single call and batched, beside Pinocchio.

Pinocchio's ``rnea`` and ``aba`` run on the same states in the same run, timed in turn with
ours (relative joint coordinates, the same point-mass chain as tests/robot/test_pinocchio.py).
Pinocchio has no batched Python call, so the batch rows compare with its single call. Ours run the compiled
kernels (numba; a batch on as many threads as cores, from 2048 rows a thread), loaded before the
clock starts.

Targets (issue 13): a single call <= 1x Pinocchio's Python call; batched <= 0.1 µs per state.

Run:  python benchmarks/bench_dynamics.py
"""

from __future__ import annotations

import sys
from collections.abc import Callable
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from _common import fmt, interleaved, per_call

from polishbot.robot import RobotParams, forward_dynamics, inverse_dynamics

try:
    import pinocchio as pin
    from tests.robot.test_pinocchio import T, pinocchio_model
except ImportError:  # pragma: no cover
    pin = None


def main() -> None:
    p = RobotParams()
    rng = np.random.default_rng(0)
    n = 10_000
    q = np.column_stack([rng.uniform(0, 1.5, n), rng.uniform(-np.pi, np.pi, (n, 2))])
    qd = rng.uniform(-2, 2, (n, 3))
    qdd = rng.uniform(-10, 10, (n, 3))
    tau = inverse_dynamics(p, q, qd, qdd)  # the kernels loaded (or compiled) before the clock
    forward_dynamics(p, q[:2], qd[:2], tau[:2])
    inverse_dynamics(p, q[0], qd[0], qdd[0])
    forward_dynamics(p, q[0], qd[0], tau[0])
    q1, qd1, qdd1, tau1 = q[0].copy(), qd[0].copy(), qdd[0].copy(), tau[0].copy()

    rows: list[tuple[str, float, float | None]] = []
    singles: dict[str, Callable[[], object]] = {
        "id": lambda: inverse_dynamics(p, q1, qd1, qdd1),
        "fd": lambda: forward_dynamics(p, q1, qd1, tau1),
    }
    if pin is not None:
        model = pinocchio_model(p.replace(c1=0.0, c2=0.0, c3=0.0))
        data = model.createData()
        tinv = np.linalg.inv(T)
        qr, vr, ar = tinv @ q1, tinv @ qd1, tinv @ qdd1
        ur = np.array([tau1[0], tau1[1] + tau1[2], tau1[2]])
        singles["rnea"] = lambda: pin.rnea(model, data, qr, vr, ar)
        singles["aba"] = lambda: pin.aba(model, data, qr, vr, ur)
    best = interleaved(singles)  # ours and Pinocchio's in turn, on the same machine
    t_id1, t_fd1 = best["id"], best["fd"]
    ref_id, ref_fd = best.get("rnea"), best.get("aba")
    t_idn = per_call(lambda: inverse_dynamics(p, q, qd, qdd)) / n
    t_fdn = per_call(lambda: forward_dynamics(p, q, qd, tau)) / n

    rows.append(("inverse_dynamics, single call", t_id1, ref_id))
    rows.append(("forward_dynamics, single call", t_fd1, ref_fd))
    rows.append(("inverse_dynamics, batch N=1e4, per state", t_idn, ref_id))
    rows.append(("forward_dynamics, batch N=1e4, per state", t_fdn, ref_fd))

    print(f"polishbot dynamics vs Pinocchio {getattr(pin, '__version__', '(not installed)')}")
    print(f"{'case':<44}{'polishbot':>12}{'pinocchio':>12}{'ratio':>9}")
    for name, ours, ref in rows:
        ratio = f"{ours / ref:8.2f}x" if ref else "      n/a"
        ref_s = fmt(ref) if ref else "n/a"
        print(f"{name:<44}{fmt(ours):>12}{ref_s:>12}{ratio}")
    print("ratio = polishbot time / Pinocchio single Python call (lower is better)")
    print("targets (issue 13): single call <= 1x Pinocchio; batch <= 0.1 µs per state")


if __name__ == "__main__":
    main()
