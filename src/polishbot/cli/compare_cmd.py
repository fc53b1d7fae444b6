"""``polishbot compare``: the planner × controller matrix on a scenario, as a table."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import click

from polishbot.cli.simulate_cmd import (
    check_drawing_in_reach,
    check_shell,
    compile_ahead,
    load_scenario,
    prepare_kernels,
    progress_bar,
    scenario_source,
)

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
    from polishbot.sim.job.compare import KEY_METRICS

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
@click.option(
    "--controllers", default=None, help="Comma-separated registered controllers; default: every one."
)
@click.option("--jobs", type=click.IntRange(min=0), default=0, help="Processes (0: one per CPU).")
@click.option(
    "--seeds",
    type=click.IntRange(1, 100_000),
    default=1,
    show_default=True,
    help="Seeds per cell: with N > 1 each cell runs seeds 0..N-1 (on Dask, as `polishbot sweep`) and the "
    "table shows mean ± the 95 % CI's half-width.",
)
@click.option(
    "--seed-keys",
    default="seed,deviations.seed",
    show_default=True,
    help="With --seeds: the keys each seed sets (seed: the sensors' noise; deviations.seed: the part).",
)
@click.option("--json", "as_json", is_flag=True, help="Print the rows as JSON instead of the table.")
def compare(
    config_file: Path | None,
    embedded: str | None,
    cell: str | None,
    planners: str,
    controllers: str | None,
    jobs: int,
    seeds: int,
    seed_keys: str,
    as_json: bool,
) -> None:
    """Run the single job for every planner × controller and print the key metrics.

    Each controller runs with its own gains from the scenario ([control.pid], [control.hsic],
    [control.extended_hsic], a plugin's own section); residual vibration is the largest after
    any junction. With
    --seeds N, every cell runs N seeds and the table gives each metric's mean ± the half-width
    of its 95 % confidence interval.
    """
    from polishbot import plugins
    from polishbot.sim.job.compare import PLANNERS, run_matrix

    registered = tuple(plugins.controllers())
    p_list = [p.strip() for p in planners.split(",") if p.strip()]
    c_list = (
        list(registered) if controllers is None else [c.strip() for c in controllers.split(",") if c.strip()]
    )
    for name, items, allowed in (("--planners", p_list, PLANNERS), ("--controllers", c_list, registered)):
        bad = [x for x in items if x not in allowed]
        if bad or not items:
            raise click.UsageError(f"{name}: {', '.join(bad) or 'empty'}; choose from {', '.join(allowed)}")
        twice = sorted({x for x in items if items.count(x) > 1})
        if twice:
            raise click.UsageError(f"{name}: {', '.join(twice)} given twice; name each once")
    scenario = load_scenario(config_file, embedded, cell)
    check_drawing_in_reach(scenario, config_file)
    check_shell(scenario, config_file)
    if scenario.coverage.is_full:
        scenario = scenario.model_copy(update={"coverage": scenario.coverage.single_pass()})
        click.echo("compare runs the single pass of the scenario (coverage.passes = 1)", err=True)
    if seeds > 1:
        _compare_seeds(scenario, p_list, c_list, seeds, seed_keys, jobs, as_json)
        return
    scenario = prepare_kernels(scenario)  # (once here, not in every worker)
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


def _compare_seeds(
    scenario: Any, planners: list[str], controllers: list[str], seeds: int, seed_keys: str,
    jobs: int, as_json: bool,
) -> None:  # fmt: skip
    """Run the matrix over seeds on the sweep engine; print mean ± CI per cell."""
    from polishbot.sim.job.compare import KEY_METRICS
    from polishbot.sweep.engine import require_engine, run_in_memory
    from polishbot.sweep.spec import sweep_from_mapping
    from polishbot.sweep.stats import cell_stats, summarize

    keys = [k.strip() for k in seed_keys.split(",") if k.strip()]
    doc = {
        "scenario": "default",
        "seeds": seeds,
        "seed_keys": keys,
        "axes": {"planning.planner": planners, "control.controller": controllers},
    }
    from polishbot.errors import ParameterError

    try:
        spec = sweep_from_mapping(doc, "compare: ", given=scenario)
    except ParameterError as exc:
        if exc.field.startswith("compare: seed_keys"):
            raise ParameterError("--seed-keys", exc.value, exc.rule) from None
        raise
    require_engine()
    not_compiled = compile_ahead()  # (once here, not in every worker; where it fails, each run falls back)
    if not_compiled is not None:
        click.echo(
            f"polishbot: {not_compiled}; the runs fall back to interpreted (slower, the same results)",
            err=True,
        )
    with progress_bar("jobs", len(spec.runs)) as progress:
        rows = run_in_memory(spec, workers=jobs, progress=progress)
    failed = [r for r in rows if r.get("error")]
    if failed:
        click.echo(f"compare: {len(failed)} runs failed, e.g. {failed[0]['error']}", err=True)
    # Each key metric as one number per run (a list's largest entry), then the statistics per cell.
    scalars = [
        {**{a: r[a] for a in spec.axis_names}, **{k: _scalar(r, k) for k in KEY_METRICS}} for r in rows
    ]
    table: list[dict[str, Any]] = []
    none = summarize([])  # a metric no run of the cell has (every run failed)
    for (p, c), per in cell_stats(scalars, spec.axis_names):
        st = {k: per.get(k, none) for k in KEY_METRICS}
        stats = {k: {"n": st[k].n, "mean": st[k].mean, "ci95_low": st[k].ci_low, "ci95_high": st[k].ci_high}
                 for k in KEY_METRICS}  # fmt: skip
        table.append({"planner": p, "controller": c, "seeds": seeds, "metrics": stats})
    if as_json:
        click.echo(json.dumps(table, indent=2))
        return
    head = "| planner | controller | n | " + " | ".join(HEADERS[k] for k in KEY_METRICS) + " |"
    lines = [head, "|" + "---|" * (len(KEY_METRICS) + 3)]
    for row in table:
        m = row["metrics"]
        vals = [f"{m[k]['mean']:.4g} ± {m[k]['ci95_high'] - m[k]['mean']:.2g}" for k in KEY_METRICS]
        n = min(m[k]["n"] for k in KEY_METRICS)
        lines.append(f"| {row['planner']} | {row['controller']} | {n} | " + " | ".join(vals) + " |")
    click.echo("\n".join(lines))


def _scalar(row: dict[str, Any], key: str) -> float | None:
    """Return a run's value of ``key``: the number, or the largest of a list's entries."""
    if isinstance(row.get(key), int | float):
        return float(row[key])
    parts = [v for k, v in row.items() if k.startswith(f"{key}.") and isinstance(v, int | float)]
    return max(parts) if parts else None
