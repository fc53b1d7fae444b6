"""``polishbot tune-force``: the force loop's gains per controller, tuned with Optuna on Dask."""

from __future__ import annotations

import json
import os
import time
from pathlib import Path
from typing import Any

import click

from polishbot.cli.simulate_cmd import (
    check_drawing_in_reach,
    check_shell,
    load_scenario,
    prepare_kernels,
    scenario_source,
)


@click.command("tune-force")
@scenario_source
@click.option(
    "--controllers",
    default=None,
    help="Comma-separated registered controllers; default: every one that names a search space.",
)
@click.option(
    "--trials", type=click.IntRange(1, 10_000), default=30, show_default=True, help="Trials per controller."
)
@click.option(
    "--seeds", type=click.IntRange(1, 1000), default=2, show_default=True, help="Seeds per trial (K)."
)
@click.option(
    "--seed", type=click.IntRange(0, 2**32 - 1), default=0, show_default=True, help="The sampler's seed."
)
@click.option(
    "--scheduler",
    default=None,
    help="A Dask scheduler's address; default: $DASK_SCHEDULER_ADDRESS, else local.",
)
@click.option(
    "--workers", type=click.IntRange(min=0), default=0, help="LocalCluster processes (0: one per CPU)."
)
@click.option("--out", "out_file", type=click.Path(path_type=Path, dir_okay=False), default=None,
              help="Write the study as Markdown (e.g. docs/force_loop_tuning.md).")  # fmt: skip
@click.option("--json", "as_json", is_flag=True, help="Print the studies as JSON on stdout.")
def tune_force(
    config_file: Path | None, embedded: str | None, cell: str | None, controllers: str | None, trials: int,
    seeds: int, seed: int,
    scheduler: str | None, workers: int, out_file: Path | None, as_json: bool,
) -> None:  # fmt: skip
    """Tune each controller's force-loop gains on the scenario's job with Optuna (TPE, seeded):
    each controller's registered bounds, the force error RMS averaged over --seeds seeds (the
    sensors' noise and the part) with penalties for stopped jobs, excursions and contact loss.
    Prints the best gains and says when one lies on a bound."""
    from polishbot.errors import ParameterError
    from polishbot.sweep.engine import require_engine
    from polishbot.sweep.tune import tunable, tune_force_loop

    allowed = tunable()
    names = allowed if controllers is None else [c.strip() for c in controllers.split(",") if c.strip()]
    bad = [c for c in names if c not in allowed]
    if bad or not names:
        raise ParameterError(
            "--controllers",
            controllers,
            f"choose from the controllers with a search space: {', '.join(allowed)}",
        )
    if out_file is not None:
        from polishbot.io import check_output_location

        check_output_location(out_file, "--out")
    scenario = load_scenario(config_file, embedded, cell)
    check_drawing_in_reach(scenario, config_file)
    check_shell(scenario, config_file)
    if scenario.coverage.is_full:
        scenario = scenario.model_copy(update={"coverage": scenario.coverage.single_pass()})
    require_engine(tuning=True)
    scenario = prepare_kernels(scenario)  # (once here, not in every worker)
    base: dict[str, Any] = json.loads(scenario.model_dump_json(exclude_none=True))
    address = scheduler or os.environ.get("DASK_SCHEDULER_ADDRESS") or None
    t0 = time.perf_counter()

    def progress(controller: str, done: int, total: int) -> None:
        click.echo(f"  {controller}: {done}/{total} trials ({time.perf_counter() - t0:.0f} s)", err=True)

    results = tune_force_loop(base, names, trials, seeds, seed, address, workers, progress)
    source = str(config_file) if config_file else (embedded or "default")
    doc = {
        "scenario": source, "cell": scenario.cell.preset, "trials": trials, "seeds": seeds,
        "sampler_seed": seed,
        "results": [
            {"controller": r.controller, "best": r.best, "value": r.value, "on_bound": r.on_bound,
             "trials": [{"params": p, "value": v} for p, v in r.trials]}
            for r in results
        ],
    }  # fmt: skip
    text = study_markdown(doc, time.perf_counter() - t0)
    if out_file is not None:
        from polishbot.io import write_text_atomic

        write_text_atomic(out_file, text)
    if as_json:
        click.echo(json.dumps(doc, indent=2))
    else:
        click.echo(text)


def study_markdown(doc: dict[str, Any], wall: float) -> str:
    """Return the studies as Markdown: per controller the best gains, the bounds touched and the
    ten best trials."""
    from polishbot import __version__
    from polishbot.sweep.tune import (
        PENALTY_ABORT_N,
        PENALTY_CONTACT_N,
        PENALTY_EXCURSION_N,
        is_factor,
        search_space,
    )

    lines = [
        "# The force loop's gains, tuned",
        "",
        f"`polishbot tune-force --trials {doc['trials']} --seeds {doc['seeds']} "
        f"--seed {doc['sampler_seed']}` on the {doc['scenario']} scenario, on the"
        f" {doc.get('cell', 'ideal')} cell (polishbot {__version__}; "
        f"{wall:.0f} s of wall time). Optuna's TPE (seeded) proposes gains within each "
        "controller's bounds; a trial's value "
        "is the force error RMS over the polishing, "
        f"averaged over {doc['seeds']} seeds (each the sensors' noise and the part), plus "
        f"{PENALTY_ABORT_N:g} N per stopped or failed run, {PENALTY_EXCURSION_N:g} N per force "
        f"excursion and {PENALTY_CONTACT_N:g} N "
        "times the fraction of the feed without contact.",
        "",
    ]
    for r in doc["results"]:
        space = search_space(r["controller"])
        bounds = ", ".join(
            f"{n}{' (a factor on its values)' if is_factor(r['controller'], n) else ''}"
            f" ∈ [{lo:g}, {hi:g}]{'' if log else ' (linear)'}"
            for n, lo, hi, log in space
        )
        best = ", ".join(f"{k} = {v:.4g}" for k, v in r["best"].items())
        edge = (
            f"**On a bound: {', '.join(r['on_bound'])}**; the optimum may lie beyond it."
            if r["on_bound"]
            else "No best gain lies on a bound."
        )
        lines += [
            f"## {r['controller']}",
            "",
            f"Bounds: {bounds}.",
            "",
            f"Best: {best}: {r['value']:.4f} N. {edge}",
            "",
        ]
        names = [n for n, _, _, _ in space]
        lines += ["| " + " | ".join(names) + " | value [N] |", "|" + "---|" * (len(names) + 1)]
        for t in sorted(r["trials"], key=lambda t: t["value"])[:10]:
            lines.append("| " + " | ".join(f"{t['params'][n]:.4g}" for n in names) + f" | {t['value']:.4f} |")
        lines.append("")
    return "\n".join(lines)
