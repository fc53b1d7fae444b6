#!/usr/bin/env python3
"""Grid search of the force loop's gains on the default job, per controller, so that each
controller is compared at gains chosen the same way (the paper gives none for the force loop).

Prints, for each (controller, K_p, K_i, error thresholds), the job's status (a job the
supervisor stopped is marked, with the limit that stopped it), force error RMS and max [N] and
its force-excursion count; the best row per controller (least RMS, completed, no excursion)
last. The default scenario's gains come from this search (docs/results.md).

Usage:  python tools/tune_force_loop.py [--controllers pid,hsic,extended-hsic] [--jobs 2]
"""

from __future__ import annotations

import argparse
import itertools
from concurrent.futures import ProcessPoolExecutor
from typing import Any

from polishbot.sim.job import run_job
from polishbot.sim.scenario import Scenario, default_scenario_text

KP = (0.05, 0.1, 0.2, 0.4)
KI = (10.0, 20.0, 40.0, 80.0, 160.0, 320.0)
E_TH = ((30.0, 15.0, 5.0, 1.0), (30.0, 10.0, 3.0, 0.3))


def one(args: tuple[str, float, float, tuple[float, float, float, float]]) -> tuple[Any, ...]:
    controller, kp, ki, e_th = args
    base = Scenario.from_toml_text(default_scenario_text())
    c = base.control
    if controller == "pid":
        control = c.replace(controller=controller, pid=c.pid.replace(kp=kp, ki=ki))
    elif controller == "hsic":
        control = c.replace(controller=controller, hsic=c.hsic.replace(kp=kp, ki=ki, e_thresholds_N=e_th))
    else:
        gains = c.extended_hsic.replace(kp=kp, ki=ki, e_thresholds_N=e_th)
        control = c.replace(controller=controller, extended_hsic=gains)
    m = run_job(base.model_copy(update={"control": control})).metrics
    stopped = m["abort_reason"]["what"] if m["abort_reason"] else ""
    return (
        controller,
        kp,
        ki,
        e_th,
        m["force_error_rms_N"] if m["force_error_rms_N"] is not None else float("nan"),
        m["force_error_max_N"] if m["force_error_max_N"] is not None else float("nan"),
        m["faults"]["force_excursion"],
        stopped,
    )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--controllers", default="pid,hsic,extended-hsic")
    ap.add_argument("--jobs", type=int, default=2)
    args = ap.parse_args()
    grid = []
    for controller in args.controllers.split(","):
        thresholds = E_TH if controller != "pid" else E_TH[:1]  # PID has no thresholds
        grid += [(controller, kp, ki, th) for kp, ki, th in itertools.product(KP, KI, thresholds)]
    best: dict[str, tuple[Any, ...]] = {}
    print(
        f"{'controller':<14}{'Kp':>7}{'Ki':>7}  {'e thresholds [N]':<24}{'RMS [N]':>9}{'max [N]':>9}{'exc.':>6}"
        "  stopped by"
    )
    with ProcessPoolExecutor(args.jobs) as pool:
        for row in pool.map(one, grid):
            c, kp, ki, th, rms, mx, exc, stopped = row
            print(f"{c:<14}{kp:>7g}{ki:>7g}  {th!s:<24}{rms:>9.3f}{mx:>9.2f}{exc:>6}  {stopped}", flush=True)
            if exc == 0 and not stopped and (c not in best or rms < best[c][4]):
                best[c] = row
    print("\nbest (least RMS without a force excursion):")
    for c, row in best.items():
        print(f"  {c}: Kp = {row[1]:g}, Ki = {row[2]:g}, e thresholds = {row[3]}: RMS {row[4]:.3f} N")


if __name__ == "__main__":
    main()
