"""The default job on drives of a few kinds ([actuators]): the current loops' bandwidth, the
torque ripple, the joints' dry friction, and that friction fed forward by the joint loops
([control] friction_feedforward, as believed: [model_error] friction); the path error RMS, the
force error RMS and the RK4 steps the plant took. docs/simulation.md ("Drives") quotes it.

Run:  python tools/drive_cases.py
"""

from __future__ import annotations

from typing import Any

from polishbot.sim.job import run_job
from polishbot.sim.job.scenario import Scenario, default_scenario_text

#: The friction of the feed-forward's cases: 40 N, 4 and 1 N·m (+30 % static).
DRY = {"coulomb_friction": (40.0, 4.0, 1.0), "static_friction": (52.0, 5.2, 1.3)}
#: (name, [control] friction_feedforward, [model_error] friction)
FED: tuple[tuple[str, bool, float], ...] = (
    ("dry friction 40 N, 4, 1 N·m, not fed forward", False, 0.0),
    ("  the same, fed forward exactly", True, 0.0),
    ("  the same, fed forward believing twice the real", True, -0.5),
)

CASES: tuple[tuple[str, dict[str, Any]], ...] = (
    ("ideal torque sources", {}),
    ("current loops at 300 Hz", {"torque_bandwidth_Hz": (300.0, 300.0, 300.0)}),
    ("current loops at 50 Hz", {"torque_bandwidth_Hz": (50.0, 50.0, 50.0)}),
    (
        "ripple 2 % (5 mm, 0.01 rad)",
        {"torque_ripple": (0.02, 0.02, 0.02), "ripple_period": (0.005, 0.01, 0.01)},
    ),
    (
        "dry friction 20 N, 2, 0.5 N·m (+30 % static)",
        {"coulomb_friction": (20.0, 2.0, 0.5), "static_friction": (26.0, 2.6, 0.65)},
    ),
)


def main() -> None:
    base = Scenario.from_toml_text(default_scenario_text("ideal"), "default")
    print(f"{'drives':46s} {'status':10s} {'path RMS':>9s} {'force RMS':>10s} {'RK4 steps':>9s}")
    for name, keys in CASES:
        show(name, run_job(base.model_copy(update={"actuators": base.actuators.replace(**keys)})))
    for name, fed, error in FED:
        sc = base.replace(
            actuators=base.actuators.replace(**DRY),
            control=base.control.replace(friction_feedforward=fed),
            model_error=base.model_error.replace(friction=error),
        )
        show(name, run_job(sc))


def show(name: str, r: Any) -> None:
    m = r.metrics
    reason = m["abort_reason"]
    status = m["status"] if reason is None else f"{m['status']} ({reason['what']})"
    print(
        f"{name:46s} {status:10s} {m['path_error_rms_mm']:7.3f} mm {m['force_error_rms_N']:8.3f} N"
        f" {r.steps.substeps if r.steps is not None else 0:9d}"
    )


if __name__ == "__main__":
    main()
