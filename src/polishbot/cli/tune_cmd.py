"""``polishbot tune``: differential evolution of PID, HSIC and ExtendedHSIC, same budget each."""

from __future__ import annotations

import json
import math
from typing import Any

import click

#: The largest reference amplitude [mm] (the paper's is 10 mm).
MAX_AMPLITUDE_MM = 1000.0


@click.command()
@click.option(
    "--reference", type=click.Choice(["step", "square", "sine"]), default="square", show_default=True
)
@click.option(
    "--amplitude",
    type=float,
    default=10.0,
    show_default=True,
    help="Reference amplitude A [mm], in (0, 1000].",
)
@click.option(
    "--budget",
    type=click.IntRange(100, 100_000),
    default=3000,
    show_default=True,
    help="Loop evaluations per controller.",
)
@click.option(
    "--seed", type=click.IntRange(0, 2**32 - 1), default=0, show_default=True, help="The search's seed."
)
@click.option("--json", "as_json", is_flag=True, help="Print only the JSON document on stdout.")
def tune(reference: str, amplitude: float, budget: int, seed: int, as_json: bool) -> None:
    """Tune each controller on the paper's plant (Sec. 5) to the least mean |r − y|."""
    from dataclasses import asdict

    from polishbot.control.example import paper_plant, reference_signal
    from polishbot.control.tune import tune_controllers
    from polishbot.errors import ParameterError

    if not (math.isfinite(amplitude) and 0 < amplitude <= MAX_AMPLITUDE_MM):
        raise ParameterError("--amplitude", amplitude, f"must be in (0, {MAX_AMPLITUDE_MM:g}] mm")
    results = tune_controllers(
        paper_plant(), reference_signal(reference, amplitude), budget=budget, seed=seed
    )
    if as_json:
        doc = {"reference": reference, "amplitude": amplitude, "budget": budget, "seed": seed,
               "results": [asdict(r) for r in results]}  # fmt: skip
        # A loop that diverged has no finite error: null in the JSON, never NaN or Infinity.
        click.echo(json.dumps(_finite(doc), indent=2, allow_nan=False))
        return
    click.echo(f"{reference} reference, A = {amplitude} mm, budget {budget} evaluations each, seed {seed}")
    click.echo(f"{'controller':<15}{'paper params':>14}{'tuned':>10}{'evals':>8}  parameters")
    for r in results:
        params = ", ".join(f"{k}={v:.4g}" for k, v in r.params.items())
        click.echo(f"{r.controller:<15}{r.paper_mae:>14.4f}{r.mae:>10.4f}{r.evaluations:>8}  {params}")
    click.echo("mean |r − y| in mm; 'paper params' is each controller with the paper's settings")


def _finite(value: Any) -> Any:
    """Return ``value`` (nested dicts and lists) with every non-finite float replaced by None."""
    if isinstance(value, dict):
        return {k: _finite(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_finite(v) for v in value]
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value
