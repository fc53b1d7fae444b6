#!/usr/bin/env python3
"""Which local wall model could follow the shell's knuckle B, given the *true* echo points?

An oracle, to choose the estimator's model: the scan of ``polishbot sense`` over the near head
and the knuckle B (s = 0.22–0.56 m; 20 mm/s at 120 mm standoff, the three sensors at 50 Hz in
turn, σ = 1 mm along each beam, no dropouts or spikes), but each reading's echo point is the
true one (``cone_range``'s point, moved by the range noise along the beam) and the local frame
is the true tangent at the query. Around each query (the bisector's hit, every 20 ms) it fits
by weighted least squares, with the estimator's tricube kernel, the readings of the last
``--window-s``: a parabola, a parabola plus a hinge c3·max(0, u − u_B)² at the *known* knot,
a cubic, and a cubic whose top terms are dropped while not significant (as the estimator does,
at 1.5σ here), and prints the γ RMS error near B (±40 mm), away from it (beyond ±60 mm) and
over all. Used for docs/sensing.md.

Usage:  python tools/estimator_oracle_probe.py [--seed N] [--window-s W] [--bandwidth-mm H]
"""

from __future__ import annotations

import argparse
import math

import numpy as np

from polishbot.environment import Surface
from polishbot.sensing import ArrayGeometry, ArrayPose, cone_range, sensor_poses

S_B, S_FROM, S_TO, SPEED, SIGMA = 0.379, 0.22, 0.56, 0.02, 0.001


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--window-s", type=float, default=1.5)
    parser.add_argument("--bandwidth-mm", type=float, default=60.0)
    args = parser.parse_args()
    shell = Surface.shell()
    sensed = shell.past_poles()
    geo, alpha, h = ArrayGeometry(), math.radians(8.0), args.bandwidth_mm / 1e3
    rng = np.random.default_rng(args.seed)
    duration = (S_TO - S_FROM) / SPEED
    times, true_pts, noisy_pts = [], [], []
    for k in range(int(duration * 150)):
        t, sensor = k / 150.0, k % 3
        s = S_FROM + SPEED * t
        centre = shell.point(s) + 0.12 * shell.normal(s)
        look = -shell.normal(s)
        pose = ArrayPose(float(centre[0] - geo.l0), math.atan2(look[1], look[0]), float(centre[1] - geo.a))
        faces, axes = sensor_poses(geo, pose)
        hit = cone_range(sensed, faces[sensor], axes[sensor], alpha, 0.8)
        if hit is None:
            continue
        r, p = hit
        beam = (p - faces[sensor]) / np.linalg.norm(p - faces[sensor])
        times.append(t)
        true_pts.append(p)
        noisy_pts.append(faces[sensor] + (r + SIGMA * rng.standard_normal()) * beam)
    ts, pts = np.array(times), np.array(noisy_pts)
    knot = shell.point(S_B)
    models = ("parabola", "hinge at the known knot", "cubic", "cubic, insignificant terms dropped")
    errors: dict[str, list[float]] = {m: [] for m in models}
    where = []
    for t in np.arange(1.6, duration, 0.02):
        s = S_FROM + SPEED * t
        centre = shell.point(s) + 0.12 * shell.normal(s)
        q = sensed.intersect_ray(centre, -shell.normal(s), 2.0)
        if q is None:
            continue
        g_true = float(sensed.gamma(q.s))
        ca, sa = math.cos(g_true), math.sin(g_true)
        d = pts[(ts <= t) & (ts > t - args.window_s)] - q.point
        u, v = ca * d[:, 0] + sa * d[:, 1], -sa * d[:, 0] + ca * d[:, 1]
        w = np.sqrt(np.clip(1.0 - (np.abs(u) / h) ** 3, 0.0, None) ** 3)
        u_b = ca * (knot[0] - q.point[0]) + sa * (knot[1] - q.point[1])
        where.append(s)
        for m in models:
            cols = [np.ones_like(u), u, u * u]
            if m.startswith("hinge") and abs(u_b) < h:
                cols.append(np.maximum(u - u_b, 0.0) ** 2)
            if m.startswith("cubic"):
                cols.append(u**3)
            while True:
                a = np.column_stack(cols) * w[:, None]
                coef = np.linalg.lstsq(a, v * w, rcond=None)[0]
                if not m.endswith("dropped") or len(cols) <= 2:
                    break
                cov = SIGMA**2 * np.linalg.inv(a.T @ a)
                if abs(coef[-1]) >= 1.5 * math.sqrt(cov[-1, -1]):
                    break
                cols = cols[:-1]
            slope = coef[1]
            if m.startswith("hinge") and abs(u_b) < h and u_b < 0.0:
                slope += 2.0 * coef[3] * (0.0 - u_b)  # the query on the hinge's far side
            errors[m].append(math.degrees(math.atan(slope)))
    s_arr = np.array(where)
    near, away = np.abs(s_arr - S_B) < 0.04, np.abs(s_arr - S_B) > 0.06
    print(f"seed {args.seed}, window {args.window_s:g} s, kernel {args.bandwidth_mm:g} mm: γ RMS [deg]")
    for m in models:
        e = np.array(errors[m])
        rms = [float(np.sqrt(np.mean(e[sel] ** 2))) for sel in (near, away, np.ones_like(near))]
        print(f"  {m:<36} near B {rms[0]:.2f}   away {rms[1]:.2f}   all {rms[2]:.2f}")


if __name__ == "__main__":
    main()
