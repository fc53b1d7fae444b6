"""Benchmark: measurement plus estimation per sample.

Measures (1) one sensor reading (the nearest wall point in the beam, ``cone_range``) beside a
dense numpy brute force of the same query, (2) one estimator query with a refit, beside
``numpy.linalg.lstsq`` fitting a line to the same number of points (the floor of any fit), and
the refit alone (the kernel ``fit_ranges``) compiled, beside the same lstsq and the same kernel
in the interpreter, (3) the cost per 1 kHz control sample of the whole chain in a scan (three
sensors at 50 Hz, estimates every sample), and the scan's real-time factor.

Targets: measurement plus estimation <= 50 µs per sample (issue 5); one estimate with a refit
<= 100 µs (issue 13).

Run:  python benchmarks/bench_sensing.py
"""

from __future__ import annotations

import math
import sys
import time
import warnings
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import fmt, per_call

from polishbot.environment import Surface
from polishbot.kernels import call
from polishbot.sensing import (
    ArrayGeometry,
    ArrayPose,
    RangefinderArray,
    ScanConfig,
    SensorSpec,
    WallEstimator,
    cone_range,
    scan_surface,
    sensor_poses,
)
from polishbot.sensing.estimator import EST
from polishbot.sensing.fit import fit_ranges, focus


def main() -> None:
    warnings.filterwarnings("ignore")
    shell = Surface.shell()
    faces, axes = sensor_poses(ArrayGeometry(), ArrayPose(joint_x=0.4))
    alpha = math.radians(8.0)
    t_meas = per_call(lambda: cone_range(shell, faces[1], axes[1], alpha, 0.8))
    dense = shell.point(np.linspace(0, shell.length, 16_000))

    def brute() -> float:
        w = dense - faces[1]
        d = np.hypot(w[:, 0], w[:, 1])
        return float(d[(w @ axes[1]) >= math.cos(alpha) * d].min())

    t_brute = per_call(brute)

    # Fill an estimator with 1.5 s of readings on the cylinder, then time a query with refit.
    spec = SensorSpec(noise_std=0.001, rate_hz=50.0)
    array = RangefinderArray(shell, sensors=spec, seed=0)
    est = WallEstimator(initial_gamma=0.0)
    for k in range(1500):
        t = k * 1e-3
        est.update(array.step(t, ArrayPose(joint_x=0.3 + 0.02 * t)), t)
    origin, look = np.array([0.48, 0.06]), np.array([0.0, 1.0])

    def query() -> None:
        est.X[EST.dirty] = 1.0  # a refit due
        est.estimate(origin, look)

    t_query = per_call(query, repeat=3)
    # The refit alone (the kernel's share of a query), on the window around the query's focus.
    ahead, fx, fy = call(focus, est.points, est.flagged, *origin, *look, max(3, est.config.min_points))
    assert ahead and est.model is not None
    cfg_e = est.config
    around = np.flatnonzero(np.hypot(est.points[:, 0] - fx, est.points[:, 1] - fy) < 2.0 * cfg_e.bandwidth)
    start = est.model.gamma_at(fx, fy, cfg_e.bandwidth)
    n_w = len(around)

    window = (est.faces[around], est.axes[around], est.ranges[around], est.points[around])
    out = (np.zeros(4), np.zeros((4, 4)), np.empty(n_w), np.empty((n_w, 2)))

    def refit(compiled: bool) -> None:
        call(
            fit_ranges, *window, fx, fy, start, est.cfg, True, est.fit_held, int(cfg_e.iterations), *out,
            compiled=compiled,
        )  # fmt: skip

    t_refit = per_call(lambda: refit(True))
    t_refit_interp = per_call(lambda: refit(False), repeat=2)
    pts = est.points[-len(est.points) :]
    a = np.column_stack([np.ones(len(pts)), pts[:, 0]])
    t_lstsq = per_call(lambda: np.linalg.lstsq(a, pts[:, 1], rcond=None))

    # The chain the closed loop runs every 1 ms: due readings, the estimator's update, one
    # estimate at the query (a refit every 12 readings), with the array carried along the wall
    # at 120 mm standoff, 20 mm/s, as in `polishbot sense` (the poses are computed beforehand:
    # no ground truth inside the timing). On the cylinder the wall is fitted by a line; on the
    # near head by a parabola, its echoes off the beams' axes. Best of three fresh runs (the
    # machine's other load only ever adds time).
    geo = ArrayGeometry()

    def poses(s_from: float) -> list[tuple[ArrayPose, np.ndarray, np.ndarray]]:
        out = []
        for k in range(6000):  # 6 s: the estimator's 3 s window full for half of it
            s = s_from + 0.02 * k * 1e-3
            centre = shell.point(s) + 0.12 * shell.normal(s)
            d = -shell.normal(s)
            pose = ArrayPose(float(centre[0] - geo.l0), math.atan2(d[1], d[0]), float(centre[1] - geo.a))
            out.append((pose, centre, d))
        return out

    def chain(s_from: float, seed: int) -> float:
        track = poses(s_from)
        times = []
        for rep in range(3):
            array = RangefinderArray(shell.past_poles(), geometry=geo, sensors=spec, seed=seed + rep)
            est_c = WallEstimator(initial_gamma=float(shell.gamma(s_from)))
            t0 = time.perf_counter()
            for k, (pose, centre, d) in enumerate(track):
                t = k * 1e-3
                est_c.update(array.step(t, pose), t)
                est_c.estimate(centre, d)
            times.append((time.perf_counter() - t0) / len(track))
        return min(times)

    per_sample = chain(0.7, 1)  # the cylinder, s = 0.70..0.82 m
    per_head = chain(0.25, 1)  # the near head before the knuckle, s = 0.25..0.37 m
    # A scan with its ground truth (a ray cast per evaluation), for the real-time factor.
    cfg = ScanConfig(standoff=0.12, speed=0.05, eval_every=1)
    part = shell.with_vertices(shell.vertices[400:700], shell.tangents[400:700], "cylinder part")
    t0 = time.perf_counter()
    res = scan_surface(part, spec, config=cfg, seed=0)
    wall = time.perf_counter() - t0
    sim_time = float(res.t[-1])

    print("sensing: one reading, one estimate, and per 1 kHz sample in a scan")
    rows = [
        ("one reading (cone_range)", t_meas, t_brute, "dense numpy brute force"),
        ("one estimate with refit", t_query, t_lstsq, "numpy lstsq line fit, same points"),
        ("one refit (compiled)", t_refit, t_lstsq, "numpy lstsq line fit, same points"),
        ("one refit (compiled)", t_refit, t_refit_interp, "the same kernel in the interpreter"),
    ]
    for name, ours, ref, ref_name in rows:
        print(f"{name:<32}{fmt(ours):>12}   vs {ref_name}: {fmt(ref)} ({ours / ref:.1f}x)")
    print(f"per 1 kHz sample: readings + update + one estimate, cylinder: {fmt(per_sample)}")
    print(f"per 1 kHz sample: readings + update + one estimate, near head: {fmt(per_head)}")
    print(f"scan with ground truth every sample, real-time factor: {sim_time / wall:.2f}")
    print(f"readings in the estimator's window: {len(est.ranges)}")
    print(f"readings the refit weighs: {len(around)}")
    print("targets: measurement plus estimation <= 50 µs per sample (issue 5);")
    print("         one estimate with refit <= 100 µs (issue 13)")


if __name__ == "__main__":
    main()
