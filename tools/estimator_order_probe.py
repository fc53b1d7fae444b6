#!/usr/bin/env python3
"""Would a higher-order local model fix the estimator's error at the shell's knuckles?

Runs the scan of ``polishbot sense`` on the shell and, at every valid estimate, also fits a
quadratic and a cubic by weighted least squares (the same tricube kernel) to the echo points the
estimator holds, in its local frame; prints the γ RMS error of the estimator and of both fits,
overall and on the stretches around the knuckles B and C and on the cylinder. With
``--noise-mm 0`` (no noise, quantization, dropouts or spikes) the difference between the orders
is the model's bias alone. Used for docs/sensing.md.

Usage:  python tools/estimator_order_probe.py [--noise-mm 0]
"""

from __future__ import annotations

import argparse
import math

import numpy as np

from polishbot import units
from polishbot.environment import Surface
from polishbot.sensing import ScanConfig, SensorSpec, scan_surface
from polishbot.sensing import estimator as est_mod


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--noise-mm", type=float, default=0.0)
    args = parser.parse_args()
    shell = Surface.shell()
    rows: list[tuple[float, ...]] = []
    original = est_mod.WallEstimator.estimate

    def probed(self: est_mod.WallEstimator, origin: object, direction: object) -> est_mod.WallEstimate:
        e = original(self, origin, direction)
        truth = shell.intersect_ray(origin, direction)
        if not e.valid or self.model is None or truth is None:
            return e
        m, h = self.model, self.config.bandwidth
        uv = m.local(self.points[~self.flagged])
        du = uv[:, 0] - float(m.local(np.array([e.point]))[0, 0])
        w = np.clip(1.0 - np.abs(du / h) ** 3, 0.0, None) ** 3
        ok = w > 0
        slopes = []
        for degree in (2, 3):
            a = np.vander(du[ok], degree + 1, increasing=True) * np.sqrt(w[ok])[:, None]
            c = np.linalg.lstsq(a, uv[ok, 1] * np.sqrt(w[ok]), rcond=None)[0]
            slopes.append(m.angle + math.atan(c[1]))
        g = float(shell.gamma(truth.s))
        rows.append((truth.s, *(math.remainder(x - g, 2 * math.pi) for x in (e.gamma, *slopes))))
        return e

    est_mod.WallEstimator.estimate = probed  # type: ignore[method-assign]
    noisy = args.noise_mm > 0
    spec = SensorSpec(
        noise_std=units.mm_to_m(args.noise_mm),
        quantization=0.0003 if noisy else 0.0,
        dropout=0.1 if noisy else 0.0,
        spike=0.02 if noisy else 0.0,
        rate_hz=50.0,
    )
    scan_surface(shell, spec, config=ScanConfig(standoff=0.12, speed=0.02, eval_every=20), seed=0)
    a = np.array(rows)
    err = units.rad_to_deg(a[:, 1:])
    print(f"noise {args.noise_mm} mm, {len(a)} estimates; γ RMS [deg]: estimator, quadratic LS, cubic LS")
    for name, lo, hi in (
        ("all", 0.0, 9.0),
        ("around B", 0.30, 0.46),
        ("around C", 1.19, 1.31),
        ("cylinder", 0.5, 1.1),
    ):
        sel = (a[:, 0] >= lo) & (a[:, 0] < hi)
        rms = np.sqrt(np.mean(err[sel] ** 2, axis=0))
        print(f"  {name:<10}" + "".join(f"{v:10.2f}" for v in rms))


if __name__ == "__main__":
    main()
