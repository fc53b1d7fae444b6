#!/usr/bin/env python3
"""Print HSIC's mean error at the calibrated amplitudes A* under each reading of the paper's
open points (the table of docs/reproduction.md). Mean |r − y| in mm.

Usage:  python tools/hsic_readings.py
"""

from __future__ import annotations

from polishbot.control import HSIC, run_loop
from polishbot.control.example import PAPER, paper_plant, reference_signal, reproduce_hsic

READINGS: list[tuple[str, dict[str, str]]] = [
    ("default", {}),
    ('rate="per_second"', {"rate": "per_second"}),
    ('derivative="per_sample"', {"derivative": "per_sample"}),
    ('integrate="in_pid_mode"', {"integrate": "in_pid_mode"}),
    ('clamp="none"', {"clamp": "none"}),
    ('first_difference="zero"', {"first_difference": "zero"}),
    ('form="incremental"', {"form": "incremental"}),
]


def main() -> None:
    calibrated = {str(c["reference"]): float(c["amplitude"]) for c in reproduce_hsic()["calibrated"]}
    p = PAPER
    print(f"{'reading':<28}" + "".join(f"{ref:>10}" for ref in calibrated))
    for name, opts in READINGS:
        row = []
        for ref, amp in calibrated.items():
            c = HSIC(p.kp, p.ki, p.kd, p.dt, p.u_max, p.e_thresholds, p.de_thresholds, **opts)  # type: ignore[arg-type]
            row.append(run_loop(c, paper_plant(), reference_signal(ref, amp)).mae)
        print(f"{name:<28}" + "".join(f"{v:>10.3f}" for v in row))


if __name__ == "__main__":
    main()
