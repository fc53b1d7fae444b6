#!/usr/bin/env python3
"""Measure the full-coverage strategies on the embedded full-coverage shell and write their
numbers and removal maps: meridian passes at one force, meridian passes with the force
scheduled along the meridian, the spiral to a uniform target, and the spiral to a form error
varying ±25 % with s and φ (examples/targets/form_error.csv, written here too), and the spiral
at the meridian passes' mean depth (at the force that keeps its 10 mm pitch).

Writes docs/data/coverage/<case>.json (the summary, the wall time and the command's
equivalent), docs/figures/coverage_<case>.png (the removal map), and the table:
docs/data/coverage/strategies.md (which docs/results.md quotes) and docs/coverage.md's, between
its markers.

Usage:  python tools/coverage_strategies.py [--jobs 2] [--only CASE ...]   (about 13 minutes)
        (--only with no case rewrites the tables from the cases' files)
"""

from __future__ import annotations

import argparse
import json
import math
import time
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import numpy as np

from polishbot import __version__
from polishbot.io import load_scenario_target, write_target_map
from polishbot.planning import shell_inner_wall_path
from polishbot.report.job_plots import plot_coverage
from polishbot.sim.coverage import TargetMap, run_coverage
from polishbot.sim.job.scenario import Scenario, embedded_scenario_text

ROOT = Path(__file__).resolve().parent.parent
DATA = ROOT / "docs" / "data" / "coverage"
FIGURES = ROOT / "docs" / "figures"
TARGET = ROOT / "examples" / "targets" / "form_error.csv"
FULL = Scenario.from_toml_text(embedded_scenario_text("full-coverage"))
#: The markers of the table in docs/coverage.md.
BEGIN, END = "<!-- strategies: written by tools/coverage_strategies.py -->", "<!-- end of strategies -->"


def form_error_target(scenario: Scenario) -> TargetMap:
    """Return the example form error: 0.2 µm on average, ±12.5 % twice along the meridian and
    ±12.5 % once around it (±25 % in all), on a 10 mm × 10° grid."""
    sh = scenario.shell
    length = shell_inner_wall_path(sh.radius_m, sh.cylinder_length_m, None, sh.x0_m).length
    s = np.arange(0.0, length, 0.01)
    phi = np.radians(np.arange(0.0, 360.0, 10.0))
    wave_s = np.cos(4.0 * math.pi * s / length)[:, None]
    wave_phi = np.sin(phi)[None, :]
    return TargetMap(s, phi, 0.2e-6 * (1.0 + 0.125 * wave_s + 0.125 * wave_phi), str(TARGET))


def cases() -> dict[str, tuple[str, Scenario, str]]:
    """Return the cases: (label, scenario, the equivalent command)."""
    cov = FULL.coverage
    # Meridian passes have no hold on the depth (a pass removes k_p·∫p dx): no target, only the
    # removal measured.
    meridians = cov.replace(strategy="meridians", target=None, target_depth_um=None)
    # The spiral at the depth the meridian passes removed on average (measured, when it is), at
    # the force that keeps the default's pitch: p = k_p·F/D = 10 mm.
    done = DATA / "meridians.json"
    same = json.loads(done.read_text())["summary"]["removal_depth_mean_um"] if done.exists() else 0.08
    force = same * 1e-6 * 0.01 / FULL.tool.preston_m2_N
    return {
        "meridians": (
            "meridians, one force",
            FULL.model_copy(update={"coverage": meridians}),
            'polishbot simulate --scenario full-coverage with [coverage] strategy = "meridians"',
        ),
        "meridians_scheduled": (
            "meridians, force ∝ ρ",
            FULL.model_copy(update={"coverage": meridians.replace(meridian_force="scheduled")}),
            'the same with meridian_force = "scheduled"',
        ),
        "spiral": ("spiral, uniform 0.2 µm", FULL, "polishbot simulate --scenario full-coverage"),
        "spiral_map": (
            "spiral, form error ±25 %",
            FULL.model_copy(update={"coverage": cov.replace(target=str(TARGET), target_depth_um=None)}),
            "the same with [coverage] target = examples/targets/form_error.csv",
        ),
        "spiral_same_depth": (
            f"spiral, the meridians' mean depth ({same:.3f} µm) at {force:.1f} N",
            FULL.model_copy(
                update={
                    "coverage": cov.replace(target_depth_um=same),
                    "control": FULL.control.replace(desired_force_N=force),
                }
            ),
            f"the same with target_depth_um = {same:.4g} and desired_force_N = {force:.4g}",
        ),
    }


def run_case(name: str, label: str, scenario: Scenario, command: str, jobs: int) -> dict[str, Any]:
    target = load_scenario_target(scenario, TARGET) if scenario.coverage.target_is_file else None
    t0 = time.perf_counter()
    result = run_coverage(scenario, jobs=jobs, target=target)
    wall = time.perf_counter() - t0
    m = result.metrics
    processes = 1 if scenario.coverage.strategy == "spiral" else jobs  # the spiral is one loop
    out = {"case": name, "label": label, "command": command, "wall_s": wall, "jobs": processes, "summary": m}
    DATA.mkdir(parents=True, exist_ok=True)
    (DATA / f"{name}.json").write_text(json.dumps(out, indent=2) + "\n", encoding="utf-8")
    fig = plot_coverage(result)["removal_map.png"]
    fig.savefig(FIGURES / f"coverage_{name}.png", dpi=90)
    print(f"{name}: {wall:.0f} s wall", flush=True)
    return out


def _fmt(value: Any, spec: str) -> str:
    return "–" if value is None else format(value, spec)


def table(rows: list[dict[str, Any]]) -> str:
    head = (
        "| strategy | uniformity (min/max) | mean depth [µm] | target error RMS / max [%] | cycle time [s] "
        "| deputy torque peak [N·m] | force error RMS [N] | contact lost | wall time [s] |\n"
        "|---|---|---|---|---|---|---|---|---|\n"
    )
    lines = []
    for r in rows:
        m = r["summary"]
        lines.append(
            f"| {r['label']} | {m['removal_uniformity']:.3f} | {m['removal_depth_mean_um']:.3f} "
            f"| {_fmt(m['removal_error_rms_pct'], '.1f')} / {_fmt(m['removal_error_max_pct'], '.1f')} "
            f"| {m['cycle_time_s']:.0f} | {m['deputy_torque_peak_N_m']:.1f} | {m['force_error_rms_N']:.4f} "
            f"| {m['faults']['contact_lost']} | {r['wall_s']:.0f} ({r['jobs']} proc.) |"
        )
    return head + "\n".join(lines) + "\n"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--only", nargs="*", default=None)
    args = parser.parse_args()
    TARGET.parent.mkdir(parents=True, exist_ok=True)
    write_target_map(form_error_target(FULL), TARGET)
    for name, (label, scenario, command) in cases().items():
        if args.only is None or name in args.only:
            run_case(name, label, scenario, command, args.jobs)
    rows = [json.loads((DATA / f"{n}.json").read_text()) for n in cases() if (DATA / f"{n}.json").exists()]
    text = f"<!-- written by tools/coverage_strategies.py, polishbot {__version__} -->\n" + table(rows)
    (DATA / "strategies.md").write_text(text, encoding="utf-8")
    # The same table in docs/coverage.md, between its markers.
    doc = ROOT / "docs" / "coverage.md"
    body = doc.read_text(encoding="utf-8")
    start, end = body.find(BEGIN), body.find(END)
    if start >= 0 and end > start:
        doc.write_text(body[: start + len(BEGIN)] + "\n" + table(rows) + body[end:], encoding="utf-8")
    print(text)


if __name__ == "__main__":
    main()
