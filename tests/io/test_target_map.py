"""Target removal maps: a CSV read back as written, and every bad file refused with one line
naming the file and the problem (exit 2 from `polishbot simulate`, no run folder)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from polishbot.cli.main import main
from polishbot.io import TargetFileError, load_target_map, write_target_map
from polishbot.planning import shell_inner_wall_path
from polishbot.sim.coverage import TargetMap

#: The default drawing's meridian (1608.12 mm long).
WALL = shell_inner_wall_path(0.313, 0.85, None, 0.5)

GOOD = "s_mm,phi_deg,depth_um\n" + "\n".join(
    f"{s},{p},{0.2 + 0.001 * s + 0.01 * math.cos(math.radians(p)):.6f}"
    for s in (0, 100, 200)
    for p in (0, 90, 180, 270)
)


def test_a_map_reads_back_as_written(tmp_path: Path) -> None:
    f = tmp_path / "t.csv"
    f.write_text(GOOD)
    t = load_target_map(f)
    np.testing.assert_allclose(t.s, [0.0, 0.1, 0.2])
    np.testing.assert_allclose(t.phi, np.radians([0, 90, 180, 270]))
    assert t.depth.shape == (3, 4) and t.depth[1, 0] == pytest.approx((0.2 + 0.1 + 0.01) * 1e-6, rel=1e-6)
    again = load_target_map(write_target_map(t, tmp_path / "u.csv"))
    np.testing.assert_allclose(again.depth, t.depth, rtol=1e-5)
    # Rows in any order.
    lines = GOOD.splitlines()
    f.write_text("\n".join([lines[0], *reversed(lines[1:])]))
    np.testing.assert_allclose(load_target_map(f).depth, t.depth)


def _bad(lines: list[str]) -> str:
    return "\n".join(lines)


BAD = {
    "nan": ([*GOOD.split("\n")[:2], "0,90,nan", *GOOD.split("\n")[3:]], "NaN"),
    "negative": (GOOD.replace("\n100,90,", "\n100,90,-", 1).split("\n"), "must lie in [0, "),
    "phi 360": (GOOD.replace("\n200,270,", "\n200,360,", 1).split("\n"), "must lie in [0, 360)"),
    "beyond": (GOOD.replace("\n200,", "\n2000,").split("\n"), "beyond the meridian"),
    "one ring": ([GOOD.split("\n")[0], *(r for r in GOOD.split("\n") if r.startswith("100,"))], "one ring"),
    "twice": ([*GOOD.split("\n"), GOOD.split("\n")[1]], "appears twice"),
    "header": (["s,phi,depth", *GOOD.split("\n")[1:]], "expected s_mm,phi_deg,depth_um"),
    "zero": (["s_mm,phi_deg,depth_um", "0,0,0", "0,180,0", "100,0,0", "100,180,0"], "nothing to remove"),
    "empty": ([""], "empty"),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_a_bad_map_is_refused_naming_the_file(case: str, tmp_path: Path) -> None:
    lines, words = BAD[case]
    f = tmp_path / "t.csv"
    f.write_text(_bad(lines))
    with pytest.raises(TargetFileError) as err:
        load_target_map(f, WALL)
    assert words in str(err.value) and str(f) in str(err.value) and "\n" not in str(err.value)


@pytest.mark.parametrize("case", ["negative", "beyond", "one ring"])
def test_simulate_refuses_a_bad_map_with_exit_2_and_writes_nothing(
    case: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    (tmp_path / "t.csv").write_text(_bad(BAD[case][0]))
    cfg = tmp_path / "job.toml"
    cfg.write_text('[coverage]\nstrategy = "spiral"\ntarget = "t.csv"\n')
    out = tmp_path / "run"
    assert main(["simulate", "--config", str(cfg), "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "t.csv" in err[0] and BAD[case][1] in err[0]
    assert not out.exists()


def test_simulate_refuses_a_target_the_spiral_cannot_remove_evenly(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    cfg = tmp_path / "job.toml"
    cfg.write_text('[coverage]\nstrategy = "spiral"\ntarget = "uniform"\ntarget_depth_um = 0.001\n')
    out = tmp_path / "run"
    assert main(["simulate", "--config", str(cfg), "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "job.toml" in err[0] and "coverage.target_depth_um" in err[0]
    assert not out.exists()


def test_a_uniform_target_map_is_the_same_everywhere() -> None:
    assert TargetMap.uniform(2e-7).depth.shape == (1, 1)


def test_the_example_form_error_loads_and_checks() -> None:
    """examples/coverage_form_error.toml names examples/targets/form_error.csv: the scenario
    loads, the map passes every check against the meridian, and its depth is 0.2 µm ± 25 %."""
    from polishbot.cli.simulate_cmd import load_and_check_target, load_scenario

    cfg = Path(__file__).resolve().parents[2] / "examples" / "coverage_form_error.toml"
    scenario, target = load_and_check_target(load_scenario(cfg, None), cfg, None)
    assert Path(scenario.coverage.target).is_absolute() and Path(scenario.coverage.target).exists()
    assert float(target.depth.mean()) == pytest.approx(0.2e-6, rel=0.01)
    assert target.depth.min() >= 0.75 * 0.2e-6 - 1e-12 and target.depth.max() <= 1.25 * 0.2e-6 + 1e-12


# -- maps as metrology delivers them (issue 35).


def _cases():  # type: ignore[no-untyped-def]
    """tools/target_map_cases.py: the form error written in the four shapes."""
    import importlib.util

    root = Path(__file__).resolve().parents[2]
    spec = importlib.util.spec_from_file_location("target_map_cases", root / "tools" / "target_map_cases.py")
    assert spec is not None and spec.loader is not None
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


CASES = _cases()


@pytest.mark.parametrize("shape", CASES.SHAPES)
def test_each_shape_of_map_is_read_and_planned_to_its_target(shape: str, tmp_path: Path) -> None:
    """A grid with its last row at the meridian's true end, scattered points, a point cloud and
    8 meridian traces of one smooth form error (±25 %) on a small vessel: each map is within
    1 % RMS of the form error where it covers the surface outside the pole caps, covers all but
    1 % of it, and the dwell plan meets the map within 5 % RMS there (issue 35)."""
    from polishbot.io import load_scenario_target
    from polishbot.sim.coverage.dwell import plan_dwell
    from polishbot.sim.coverage.removal import RemovalGrid
    from polishbot.sim.coverage.spiral import _rho_of, plan_coverage_spiral
    from polishbot.sim.coverage.target import MAP_DPHI, MAP_DS

    base = CASES.scenario()
    sc = base.model_copy(update={"shell": base.shell.replace(radius_m=0.15, cylinder_length_m=0.2, x0_m=0.6)})
    path = shell_inner_wall_path(0.15, 0.2, None, 0.6)
    file = CASES.write_shape(shape, sc, tmp_path / "map.csv")
    target = load_scenario_target(sc, file)
    rho = _rho_of(path)
    grid = RemovalGrid.regular(path.length, rho.at, MAP_DS, MAP_DPHI)
    truth = CASES.form_error_um(grid.s[:, None], grid.phi[None, :], path.length) * 1e-6
    covered = target.covered_on(grid)
    judged = covered & (grid.rho >= 0.5 * sc.coverage.footprint_width_m)[:, None]
    area = np.broadcast_to(grid.rho[:, None], grid.shape)
    assert np.sum(area[~covered]) <= 0.01 * np.sum(area)
    err = (target.on(grid) - truth)[judged] / float(np.mean(truth))
    assert np.sqrt(np.mean(err**2)) <= 0.01, target.method
    dwell = plan_dwell(sc, path, target, rho, lambda p: plan_coverage_spiral(sc, path, p), grid)
    miss = (dwell.predicted - dwell.target)[judged] / float(np.mean(dwell.target[judged]))
    w = area[judged]
    assert np.sqrt(np.sum(miss**2 * w) / np.sum(w)) <= 0.05
    expected = {"grid": "bilinear", "scattered": "RBF", "cloud": "RBF", "traces": "periodic cubic spline"}
    assert expected[shape] in target.method


def test_a_map_that_ends_short_of_the_meridian_reports_what_it_does_not_cover(tmp_path: Path) -> None:
    """Data over the first half of the meridian only: the second half is uncovered (planned at
    the covered mean, never extrapolated), and the regions name its extents."""
    from polishbot.sim.coverage.removal import RemovalGrid
    from polishbot.sim.coverage.result import uncovered_regions

    half = 0.5 * WALL.length * 1e3
    rows = [
        f"{s:g},{p:g},{0.2 + 0.001 * s:.6f}" for s in np.linspace(0.0, half, 41) for p in range(0, 360, 10)
    ]
    f = tmp_path / "t.csv"
    f.write_text("s_mm,phi_deg,depth_um\n" + "\n".join(rows) + "\n")
    t = load_target_map(f, WALL)
    grid = RemovalGrid.regular(WALL.length, lambda s: np.abs(WALL.point(s)[:, 1]), 0.005, np.radians(1.0))
    covered = t.covered_on(grid)
    assert covered[grid.s <= half * 1e-3].all() and not covered[grid.s > half * 1e-3].any()
    on = t.on(grid)
    assert np.allclose(on[~covered], t.mean_depth)
    got = uncovered_regions(grid.s, grid.phi, grid.rho, covered)
    assert got["target_uncovered_region_count"] == 1
    (region,) = got["target_uncovered_regions"]
    assert region["s_mm"][0] == pytest.approx(half, abs=5.0) and region["s_mm"][1] == pytest.approx(
        WALL.length * 1e3, abs=0.01
    )
    assert region["phi_deg"] == [0.0, 360.0]
    assert 30.0 < got["target_uncovered_area_pct"] < 70.0


def test_uncovered_regions_join_across_phi_zero_and_give_their_extents() -> None:
    """A gap from φ = 350° through 0 to 10° at s in [100, 200) mm is one region, its angles
    [350, 10]; a second, smaller gap comes after it."""
    from polishbot.sim.coverage.result import uncovered_regions

    s = (np.arange(100) + 0.5) * 0.005
    phi = np.radians(np.arange(360) + 0.5)
    covered = np.ones((100, 360), dtype=bool)
    covered[20:40, 350:] = covered[20:40, :10] = False
    covered[60:62, 100:105] = False
    got = uncovered_regions(s, phi, np.full(100, 0.3), covered)
    assert got["target_uncovered_region_count"] == 2
    big, small = got["target_uncovered_regions"]
    assert big["s_mm"] == pytest.approx([100.0, 200.0]) and big["phi_deg"] == pytest.approx([350.0, 10.0])
    assert small["phi_deg"] == pytest.approx([100.0, 105.0])
    assert big["area_m2"] == pytest.approx(20 * 20 * 0.005 * 0.3 * np.radians(1.0))


def _cloud(points: list[tuple[float, float, float]], depth: float = 0.2) -> str:
    return "x_mm,y_mm,z_mm,depth_um\n" + "\n".join(f"{x},{y},{z},{depth}" for x, y, z in points) + "\n"


def _on_wall(n: int, off_mm: float = 0.0, seed: int = 1) -> list[tuple[float, float, float]]:
    """Return n seeded points on the default drawing's surface, off it by ``off_mm`` toward the
    axis (outward where negative)."""
    rng = np.random.default_rng(seed)
    s = rng.uniform(0.05, WALL.length - 0.05, n)
    phi = rng.uniform(0.0, 2 * np.pi, n)
    xy = WALL.point(s)
    r = np.abs(xy[:, 1]) - off_mm * 1e-3
    return [
        (1e3 * x, 1e3 * a * np.cos(p), 1e3 * a * np.sin(p)) for x, a, p in zip(xy[:, 0], r, phi, strict=True)
    ]


def test_a_cloud_maps_onto_the_drawing_and_flags_points_off_it(tmp_path: Path) -> None:
    """A cloud on the drawing's surface maps to the s and φ it was made from; a point 20 mm off
    it is left out and reported with its line and distance."""
    from polishbot.sim.coverage.metrology import onto_meridian

    rng = np.random.default_rng(3)
    s = rng.uniform(0.0, WALL.length, 200)
    phi = rng.uniform(0.0, 2 * np.pi, 200)
    xy = WALL.point(s)
    pts = np.column_stack([xy[:, 0], np.abs(xy[:, 1]) * np.cos(phi), np.abs(xy[:, 1]) * np.sin(phi)])
    got_s, got_phi, dist = onto_meridian(pts, WALL)
    np.testing.assert_allclose(got_s, s, atol=1e-6)
    np.testing.assert_allclose(np.angle(np.exp(1j * (got_phi - phi))), 0.0, atol=1e-9)
    assert dist.max() < 1e-6
    points = _on_wall(400)
    points.insert(10, (points[10][0], points[10][1] * 0.9, points[10][2] * 0.9))
    f = tmp_path / "c.csv"
    f.write_text(_cloud(points))
    t = load_target_map(f, WALL)
    assert t.off_surface is not None and t.off_surface["points_off_surface"] == 1
    assert t.off_surface["farthest_line"] == 12 and t.off_surface["farthest_mm"] > 20.0


BAD_CLOUDS = {
    "all off": (lambda: _cloud(_on_wall(50, off_mm=-40.0)), "every point lies off the drawing's surface"),
    "three near": (
        lambda: _cloud(_on_wall(3) + _on_wall(50, off_mm=-40.0, seed=2)),
        "3 points on the surface: scattered points need at least 4",
    ),
    "in metres": (
        lambda: _cloud([(x * 1e-3, y * 1e-3, z * 1e-3) for x, y, z in _on_wall(50)]),
        "metres under an x_mm header",
    ),
    "negative depth": (lambda: _cloud(_on_wall(20), depth=-1.0), "must lie in [0, "),
    "NaN": (lambda: _cloud(_on_wall(20)).replace("\n", "\nnan,0,0,0.2\n", 1), "NaN"),
    "empty trace file": (lambda: "s_mm,phi_deg,depth_um\n", "holds no points"),
    "empty cloud": (lambda: "x_mm,y_mm,z_mm,depth_um\n", "holds no points"),
}


@pytest.mark.parametrize("case", sorted(BAD_CLOUDS))
def test_a_bad_cloud_or_trace_file_is_refused_in_one_line(
    case: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    make, words = BAD_CLOUDS[case]
    (tmp_path / "t.csv").write_text(make())
    cfg = tmp_path / "job.toml"
    cfg.write_text('[coverage]\nstrategy = "spiral"\ntarget = "t.csv"\n')
    out = tmp_path / "run"
    assert main(["simulate", "--config", str(cfg), "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "t.csv" in err[0] and words in err[0], err
    assert not out.exists()


def test_the_chosen_interpolation_is_kept_or_refused(tmp_path: Path) -> None:
    """``bilinear`` on scattered points is refused (the grid is incomplete); ``rbf`` on a
    complete grid reads it by the RBF."""
    rng = np.random.default_rng(2)
    pairs = zip(rng.uniform(0, 1600, 300), rng.uniform(0, 360, 300), strict=True)
    rows = [f"{s:.3f},{p:.3f},0.2" for s, p in pairs]
    f = tmp_path / "t.csv"
    f.write_text("s_mm,phi_deg,depth_um\n" + "\n".join(rows) + "\n")
    with pytest.raises(TargetFileError, match="incomplete"):
        load_target_map(f, WALL, interpolation="bilinear")
    assert "RBF" in load_target_map(f, WALL).method
    f.write_text(GOOD)
    assert "RBF" in load_target_map(f, WALL, interpolation="rbf").method
    assert "spline" in load_target_map(f, WALL).method  # 4 angles: traces
    assert "bilinear" in load_target_map(f).method  # no drawing: the grid as it stands
