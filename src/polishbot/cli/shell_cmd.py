"""``polishbot shell``: the scenario's workpiece as a thin shell: its modes and where it is soft."""

from __future__ import annotations

import json
from pathlib import Path

import click

from polishbot import units
from polishbot.cli.simulate_cmd import check_shell, load_scenario, scenario_source


@click.command()
@click.argument("scenario_file", required=False, type=click.Path(path_type=Path, dir_okay=False))
@scenario_source
@click.option(
    "--out",
    type=click.Path(path_type=Path, dir_okay=False),
    default=Path("shell.png"),
    show_default=True,
    help="The figure to write (PNG): the compliance and the mode shapes along the meridian.",
)
@click.option("--json", "as_json", is_flag=True, help="Print the modes and the compliance as JSON.")
def shell(
    scenario_file: Path | None, config_file: Path | None, embedded: str | None, cell: str | None, out: Path,
    as_json: bool,
) -> None:  # fmt: skip
    """Print the shell's lowest modes and its compliance under the tool along the meridian, and
    write a figure of them: SCENARIO_FILE (or --config) with [shell] thickness_m (docs/shell.md)."""
    from polishbot.errors import ParameterError
    from polishbot.io import check_output_location

    if scenario_file is not None and config_file is not None:
        raise click.UsageError("give the scenario as SCENARIO_FILE or --config, not both")
    config = scenario_file or config_file
    scenario = load_scenario(config, embedded, cell)
    source = f"{config}: " if config is not None else ""
    if scenario.shell.thicknesses is None:
        raise ParameterError(
            f"{source}shell.thickness_m", None,
            "is not given: this scenario's wall is the one [wall_mode]; give the shell's thickness",
        )  # fmt: skip
    check_shell(scenario, config)
    check_output_location(out, "--out")
    from polishbot.report.figures import save_png
    from polishbot.report.shell_plots import plot_shell
    from polishbot.shell import solve_shell
    from polishbot.sim.job.wall import meridian_surface, shell_spec

    spec = shell_spec(scenario)
    assert spec is not None
    solution = solve_shell(spec)
    meridian = meridian_surface(spec)
    c = solution.compliance
    dom = solution.dominant()
    softest = int(c.argmax())
    soft = {
        "s_mm": float(units.m_to_mm(solution.s[softest])),
        "compliance_m_N": float(c.max()),
        "dominant_hz": float(solution.frequencies[dom[softest]]),
    }
    info = {
        "modes": [
            {"hz": float(f), "waves": int(n)}
            for f, n in zip(solution.frequencies, solution.harmonic, strict=True)
        ],
        "compliance_m_N": {"min": float(c.min()), "max": float(c.max())},
        "softest": soft,
        "harmonics_summed": solution.harmonics,
        "solve_s": solution.seconds,
        "from_cache": solution.from_cache,
        "figure": str(out),
    }
    save_png(plot_shell(solution, meridian), out)
    if as_json:
        click.echo(json.dumps(info, indent=2))
        return
    click.echo(
        f"the shell's lowest modes ({solution.frequencies.size} up to {scenario.shell.modes_max_hz:g} Hz):"
    )
    for f, n in list(zip(solution.frequencies, solution.harmonic, strict=True))[:12]:
        click.echo(f"  {f:8.1f} Hz   {n:2d} waves around")
    click.echo(
        f"compliance under the tool: {c.min():.3g} to {c.max():.3g} m/N; softest at s = {soft['s_mm']:.0f} mm"
        f" (its dominant mode {soft['dominant_hz']:.0f} Hz)"
    )
    click.echo(f"figure: {out}")
