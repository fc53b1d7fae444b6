"""`polishbot tune-force`: the objective against hand-made rows, and a small seeded study that
is the same twice and reports its bounds."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from polishbot.cli.main import main
from polishbot.sweep.tune import PENALTY_ABORT_N, PENALTY_CONTACT_N, PENALTY_EXCURSION_N, objective

pytest.importorskip("optuna")
pytest.importorskip("distributed")


def test_the_objective_is_the_mean_rms_plus_its_penalties() -> None:
    rows = [
        {"status": "completed", "error": None, "force_error_rms_N": 0.2, "contact_fraction": 1.0},
        {"status": "completed", "error": None, "force_error_rms_N": 0.4, "contact_fraction": 0.9,
         "faults.force_excursion": 2},
        {"status": "aborted", "error": None, "force_error_rms_N": 1.0, "contact_fraction": 1.0},
        {"status": "error", "error": "ValueError: x"},
    ]  # fmt: skip
    expected = (
        0.2
        + (0.4 + 2 * PENALTY_EXCURSION_N + 0.1 * PENALTY_CONTACT_N)
        + (PENALTY_ABORT_N + 1.0)
        + PENALTY_ABORT_N
    ) / 4
    assert objective(rows) == pytest.approx(expected)


def test_a_seeded_study_is_the_same_twice(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    cfg = tmp_path / "job.toml"
    cfg.write_text("seed = 1\n[planning]\nfeeds_m_s = [0.2, 0.3, 0.2]\n", encoding="utf-8")
    args = ["tune-force", "--config", str(cfg), "--controllers", "pid", "--trials", "3", "--seeds", "1"]
    out = tmp_path / "tuning.md"
    assert main([*args, "--workers", "2", "--json", "--out", str(out)]) == 0
    first = json.loads(capsys.readouterr().out)
    assert main([*args, "--workers", "2", "--json"]) == 0
    second = json.loads(capsys.readouterr().out)
    assert first["results"] == second["results"]
    (r,) = first["results"]
    assert len(r["trials"]) == 3 and r["value"] == min(t["value"] for t in r["trials"])
    assert set(r["best"]) == {"kp", "ki", "kd"}
    text = out.read_text(encoding="utf-8")
    assert "## pid" in text and ("No best gain lies on a bound" in text or "On a bound" in text)


def test_bad_controllers_are_refused(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["tune-force", "--controllers", "pid,telepathy"]) == 2
    assert "--controllers" in capsys.readouterr().err
