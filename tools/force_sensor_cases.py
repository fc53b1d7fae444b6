"""The default job with the force sensor of a few settings, beside the ideal cell (the controller
reading F_n itself): the true force's mean offset from F_d and its error RMS over the polishing,
the measured force's, and how the job ended. docs/simulation.md ("The force sensor") quotes it.

Run:  python tools/force_sensor_cases.py
"""

from __future__ import annotations

from typing import Any

import numpy as np

from polishbot.sim.job import run_job
from polishbot.sim.job.scenario import Scenario, default_scenario_text

CASES: tuple[tuple[str, dict[str, Any]], ...] = (
    ("ideal cell (no sensor)", {"enabled": False}),
    ("a perfect sensor", {"enabled": True}),
    ("bias 2 N", {"enabled": True, "bias_N": 2.0}),
    ("noise σ 0.5 N", {"enabled": True, "noise_std_N": 0.5}),
    (
        "tool 0.2 kg, weight and inertia compensated",
        {"enabled": True, "tool_mass_kg": 0.2, "compensate_inertia": True},
    ),
    ("tool 0.2 kg, weight compensated only", {"enabled": True, "tool_mass_kg": 0.2}),
    ("latency 5 ms", {"enabled": True, "latency_s": 0.005}),
)


def main() -> None:
    base = Scenario.from_toml_text(default_scenario_text("ideal"), "default")
    fd = base.control.desired_force_N
    print(
        f"{'case':46s} {'status':10s} {'F_n - F_d':>10s} {'RMS F_n':>8s} {'F^ - F_n':>9s} {'std F^-F_n':>10s}"
        f" {'gain':>5s}"
    )
    for name, keys in CASES:
        s = base.model_copy(update={"force_sensor": base.force_sensor.replace(**keys)})
        r = run_job(s)
        log, pol = r.log, r.log.polishing
        status = r.metrics["status"]
        if not pol.any():
            why = r.metrics.get("abort_reason") or {}
            print(f"{name:46s} {status:10s} before the polishing: {why.get('message', '')}")
            continue
        fn, fm = log.normal_force[pol], log.measured_force[pol]
        rms = float(np.sqrt(np.mean((fn - fd) ** 2)))
        gain = float(log.gain_scale[-1]) if log.gain_scale is not None else 1.0
        print(
            f"{name:46s} {status:10s} {np.mean(fn) - fd:+10.3f} {rms:8.3f} {np.mean(fm - fn):+9.3f}"
            f" {np.std(fm - fn):10.3f} {gain:5.2f}"
        )
    print(
        "N; over the polishing rows (a stopped job: those before the stop); RMS F_n of F_n - F_d;"
        " gain: the force loop's at the end (below 1: the chatter observer backed it off)"
    )


if __name__ == "__main__":
    main()
