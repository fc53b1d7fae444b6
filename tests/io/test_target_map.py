"""Target removal maps: a CSV read back as written, and every bad file refused with one line
naming the file and the problem (exit 2 from `polishbot simulate`, no run folder)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from polishbot.cli.main import main
from polishbot.io import TargetFileError, load_target_map, write_target_map
from polishbot.sim.coverage import TargetMap

GOOD = "s_mm,phi_deg,depth_um\n" + "\n".join(
    f"{s},{p},{0.2 + 0.001 * s + 0.01 * math.cos(math.radians(p)):.6f}"
    for s in (0, 100, 200)
    for p in (0, 90, 180, 270)
)


def test_a_map_reads_back_as_written(tmp_path: Path) -> None:
    f = tmp_path / "t.csv"
    f.write_text(GOOD)
    t = load_target_map(f, 1.0)
    np.testing.assert_allclose(t.s, [0.0, 0.1, 0.2])
    np.testing.assert_allclose(t.phi, np.radians([0, 90, 180, 270]))
    assert t.depth.shape == (3, 4) and t.depth[1, 0] == pytest.approx((0.2 + 0.1 + 0.01) * 1e-6, rel=1e-6)
    again = load_target_map(write_target_map(t, tmp_path / "u.csv"), 1.0)
    np.testing.assert_allclose(again.depth, t.depth, rtol=1e-5)
    # Rows in any order.
    lines = GOOD.splitlines()
    f.write_text("\n".join([lines[0], *reversed(lines[1:])]))
    np.testing.assert_allclose(load_target_map(f, 1.0).depth, t.depth)


def _bad(lines: list[str]) -> str:
    return "\n".join(lines)


BAD = {
    "nan": ([*GOOD.split("\n")[:2], "0,90,nan", *GOOD.split("\n")[3:]], "NaN"),
    "negative": (GOOD.replace("\n100,90,", "\n100,90,-", 1).split("\n"), "must lie in [0, "),
    "phi 360": (GOOD.replace("\n200,270,", "\n200,360,", 1).split("\n"), "must lie in [0, 360)"),
    "beyond": (GOOD.replace("\n200,", "\n2000,").split("\n"), "beyond the meridian"),
    "irregular": (GOOD.replace("\n200,", "\n250,").split("\n"), "irregular"),
    "incomplete": (GOOD.split("\n")[:-1], "incomplete"),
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
        load_target_map(f, 1.0)
    assert words in str(err.value) and str(f) in str(err.value) and "\n" not in str(err.value)


@pytest.mark.parametrize("case", ["negative", "beyond", "incomplete"])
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
