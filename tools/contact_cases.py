"""The contact laws on one job: the linear pad, and Hertz's sphere (a steel tool; a soft cover
on a stiff backing), on the model's defaults (the ideal cell, the one [wall_mode]); the force
error RMS, the contact radius and the peak pressure. docs/simulation.md ("Hertz contact")
quotes it.

Run:  python tools/contact_cases.py
"""

from __future__ import annotations

from typing import Any

from polishbot.sim.job import run_job
from polishbot.sim.job.scenario import Scenario

CASES: tuple[tuple[str, dict[str, Any]], ...] = (
    ("linear, 50 kN/m pad", {}),
    ("hertz, a steel tool, the 50 kN/m pad in series", {"law": "hertz"}),
    (
        "hertz, a polyurethane cover (E 20 MPa, ν 0.45) on a 1 MN/m backing",
        {"law": "hertz", "tool_modulus_Pa": 2e7, "tool_poisson_ratio": 0.45, "stiffness": 1e6},
    ),
)


def main() -> None:
    print("| contact | status | force error RMS [N] | contact radius [mm] | peak pressure [MPa] |")
    print("|---|---|---|---|---|")
    for name, keys in CASES:
        m = run_job(Scenario.model_validate({"contact": keys})).metrics
        radius = "—" if m["contact_radius_mm"] is None else f"{m['contact_radius_mm']:.2f}"
        peak = "—" if m["peak_pressure_MPa"] is None else f"{m['peak_pressure_MPa']:.3g}"
        print(f"| {name} | {m['status']} | {m['force_error_rms_N']:.4f} | {radius} | {peak} |")


if __name__ == "__main__":
    main()
