#!/usr/bin/env python3
"""Print where the wall estimator's γ error comes from along the shell.

Runs the scan of ``polishbot sense`` (σ = 1 mm, 10 % dropouts, 2 % spikes, 20 mm/s at 120 mm
standoff, sensors at 50 Hz, the wall 15 mm behind the bisector, seed 0) and prints the γ RMS error over each stretch of 200
evaluations, with the arc length it covers. Used for docs/sensing.md.

Usage:  python tools/scan_breakdown.py [--waviness-mm A] [--psi-deg PSI] [--standoff-mm D]
                                      [--bandwidth-mm H] [--noise-mm S] [--quantization-mm Q]
                                      [--lag-mm L] [--seed N]
                                      [--set KEY=VALUE ...]   (an EstimatorConfig setting, TOML value)
"""

from __future__ import annotations

import argparse
import tomllib

import numpy as np

from polishbot import units
from polishbot.environment import Deviations, Surface
from polishbot.sensing import ArrayGeometry, EstimatorConfig, ScanConfig, SensorSpec, scan_surface


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--waviness-mm", type=float, default=0.0)
    parser.add_argument("--psi-deg", type=float, default=30.0, help="angle between sensors 2 and 3")
    parser.add_argument("--standoff-mm", type=float, default=120.0, help="o' from the wall")
    parser.add_argument("--bandwidth-mm", type=float, default=60.0, help="the estimator's kernel radius")
    parser.add_argument("--noise-mm", type=float, default=1.0)
    parser.add_argument("--quantization-mm", type=float, default=0.3)
    parser.add_argument("--lag-mm", type=float, default=15.0, help="the wall this far behind the bisector")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument(
        "--set", action="append", default=[], metavar="KEY=VALUE", help="an estimator setting"
    )
    args = parser.parse_args()
    surface = Surface.shell()
    if args.waviness_mm > 0:
        surface = Deviations(
            waviness_amplitude=args.waviness_mm / 1e3, waviness_wavelength=0.2, seed=0
        ).apply(surface)
    spec = SensorSpec(
        noise_std=units.mm_to_m(args.noise_mm),
        quantization=units.mm_to_m(args.quantization_mm),
        dropout=0.1,
        spike=0.02,
        rate_hz=50.0,
    )
    geometry = ArrayGeometry(psi=units.deg_to_rad(args.psi_deg))
    config = ScanConfig(
        standoff=units.mm_to_m(args.standoff_mm), speed=0.02, eval_every=20, lag=units.mm_to_m(args.lag_mm)
    )
    settings = {k: tomllib.loads(f"v = {v}")["v"] for k, _, v in (item.partition("=") for item in args.set)}
    est = EstimatorConfig(
        **{"bandwidth": units.mm_to_m(args.bandwidth_mm), "noise_std": max(spec.noise_std, 1e-4), **settings}
    )
    result = scan_surface(surface, spec, geometry=geometry, config=config, estimator=est, seed=args.seed)
    err = np.degrees(np.abs(result.gamma_error))
    print(f"γ RMS over the valid estimates: {np.sqrt(np.nanmean(err**2)):.3f} deg")
    print(f"{'s from [mm]':>12}{'s to [mm]':>11}{'γ RMS [deg]':>13}")
    for i in range(0, len(err), 200):
        block = err[i : i + 200]
        if np.isfinite(block).any():
            s0, s1 = result.s[i] * 1e3, result.s[min(i + 199, len(err) - 1)] * 1e3
            print(f"{s0:12.0f}{s1:11.0f}{np.sqrt(np.nanmean(block**2)):13.2f}")


if __name__ == "__main__":
    main()
