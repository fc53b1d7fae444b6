"""``polishbot compare``: the planner × controller matrix on a scenario, as a table."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import click

from polishbot.cli.simulate_cmd import load_scenario, progress_bar, scenario_source

HEADERS = {
    "cycle_time_s": "cycle [s]",
    "path_error_rms_mm": "path RMS [mm]",
    "path_error_max_mm": "path max [mm]",
    "force_error_rms_N": "F RMS [N]",
    "force_error_max_N": "F max [N]",
    "jerk_peak_m_s3": "jerk peak [m/s³]",
    "residual_vibration_mm": "vibration [mm]",
    "peak_actuator_ratio": "peak/limit",
    "removal_uniformity": "removal min/max",
}


def _cell(v: Any) -> str:
    if isinstance(v, list):
        return f"{max(v):.4g}" if v else "—"
    return "—" if v is None else f"{v:.4g}"


def table_markdown(rows: list[Any]) -> str:
    """Return the matrix as a Markdown table (residual vibration: the largest over junctions)."""
    from polishbot.sim.compare import KEY_METRICS

    head = "| planner | controller | " + " | ".join(HEADERS[k] for k in KEY_METRICS) + " |"
    sep = "|" + "---|" * (len(KEY_METRICS) + 2)
    body = [
        f"| {r.planner} | {r.controller} | " + " | ".join(_cell(r.metrics[k]) for k in KEY_METRICS) + " |"
        for r in rows
    ]
    return "\n".join([head, sep, *body])


@click.command()
@scenario_source
@click.option("--planners", default="scurve,trapezoid,stop", show_default=True, help="Comma-separated.")
@click.option("--controllers", default="pid,hsic,extended-hsic", show_default=True, help="Comma-separated.")
@click.option("--jobs", type=click.IntRange(min=0), default=0, help="Processes (0: one per CPU).")
@click.option("--json", "as_json", is_flag=True, help="Print the rows as JSON instead of the table.")
def compare(
    config_file: Path | None,
    embedded: str | None,
    planners: str,
    controllers: str,
    jobs: int,
    as_json: bool,
) -> None:
    """Run the single job for every planner × controller and print the key metrics.

    Each controller runs with its own gains from the scenario ([control.pid], [control.hsic],
    [control.extended_hsic]); residual vibration is the largest after any junction.
    """
    from polishbot.sim.compare import CONTROLLERS, PLANNERS, run_matrix

    p_list = [p.strip() for p in planners.split(",") if p.strip()]
    c_list = [c.strip() for c in controllers.split(",") if c.strip()]
    for name, items, allowed in (("--planners", p_list, PLANNERS), ("--controllers", c_list, CONTROLLERS)):
        bad = [x for x in items if x not in allowed]
        if bad or not items:
            raise click.UsageError(f"{name}: {', '.join(bad) or 'empty'}; choose from {', '.join(allowed)}")
    scenario = load_scenario(config_file, embedded)
    if scenario.coverage.passes != 1:
        scenario = scenario.model_copy(update={"coverage": scenario.coverage.replace(passes=1)})
        click.echo("compare runs the single pass of the scenario (coverage.passes = 1)", err=True)
    with progress_bar("jobs", len(p_list) * len(c_list)) as progress:
        rows = run_matrix(scenario, p_list, c_list, jobs=jobs, progress=progress)
    if as_json:
        click.echo(
            json.dumps(
                [{"planner": r.planner, "controller": r.controller, **r.metrics} for r in rows], indent=2
            )
        )
        return
    click.echo(table_markdown(rows))
