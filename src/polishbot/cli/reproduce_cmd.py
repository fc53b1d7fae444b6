"""``polishbot reproduce``: the paper's tables and examples beside polishbot's numbers."""

from __future__ import annotations

import json
from pathlib import Path

import click


@click.group()
def reproduce() -> None:
    """Reproduce a result of the paper and compare it with what polishbot computes."""


@reproduce.command("table2")
@click.option("--json", "as_json", is_flag=True, help="Print only the JSON document on stdout.")
def table2(as_json: bool) -> None:
    """Table 2: the S-curve programs of the three sections (T in ms, l in µm)."""
    from polishbot.planning.table2 import reproduce_table2

    rows = reproduce_table2()
    if as_json:
        click.echo(json.dumps({"sections": [r.as_dict() for r in rows]}, indent=2))
        return
    for r in rows:
        p = r.params
        click.echo(
            f"Section {r.section}: L = {p['distance_mm']:.3f} mm, {p['v0_mm_s']:g} → "
            f"{p['vf_mm_s']:g} mm/s (feed {p['vmax_mm_s']:g} mm/s), amax = {p['amax_m_s2']:g} m/s², "
            f"jmax = {p['jmax_m_s3']:g} m/s³ (fitted), duration {p['duration_ms']:.1f} ms"
        )
        click.echo(f"  {'phase':<6}{'T paper':>10}{'T computed':>13}{'l paper':>11}{'l computed':>13}")
        click.echo(f"  {'':<6}{'[ms]':>10}{'[ms]':>13}{'[µm]':>11}{'[µm]':>13}")
        for i in range(7):
            click.echo(
                f"  {i + 1:<6}{r.paper_T_ms[i]:>10g}{r.computed_T_ms[i]:>13.1f}"
                f"{r.paper_l_um[i]:>11g}{r.computed_l_um[i]:>13.1f}"
            )
        if r.mismatches:
            click.echo("  inconsistent beyond rounding (0.5 ms, 0.5 µm):")
            for m in r.mismatches:
                click.echo(f"    {m}")
        else:
            click.echo("  every entry reproduces to the table's rounding")
        for n in r.notes:
            click.echo(f"  note: {n}")


@reproduce.command("hsic")
@click.option("--json", "as_json", is_flag=True, help="Print only the JSON document on stdout.")
@click.option(
    "--plots",
    "plots_dir",
    type=click.Path(path_type=Path, file_okay=False),
    default=None,
    help="Also write the tracking curves (Figs. 9-10) and the e–Δe plane (Fig. 8) as PNG here.",
)
def hsic(as_json: bool, plots_dir: Path | None) -> None:
    """Sec. 5: PID against HSIC on the third-order plant; mean |r − y| in mm."""
    from polishbot.control.example import PAPER, reproduce_hsic

    if plots_dir is not None:
        from polishbot.io import check_output_location

        check_output_location(plots_dir, "--plots", folder=True)
    doc = reproduce_hsic()
    if plots_dir is not None:
        _hsic_plots(plots_dir, doc)
    if as_json:
        click.echo(json.dumps(doc, indent=2))
        return
    click.echo(
        "G(s) = 523500/(s³ + 87.35 s² + 10470 s), dt = 1 ms, 1000 samples; "
        f"Kp = {PAPER.kp}, Ki = {PAPER.ki}, Kd = {PAPER.kd}, U_max = {PAPER.u_max}"
    )
    click.echo(f"paper: PID {PAPER.pid_mae} mm, HSIC {PAPER.hsic_mae} mm (reference not named)")
    click.echo(f"{'reference':<10}{'A [mm]':>10}{'PID [mm]':>12}{'HSIC [mm]':>12}{'HSIC/PID':>10}")
    for c in doc["cases"]:
        ratio = float(c["hsic_mae"]) / float(c["pid_mae"])
        click.echo(
            f"{c['reference']:<10}{c['amplitude']:>10.3f}{c['pid_mae']:>12.4f}{c['hsic_mae']:>12.4f}{ratio:>10.3f}"
        )
    click.echo("amplitude A* at which PID's mean error is the paper's 3.26 mm:")
    for c in doc["calibrated"]:
        ratio = float(c["pid_mae"]) / float(c["hsic_mae"])
        click.echo(
            f"{c['reference']:<10}{c['amplitude']:>10.3f}{c['pid_mae']:>12.4f}{c['hsic_mae']:>12.4f}"
            f"   PID/HSIC = {ratio:.3f} (paper: {PAPER.pid_mae / PAPER.hsic_mae:.3f})"
        )


def _hsic_plots(out: Path, doc: dict[str, list[dict[str, float | str]]]) -> None:
    from polishbot.control.example import PAPER, paper_controllers, paper_plant, reference_signal, run_loop
    from polishbot.report.control_plots import plot_phase_plane, plot_tracking
    from polishbot.report.figures import save_png

    for cal in doc["calibrated"]:
        ref, amp = str(cal["reference"]), float(cal["amplitude"])
        r = reference_signal(ref, amp)
        results = {name: run_loop(c, paper_plant(), r) for name, c in paper_controllers().items()}
        figs = {
            f"hsic_tracking_{ref}.png": plot_tracking(
                results, f"{ref} reference, A = {amp:.2f} mm (Figs. 9-10)"
            ),
            f"hsic_phase_plane_{ref}.png": plot_phase_plane(
                results["hsic"],
                PAPER.e_thresholds,
                PAPER.de_thresholds,
                f"HSIC e–Δe plane, {ref}, A = {amp:.2f} mm",
            ),
        }
        for name, fig in figs.items():
            save_png(fig, out / name)
