"""Target maps as metrology delivers them (issue 35): one smooth form error written in four
shapes, each read by polishbot as a user's file is, and planned.

The form error: 0.2 µm on average, ±12.5 % twice along the meridian and ±12.5 % twice around
it, over the full-coverage scenario's drawing. Its shapes:

* ``grid``: every 10 mm along s and 10° around, the last row at the meridian's true end;
* ``scattered``: 3000 points at seeded random (s, φ), as from a CMM;
* ``cloud``: 20000 seeded random points (x_mm, y_mm, z_mm) on the surface of revolution, each
  off it by a seeded 0.05 mm RMS, as from a laser scanner;
* ``traces``: 8 meridian traces every 45°, a point every 5 mm, as from a profilometer.

For each: how the map on the removal map's cells differs from the form error where the data
covers the surface (RMS and largest, % of the mean), the uncovered area, and, with ``--run``, the
spiral planned and run to it: its removal against the map's target where the data covers it
(the issue's acceptance: within 5 % RMS).

Run:  python tools/target_map_cases.py [--run] [--out FOLDER] [--shapes ...] [--cloud-points N]
"""

from __future__ import annotations

import argparse
import math
import tempfile
import time
from pathlib import Path

import numpy as np

from polishbot.geometry.shell import shell_inner_wall_path
from polishbot.io import load_scenario_target
from polishbot.sim.coverage import run_coverage
from polishbot.sim.coverage.removal import RemovalGrid
from polishbot.sim.coverage.target import MAP_DPHI, MAP_DS
from polishbot.sim.job.scenario import Scenario, embedded_scenario_text

SEED = 35
SHAPES = ("grid", "scattered", "cloud", "traces")


def scenario() -> Scenario:
    """Return the full-coverage scenario with a spiral to a target file (named per case)."""
    sc = Scenario.from_toml_text(embedded_scenario_text("full-coverage"))
    cov = sc.coverage.replace(strategy="spiral", target="map.csv", target_depth_um=None, pitch_m=None)
    return sc.model_copy(update={"coverage": cov})


def form_error_um(s: np.ndarray, phi: np.ndarray, length: float) -> np.ndarray:
    """Return the form error's depth [µm] at arc lengths s [m] and angles φ [rad]."""
    return 0.2 * (1.0 + 0.125 * np.cos(4.0 * math.pi * s / length) + 0.125 * np.sin(2.0 * phi))


def write_shape(shape: str, sc: Scenario, file: Path, cloud_points: int = 20000) -> Path:
    """Write the form error as ``shape`` to ``file`` (see the module; the cloud of
    ``cloud_points``) and return it."""
    sh = sc.shell
    wall = shell_inner_wall_path(sh.radius_m, sh.cylinder_length_m, None, sh.x0_m)
    length = wall.length
    rng = np.random.default_rng(SEED)
    if shape == "grid":
        s = np.append(np.arange(0.0, length, 0.01), length)
        phi = np.radians(np.arange(0.0, 360.0, 10.0))
        ss, pp = (a.ravel() for a in np.meshgrid(s, phi, indexing="ij"))
    elif shape == "scattered":
        ss, pp = rng.uniform(0.0, length, 3000), rng.uniform(0.0, 2.0 * math.pi, 3000)
    elif shape == "traces":
        s = np.arange(0.0, length, 0.005)
        phi = np.radians(np.arange(0.0, 360.0, 45.0))
        ss, pp = (a.ravel() for a in np.meshgrid(s, phi, indexing="ij"))
    elif shape == "cloud":
        ss, pp = rng.uniform(0.0, length, cloud_points), rng.uniform(0.0, 2.0 * math.pi, cloud_points)
        xy = wall.point(ss)
        normal = np.column_stack([-wall.tangent(ss)[:, 1], wall.tangent(ss)[:, 0]])
        off = rng.normal(0.0, 5e-5, len(ss))
        x, r = xy[:, 0] + off * normal[:, 0], np.abs(xy[:, 1] + off * normal[:, 1])
        d = form_error_um(ss, pp, length)
        rows = [f"{a * 1e3:.6f},{b * 1e3:.6f},{c * 1e3:.6f},{e:.6f}" for a, b, c, e in
                zip(x, r * np.cos(pp), r * np.sin(pp), d, strict=True)]  # fmt: skip
        file.write_text("x_mm,y_mm,z_mm,depth_um\n" + "\n".join(rows) + "\n")
        return file
    else:
        raise ValueError(shape)
    d = form_error_um(ss, pp, length)
    rows = [f"{a * 1e3:.6f},{math.degrees(b) % 360.0:.6f},{c:.6f}" for a, b, c in zip(ss, pp, d, strict=True)]
    file.write_text("s_mm,phi_deg,depth_um\n" + "\n".join(rows) + "\n")
    return file


def interpolation_error(sc: Scenario, file: Path) -> dict[str, float | str]:
    """Return how the map read from ``file`` differs from the form error on the removal map's
    cells where it covers them outside the pole caps, and what it covers."""
    sh = sc.shell
    wall = shell_inner_wall_path(sh.radius_m, sh.cylinder_length_m, None, sh.x0_m)
    t0 = time.perf_counter()
    target = load_scenario_target(sc, file)
    read = time.perf_counter() - t0
    grid = RemovalGrid.regular(wall.length, lambda s: np.abs(wall.point(s)[:, 1]), MAP_DS, MAP_DPHI)
    truth = form_error_um(grid.s[:, None], grid.phi[None, :], wall.length) * 1e-6
    got, covered = target.on(grid), target.covered_on(grid)
    # Outside the pole caps (ρ ≥ a, half the track's width), where the removal is judged: at a
    # pole the form error's angles meet in one point.
    judged = covered & (grid.rho >= 0.5 * sc.coverage.footprint_width_m)[:, None]
    err = (got - truth)[judged] / float(np.mean(truth))
    area = np.broadcast_to(grid.rho[:, None], grid.shape)
    return {
        "method": target.method,
        "read_s": read,
        "error_rms_pct": 100.0 * float(np.sqrt(np.mean(err**2))),
        "error_max_pct": 100.0 * float(np.max(np.abs(err))),
        "uncovered_pct": 100.0 * float(np.sum(area[~covered]) / np.sum(area)),
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--run", action="store_true", help="also plan and run the spiral to each map")
    ap.add_argument("--out", type=Path, help="keep the maps in this folder")
    ap.add_argument("--shapes", nargs="*", default=list(SHAPES), choices=SHAPES)
    ap.add_argument("--cloud-points", type=int, default=20000, help="the cloud's size (20000)")
    args = ap.parse_args()
    sc = scenario()
    with tempfile.TemporaryDirectory() as tmp:
        folder = args.out or Path(tmp)
        folder.mkdir(parents=True, exist_ok=True)
        for shape in args.shapes:
            file = write_shape(shape, sc, folder / f"{shape}.csv", args.cloud_points)
            e = interpolation_error(sc, file)
            print(
                f"{shape:<10} read in {e['read_s']:.2f} s; against the form error where covered, outside the pole caps: "
                f"RMS {e['error_rms_pct']:.3f} %, largest {e['error_max_pct']:.3f} %; "
                f"uncovered {e['uncovered_pct']:.2f} % of the area\n           {e['method']}"
            )
            if args.run:
                job = sc.model_copy(update={"coverage": sc.coverage.replace(target=str(file))})
                t0 = time.perf_counter()
                res = run_coverage(job, target=load_scenario_target(job, file))
                m = res.metrics
                print(
                    f"           the spiral ({time.perf_counter() - t0:.0f} s): {m['status']}, removal "
                    f"against the target where covered RMS {m['removal_error_rms_pct']:.2f} %, largest "
                    f"{m['removal_error_max_pct']:.2f} %, uncovered {m.get('target_uncovered_area_pct', 0.0):.2f} %"
                )


if __name__ == "__main__":
    main()
