#!/usr/bin/env python3
"""Would aiming the mount ahead give the online estimate the profile's accuracy?

The scan of ``polishbot sense`` (the shell; σ = 1 mm, 10 % dropouts, 2 % spikes, 20 mm/s at
120 mm standoff, sensors at 50 Hz), but the mount's servo aims the bisector at the wall point
``--ahead-mm`` further along, and the estimator is asked, now, for the wall under the swing
centre o' (along its normal): the echoes then reach farther ahead of the point asked for, as
with ``--lag-mm``, but without waiting. Prints the γ RMS over the valid estimates. Used for
docs/sensing.md.

Usage:  python tools/scan_aim_ahead.py [--ahead-mm A] [--seed N]
"""

from __future__ import annotations

import argparse
import math

import numpy as np

from polishbot import units
from polishbot.environment import Surface
from polishbot.sensing import (
    ArrayGeometry,
    ArrayPose,
    EstimatorConfig,
    RangefinderArray,
    SensorSpec,
    WallEstimator,
)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--ahead-mm", type=float, default=15.0, help="where the bisector aims, ahead")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    surface, geo = Surface.shell(), ArrayGeometry()
    spec = SensorSpec(noise_std=0.001, dropout=0.1, spike=0.02, rate_hz=50.0)
    array = RangefinderArray(surface.past_poles(0.15), geo, spec, seed=args.seed)
    est = WallEstimator(EstimatorConfig(), float(surface.gamma(0.0)), spec.beam_half_angle)
    ahead, speed, dt = units.mm_to_m(args.ahead_mm), 0.02, 1e-3
    errors = []
    for k in range(int(surface.length / (speed * dt)) + 1):
        t, s = k * dt, speed * k * dt
        normal = surface.normal(s)
        centre = surface.point(s) + 0.12 * normal
        look = surface.point(min(s + ahead, surface.length)) - centre
        pose = ArrayPose(float(centre[0] - geo.l0), math.atan2(look[1], look[0]), float(centre[1] - geo.a))
        readings = array.step(t, pose)
        if readings or k % 20 == 0:
            est.update(readings, t)
        if k % 20:
            continue
        truth = surface.intersect_ray(centre, -normal, 2.0)
        e = est.estimate(centre, -normal)
        if truth is not None and e.valid:
            errors.append(math.remainder(e.gamma - float(surface.gamma(truth.s)), math.tau))
    rms = math.degrees(float(np.sqrt(np.mean(np.square(errors)))))
    print(
        f"aim {args.ahead_mm:g} mm ahead, seed {args.seed}: γ RMS {rms:.3f} deg over {len(errors)} estimates"
    )


if __name__ == "__main__":
    main()
