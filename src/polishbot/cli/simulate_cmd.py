"""``polishbot simulate``: the polishing job in closed loop, written to a run folder.

The folder appears only when complete (built beside it, then renamed): the resolved scenario
(TOML, with version and seed), ``summary.json`` (the metrics, units in the keys), the time
series (``timeseries.csv``, units in the headers) and PNG plots. With ``--json`` stdout holds
only the summary; progress goes to stderr.
"""

from __future__ import annotations

import io
import json
import sys
import time
from pathlib import Path

import click


@click.command()
@click.option(
    "--config",
    "config_file",
    type=click.Path(path_type=Path, dir_okay=False),
    default=None,
    help="Scenario TOML; default: the embedded job (the shell, head–cylinder–head).",
)
@click.option(
    "--out",
    "out_dir",
    type=click.Path(path_type=Path, file_okay=False),
    default=None,
    help="Run folder to create; default: runs/<date-time>.",
)
@click.option("--seed", type=int, default=None, help="Override the scenario's seed.")
@click.option("--planner", type=click.Choice(["scurve", "trapezoid", "stop"]), default=None)
@click.option("--controller", type=click.Choice(["pid", "hsic", "extended-hsic"]), default=None)
@click.option(
    "--actual-surface",
    "actual_file",
    type=click.Path(path_type=Path, dir_okay=False),
    default=None,
    help="The real wall's profile (CSV, x_m,y_m or x_mm,y_mm); the planning uses the drawing.",
)
@click.option("--json", "as_json", is_flag=True, help="Print only the summary JSON on stdout.")
def simulate(
    config_file: Path | None,
    out_dir: Path | None,
    seed: int | None,
    planner: str | None,
    controller: str | None,
    actual_file: Path | None,
    as_json: bool,
) -> None:
    """Run the polishing job in closed loop and write its results (work in progress: no
    sensing, deputy body or HTML report yet)."""
    import numpy as np
    import tomli_w

    from polishbot import __version__
    from polishbot.io import atomic_directory, read_toml
    from polishbot.report.figures import save_png
    from polishbot.report.job_plots import plot_job
    from polishbot.sim.job import run_job
    from polishbot.sim.scenario import Scenario, default_scenario_text

    if config_file is None:
        scenario = Scenario.from_toml_text(default_scenario_text(), "default scenario")
    else:
        scenario = Scenario.from_mapping(read_toml(config_file), prefix=f"{config_file}: ")
    changes: dict[str, object] = {}
    if seed is not None:
        changes["seed"] = seed
    if planner is not None:
        changes["planning"] = scenario.planning.replace(planner=planner)
    if controller is not None:
        changes["control"] = scenario.control.replace(controller=controller)
    if changes:
        scenario = scenario.model_copy(update=changes)
    actual = None
    if actual_file is not None:
        from polishbot.io import load_profile_csv

        actual = load_profile_csv(actual_file)
    out = out_dir or Path("runs") / time.strftime("%Y%m%d-%H%M%S")
    if out.exists():
        raise click.UsageError(f"{out} exists; choose another --out")
    click.echo(f"polishbot {__version__}: simulating the job (seed {scenario.seed}) …", err=True)
    t0 = time.perf_counter()
    result = run_job(scenario, actual_surface=actual)
    click.echo(
        f"simulated {result.metrics['cycle_time_s']:.2f} s in {time.perf_counter() - t0:.1f} s", err=True
    )
    with atomic_directory(out) as tmp:
        resolved = json.loads(scenario.model_dump_json(exclude_none=True))
        head = f"# resolved scenario of a polishbot {__version__} run (seed {scenario.seed}); SI units\n"
        (tmp / "scenario.toml").write_text(head + tomli_w.dumps(resolved), encoding="utf-8")
        (tmp / "summary.json").write_text(json.dumps(result.metrics, indent=2), encoding="utf-8")
        log = result.log
        cols = np.column_stack(
            [
                log.t,
                log.q,
                log.q_ref,
                log.u,
                log.normal_force,
                log.bite * 1e3,
                log.path_error * 1e3,
                log.wall_mode * 1e3,
            ]
        )
        header = ("t_s,d1_m,theta2_rad,theta3_rad,d1_ref_m,theta2_ref_rad,theta3_ref_rad,"
                  "F1_N,u2_Nm,u3_Nm,normal_force_N,bite_mm,path_error_mm,wall_mode_mm")  # fmt: skip
        buf = io.StringIO()
        np.savetxt(buf, cols, delimiter=",", header=header, comments="", fmt="%.9g")
        (tmp / "timeseries.csv").write_text(buf.getvalue(), encoding="utf-8")
        for name, fig in plot_job(result).items():
            save_png(fig, tmp / name)
    if as_json:
        click.echo(json.dumps(result.metrics, indent=2))
        return
    m = result.metrics
    click.echo(f"results in {out}")
    for key in (
        "cycle_time_s",
        "path_error_rms_mm",
        "force_error_rms_N",
        "peak_actuator_ratio",
        "removal_uniformity",
    ):
        click.echo(f"  {key}: {m[key]:.4g}")
    sys.stdout.flush()
