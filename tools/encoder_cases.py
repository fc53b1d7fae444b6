"""The default job on encoders of a few resolutions ([actuators]): the path error RMS and the
force error RMS. docs/simulation.md ("Encoders") quotes it.

Run:  python tools/encoder_cases.py
"""

from __future__ import annotations

import math
from typing import Any

from polishbot.sim.job import run_job
from polishbot.sim.job.scenario import Scenario, default_scenario_text

BITS17, BITS12 = 2 * math.pi / 2**17, 2 * math.pi / 2**12
CASES = (
    ("exact (the ideal cell)", (0.0, 0.0, 0.0), 0.0),
    ("17-bit rotary, 1 µm slide", (1e-6, BITS17, BITS17), 0.0),
    ("12-bit rotary, 20 µm slide", (2e-5, BITS12, BITS12), 0.0),
    ("the same, rates filtered at 100 Hz", (2e-5, BITS12, BITS12), 100.0),
)


def main() -> None:
    base = Scenario.from_toml_text(default_scenario_text("ideal"), "default")
    print(f"{'encoders':36s} {'status':10s} {'path RMS':>9s} {'force RMS':>10s}")
    for name, res, fc in CASES:
        a = base.actuators.replace(encoder_resolution=res, velocity_filter_Hz=fc)
        m = run_job(base.model_copy(update={"actuators": a})).metrics
        print(f"{name:36s} {status(m):10s} {m['path_error_rms_mm']:7.3f} mm {m['force_error_rms_N']:8.3f} N")


def status(m: dict[str, Any]) -> str:
    """Return "completed", or "aborted (" the limit that stopped it ")"."""
    reason = m["abort_reason"]
    return m["status"] if reason is None else f"{m['status']} ({reason['what']})"


if __name__ == "__main__":
    main()
