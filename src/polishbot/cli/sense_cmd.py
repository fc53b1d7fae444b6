"""``polishbot sense``: scan a wall with the ultrasonic array and report the estimation errors."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import click

from polishbot.errors import ParameterError


def _check(
    option: str, low: float | None, high: float | None, open_low: bool = False, open_high: bool = False
) -> Any:
    def callback(ctx: click.Context, param: click.Parameter, value: float) -> float:
        if value is None:
            return value
        bad = not math.isfinite(value)
        if low is not None:
            bad |= value <= low if open_low else value < low
        if high is not None:
            bad |= value >= high if open_high else value > high
        if bad:
            lo = "(" if open_low else "["
            hi = ")" if open_high else "]"
            raise ParameterError(
                option,
                value,
                f"must be in {lo}{'-inf' if low is None else low}, {'inf' if high is None else high}{hi}",
            )
        return value

    return callback


#: The bounds of the options: the sensors' range (800 mm) bounds the standoff.
MAX_STANDOFF_MM = 800.0
MAX_SPEED_MM_S = 1000.0
MAX_WAVINESS_MM = 50.0
MAX_WAVELENGTH_MM = 20000.0
MAX_LAG_MM = 20000.0
#: The longest scan [s].
MAX_SCAN_S = 1.0e4


@click.command()
@click.option(
    "--surface",
    "surface_file",
    type=click.Path(path_type=Path),
    default=None,
    help="Wall profile CSV (x_m,y_m or x_mm,y_mm); default: the shell's inner wall.",
)
@click.option(
    "--waviness-mm",
    type=float,
    default=0.0,
    show_default=True,
    callback=_check("--waviness-mm", 0, MAX_WAVINESS_MM),
    help="Add waviness of this amplitude [mm] (wavelength --wavelength-mm), unknown to the estimator.",
)
@click.option(
    "--wavelength-mm",
    type=float,
    default=200.0,
    show_default=True,
    callback=_check("--wavelength-mm", 0, MAX_WAVELENGTH_MM, open_low=True),
)
@click.option(
    "--noise-mm",
    type=float,
    default=1.0,
    show_default=True,
    callback=_check("--noise-mm", 0, 100.0),
    help="Range noise σ [mm].",
)
@click.option(
    "--dropout",
    type=float,
    default=0.1,
    show_default=True,
    callback=_check("--dropout", 0, 1, open_high=True),
    help="Probability of a lost echo.",
)
@click.option(
    "--spike",
    type=float,
    default=0.02,
    show_default=True,
    callback=_check("--spike", 0, 1),
    help="Probability of a multipath spike.",
)
@click.option(
    "--beam-deg",
    type=float,
    default=8.0,
    show_default=True,
    callback=_check("--beam-deg", 0, 90, True, True),
    help="Beam half-angle [deg].",
)
@click.option(
    "--speed-mm-s",
    type=float,
    default=20.0,
    show_default=True,
    callback=_check("--speed-mm-s", 0, MAX_SPEED_MM_S, open_low=True),
    help="Scan speed along the wall [mm/s].",
)
@click.option(
    "--standoff-mm",
    type=float,
    default=120.0,
    show_default=True,
    callback=_check("--standoff-mm", 0, MAX_STANDOFF_MM, open_low=True),
    help="Distance of the mount's swing centre from the wall [mm], within the sensors' range.",
)
@click.option(
    "--lag-mm",
    type=float,
    default=15.0,
    show_default=True,
    callback=_check("--lag-mm", 0, MAX_LAG_MM),
    help="Estimate the wall this far behind the mount's bisector along the wall [mm]: a profile, "
    "with echoes on both sides of each point. 0: at the bisector, online, as the loop asks.",
)
@click.option("--seed", type=click.IntRange(0, 2**63 - 1), default=0, show_default=True)
@click.option(
    "--plot",
    "plot_file",
    type=click.Path(path_type=Path, dir_okay=False),
    default=None,
    help="Write a PNG of the true against the estimated wall and γ here.",
)
@click.option("--json", "as_json", is_flag=True, help="Print only the JSON document on stdout.")
def sense(
    surface_file: Path | None,
    waviness_mm: float,
    wavelength_mm: float,
    noise_mm: float,
    dropout: float,
    spike: float,
    beam_deg: float,
    speed_mm_s: float,
    standoff_mm: float,
    lag_mm: float,
    seed: int,
    plot_file: Path | None,
    as_json: bool,
) -> None:
    """Carry the array along a wall at the nominal standoff and report γ and distance errors."""
    from polishbot import units
    from polishbot.environment import Deviations, Surface
    from polishbot.sensing import ScanConfig, SensorSpec, scan_surface

    if plot_file is not None:
        from polishbot.io import check_output_location

        check_output_location(plot_file, "--plot")
    if surface_file is None:
        surface = Surface.shell()
    else:
        from polishbot.io import load_profile_csv

        surface = load_profile_csv(surface_file)
    if waviness_mm > 0:
        try:
            waves = Deviations(
                waviness_amplitude=units.mm_to_m(waviness_mm),
                waviness_wavelength=units.mm_to_m(wavelength_mm),
                seed=seed,
            )
        except ParameterError as exc:  # the model's rule, said in the options' terms
            if exc.field != "waviness_amplitude":
                raise
            rule = f"must be at most --wavelength-mm / 4 = {wavelength_mm / 4:g}"
            raise ParameterError("--waviness-mm", waviness_mm, rule) from None
        surface = waves.apply(surface)
    duration = units.m_to_mm(surface.length) / speed_mm_s
    if duration > MAX_SCAN_S:
        raise ParameterError(
            "--speed-mm-s",
            speed_mm_s,
            f"the scan of the {units.m_to_mm(surface.length):.0f} mm wall would last {duration:.3g} s"
            f" (at most {MAX_SCAN_S:g} s)",
        )
    if units.mm_to_m(lag_mm) >= surface.length:
        raise ParameterError(
            "--lag-mm", lag_mm, f"must be shorter than the wall ({units.m_to_mm(surface.length):.0f} mm)"
        )
    spec = SensorSpec(
        noise_std=units.mm_to_m(noise_mm),
        dropout=dropout,
        spike=spike,
        beam_half_angle=units.deg_to_rad(beam_deg),
        rate_hz=50.0,
    )
    cfg = ScanConfig(
        standoff=units.mm_to_m(standoff_mm),
        speed=units.mm_to_m(speed_mm_s),
        eval_every=20,
        lag=units.mm_to_m(lag_mm),
    )
    result = scan_surface(surface, spec, config=cfg, seed=seed)
    summary = result.summary()
    from polishbot import __version__

    summary.update(
        {
            "surface": str(surface_file) if surface_file else "shell",
            "waviness_mm": waviness_mm,
            "noise_mm": noise_mm,
            "dropout": dropout,
            "spike": spike,
            "lag_mm": lag_mm,
            "seed": seed,
            "version": __version__,
        }
    )
    g_rms = summary["gamma_rms_deg"]
    if plot_file is not None:
        from polishbot.report.figures import save_png
        from polishbot.report.sensing_plots import plot_scan

        save_png(
            plot_scan(
                surface,
                result,
                f"{summary['surface']}: " + ("no valid estimate" if g_rms is None else f"γ RMS {g_rms:.3f}°"),
            ),
            plot_file,
        )
    if as_json:
        click.echo(json.dumps(summary, indent=2))
        return
    click.echo(
        f"scan of {summary['surface']}: {summary['samples']} samples ({summary['valid_samples']} valid), "
        f"the wall {lag_mm:g} mm behind the mount's bisector"
    )
    if g_rms is None:
        click.echo("  no valid estimate")
    else:
        g_max, d_rms, d_max = summary["gamma_max_deg"], summary["distance_rms_mm"], summary["distance_max_mm"]
        click.echo(f"  γ error: RMS {g_rms:.3f} deg, max {g_max:.3f} deg")
        click.echo(f"  distance error: RMS {d_rms:.3f} mm, max {d_max:.3f} mm")
    faults = result.faults
    click.echo("  faults: " + ", ".join(f"{k} {v}" for k, v in faults.items()))
