"""Bad input across the commands, as a new user gives it: each case exits 2 with one line naming
the file, key or option, the value and the rule, no traceback, and nothing written. The cases
are classes (bools and strings for numbers, NaN and inf, negative and huge seeds, outputs that
cannot be written, work that cannot end, profiles that are no wall), not a list of examples."""

from __future__ import annotations

from pathlib import Path

import pytest

from polishbot.cli.main import main

#: (a scenario TOML fragment, a word the message must hold).
SCENARIOS = [
    ("[contact]\nstiffness = true\n", "contact.stiffness"),
    ("[contact]\nstiffness = '5e4'\n", "contact.stiffness"),
    ("[sensing.geometry]\nx1 = nan\n", "sensing.geometry.x1"),
    ("[sensing.sensor]\nspike_max = inf\n", "sensing.sensor.spike_max"),
    ("[sensing.estimator]\nmax_points = 100000000\n", "sensing.estimator.max_points"),
    ("[sensing.estimator]\nwindow_time = 1e9\n", "sensing.estimator.window_time"),
    ("seed = -3\n", "seed"),
    ("seed = 9223372036854775808\n", "seed"),
    ("[deviations]\nseed = -1\n", "deviations.seed"),
    ("[planning]\nfeed_curved_m_s = 1e308\n", "planning.feed_curved_m_s"),
    ("[planning]\nfeed_curved_m_s = 1e-9\nfeed_straight_m_s = 1e-9\n", "the pass would last"),
    ("[planning]\nfeeds_m_s = [0.05, true, 0.05]\n", "planning.feeds_m_s"),
    ("[planning]\nfeeds_m_s = [0.05, 0.05]\n", "one per section"),
    ("[robot]\nl2 = 1e308\n", "robot.l2"),
    ("[robot]\nm1 = 1e9\n", "robot.m1"),
    ("[wall_mode]\nfrequency = 1e6\n", "wall_mode.frequency"),
    ("[control]\ndesired_force_N = 1e6\n", "control.desired_force_N"),
    ("[tool]\nspindle_rpm = -10\n", "tool.spindle_rpm"),
    ("[tool]\nspindle_rpm = nan\n", "tool.spindle_rpm"),
    ("[contact]\nfriction = 5.0\n", "contact.friction"),
    ("[simulation]\nsubsteps = 0\n", "simulation.substeps"),
    ("[simulation]\nsubsteps = 'fast'\n", "simulation.substeps"),
    ("[supervisor]\nforce_max_N = -1\n", "supervisor.force_max_N"),
    ("[workpiece]\nenvelope_x_m = [2.0, 1.0]\n", "envelope_x_m"),
    ("[scan]\nspeed_m_s = 0\n", "scan.speed_m_s"),
    ("[approach]\nstandoff_m = inf\n", "approach.standoff_m"),
    ("[supervisor]\nchatter_band_hz = 600.0\n", "supervisor.chatter_band_hz"),
]


def _one_line_exit_2(capsys: pytest.CaptureFixture[str], code: int, needle: str) -> str:
    err = capsys.readouterr().err
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert code == 2, err
    assert "Traceback" not in err
    errors = [ln for ln in lines if ln.startswith("polishbot: error:")]
    assert len(errors) == 1, lines
    assert needle in errors[0], errors[0]
    return errors[0]


@pytest.mark.parametrize(("toml", "needle"), SCENARIOS, ids=[s[1] for s in SCENARIOS])
def test_a_bad_scenario_value_exits_2_and_writes_nothing(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], toml: str, needle: str
) -> None:
    cfg = tmp_path / "job.toml"
    cfg.write_text(toml)
    out = tmp_path / "run"
    line = _one_line_exit_2(capsys, main(["simulate", "--config", str(cfg), "--out", str(out)]), needle)
    assert str(cfg) in line
    assert not out.exists() and list(tmp_path.iterdir()) == [cfg]


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["simulate", "--seed", "-1"], "--seed"),
        (["sense", "--seed", "-5"], "--seed"),
        (["sense", "--speed-mm-s", "nan"], "--speed-mm-s"),
        (["simulate", "--drawing", "{tmp}/missing.dxf"], "no such file"),
    ],
)
def test_bad_options_exit_2(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], args: list[str], needle: str
) -> None:
    argv = [a.replace("{tmp}", str(tmp_path)) for a in args] + ["--out", str(tmp_path / "run")] * (
        args[0] == "simulate"
    )
    _one_line_exit_2(capsys, main(argv), needle)
    assert not (tmp_path / "run").exists()


def test_an_output_under_a_file_is_refused_before_the_work(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    blocker = tmp_path / "afile"
    blocker.write_text("x")
    _one_line_exit_2(capsys, main(["simulate", "--out", str(blocker / "run")]), "--out")
    _one_line_exit_2(capsys, main(["sense", "--plot", str(blocker / "p.png")]), "--plot")
    _one_line_exit_2(capsys, main(["reproduce", "hsic", "--plots", str(blocker / "d")]), "--plots")


@pytest.mark.parametrize(
    ("content", "needle"),
    [
        (
            "x_m,y_m\n0.5,0\n0.9,0.3\n1.3,0.3\n1.7,0\n".replace("0.", "500").replace("1.", "1500"),
            "millimetres",
        ),
        ("x_mm,y_mm\n1700,0\n1300,300\n900,300\n500,-5\n", "y ="),
        ("x_mm,y_mm\n500,0\n900,300\n700,-1\n", "at least 4"),
        ("x_mm,y_mm\n500,0\n900,300\n700,100\n1300,300\n1700,0\n", "folds back"),
        ("x_mm,y_mm\n500,0\n900,300\n1300,300\n1700,40\n", "pole to pole"),
    ],
)
def test_a_real_wall_that_is_no_wall_is_refused(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], content: str, needle: str
) -> None:
    f = tmp_path / "wall.csv"
    f.write_text(content)
    out = tmp_path / "run"
    line = _one_line_exit_2(capsys, main(["simulate", "--actual-surface", str(f), "--out", str(out)]), needle)
    assert str(f) in line and not out.exists()
