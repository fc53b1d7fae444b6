"""`polishbot compare --seeds N`: each cell's mean ± CI over the seeds, equal to the single jobs'
own metrics averaged here (each seed setting the sensors' noise and the part)."""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest
from scipy import stats

from polishbot.cli.main import main
from polishbot.sim.job import run_job
from polishbot.sim.job.scenario import Scenario

from .test_sweep import SCENARIO

pytest.importorskip("distributed")


def test_compare_over_seeds_is_the_mean_and_t_interval_of_the_single_jobs(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    cfg = tmp_path / "job.toml"
    cfg.write_text(SCENARIO, encoding="utf-8")
    args = ["compare", "--config", str(cfg), "--planners", "scurve", "--controllers", "hsic"]
    assert main([*args, "--seeds", "2", "--jobs", "2", "--json"]) == 0
    (cell,) = json.loads(capsys.readouterr().out)
    assert (cell["planner"], cell["controller"], cell["seeds"]) == ("scurve", "hsic", 2)
    base = Scenario.from_toml_text(SCENARIO)
    values = []
    for seed in (0, 1):
        sc = base.model_copy(update={"seed": seed, "deviations": base.deviations.replace(seed=seed)})
        values.append(run_job(sc).metrics["force_error_rms_N"])
    got = cell["metrics"]["force_error_rms_N"]
    mean = (values[0] + values[1]) / 2
    half = stats.t.ppf(0.975, 1) * abs(values[0] - values[1]) / math.sqrt(2) / math.sqrt(2)
    assert got["n"] == 2 and values[0] != values[1]
    assert got["mean"] == pytest.approx(mean, rel=1e-12)
    assert got["ci95_high"] - got["mean"] == pytest.approx(half, rel=1e-9)
