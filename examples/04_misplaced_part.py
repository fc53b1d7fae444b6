"""Example 4: a part mounted 2 mm away from where it was drawn, polished with and without the
sensed distance correction.

The force loop alone can move the tool ±2 mm (its output limit times ``force_gain_m``); the
real wall sits 2 mm beyond the drawing over the cylinder plus the drawing's own deviations, so
without the rangefinders' correction the tool spends part of the pass barely touching. The
example starts from the embedded default scenario, changes only the mounting offset (and, to
run in a few seconds, doubles the feed), and plots the contact force of both runs and the
distance correction the sensing applied.

Run:  python examples/04_misplaced_part.py [--out DIR]
"""

from __future__ import annotations

import argparse
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt

from polishbot import units
from polishbot.report.figures import save_png
from polishbot.sim.job import run_job
from polishbot.sim.job.scenario import Scenario, default_scenario_text


def scenario(correct_distance: bool) -> Scenario:
    """The default job at twice the feed on a part mounted 2 mm further away."""
    d = Scenario.from_toml_text(default_scenario_text()).model_dump(exclude_none=True)
    d["planning"]["feeds_m_s"] = [0.1, 0.15, 0.1]
    d["deviations"]["offset_y"] = 0.002
    d["sensing"]["correct_distance"] = correct_distance
    return Scenario.from_mapping(d)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("examples/output"))
    args = parser.parse_args()
    runs = {flag: run_job(scenario(flag)) for flag in (False, True)}
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(9, 6), sharex=True)
    for flag, res in runs.items():
        m = res.metrics
        label = (
            f"{'with' if flag else 'without'} the distance correction: force RMS error "
            f"{m['force_error_rms_N']:.2f} N, in contact {100 * m['contact_fraction']:.0f} %"
        )
        a1.plot(res.log.t, res.log.normal_force, lw=0.8, label=label)
        print(label)
    a1.axhline(runs[True].scenario.control.desired_force_N, color="k", ls="--", lw=0.8)
    a1.set_ylabel("contact force F_n [N]")
    a1.legend(fontsize=8)
    corr = runs[True].log.correction
    assert corr is not None
    a2.plot(runs[True].log.t, units.m_to_mm(corr), lw=1.0, color="tab:orange")
    a2.set_ylabel("sensed distance correction [mm]")
    a2.set_xlabel("t [s]")
    for ax in (a1, a2):
        ax.grid(alpha=0.3)
    a1.set_title("A part mounted 2 mm off its drawing (offset_y = 2 mm)")
    path = save_png(fig, args.out / "04_misplaced_part.png")
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
