"""The supervisor: each limit stops the job with a retract, the run folder is still written,
the exit code is 3 and the reason is one line on stderr; a completed job exits 0."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from polishbot.cli.main import main

FAST = """seed = 1
[planning]
feeds_m_s = [0.2, 0.3, 0.2]
"""

#: One way to make each limit bite on the fast default job, and the reason expected.
LIMITS = {
    "force": ("[supervisor]\nforce_max_N = 21.0\n", "force"),
    # A 2 mm step toward the tool (a weld seam) at 0.6 m; the force limit set out of the way. (A
    # limit below the pad's compression at F_d, 0.4 mm, is refused before the work.)
    "penetration": (
        "[supervisor]\npenetration_max_m = 0.0006\nforce_max_N = 500.0\n"
        "[deviations]\nstep_height = 0.002\nstep_at = 0.6\nstep_width = 0.002\n",
        "penetration",
    ),
    "tool_angle": ("[supervisor]\ntool_angle_max_rad = 0.002\n", "tool_angle"),
    "joint_limit": ("[supervisor]\njoint_margin = [0.002, 0.5, 0.005]\n", "joint_limit"),
    # The wall 12 mm beyond its drawing, the approach looking 5 mm past it (within the stroke).
    "no_contact": (
        "[sensing]\nenabled = false\n[approach]\noverrun_m = 0.005\n[deviations]\noffset_x = -0.012\n",
        "no_contact",
    ),
    "contact_lost": (
        "[supervisor]\ncontact_loss_max_s = 0.01\n[deviations]\nstep_height = -0.003\nstep_at = 0.6\n"
        "step_width = 0.002\n",
        "contact_lost",
    ),
}


@pytest.mark.parametrize("limit", list(LIMITS))
def test_each_limit_retracts_and_exits_3_with_the_folder_written(
    limit: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    extra, what = LIMITS[limit]
    cfg = tmp_path / "job.toml"
    cfg.write_text(FAST + extra)
    out = tmp_path / "run"
    code = main(["simulate", "--config", str(cfg), "--out", str(out), "--json"])
    captured = capsys.readouterr()
    assert code == 3, captured.err
    summary = json.loads(captured.out)
    assert summary["status"] == "aborted"
    assert summary["abort_reason"]["what"] == what
    lines = [ln for ln in captured.err.splitlines() if ln.startswith("polishbot: aborted")]
    assert len(lines) == 1 and summary["abort_reason"]["message"] in lines[0]
    for name in ("summary.json", "timeseries.parquet", "report.html", "scenario.toml"):
        assert (out / name).exists()
    report = (out / "report.html").read_text()
    assert "ABORTED" in report
    # The summary's row gives the reason's fields by name, not a Python dict's repr.
    assert f"<th>abort_reason</th><td class='num'>what: {what}; message: " in report
    assert "{&#x27;" not in report
    import pyarrow.parquet as pq

    ts = pq.read_table(out / "timeseries.parquet").to_pydict()
    assert ts["phase"][-1] == "retract"  # the log goes up to the end of the retract
    if what == "no_contact":
        assert summary["polished_fraction"] == 0.0 and summary["force_peak_N"] == 0.0
    assert ts["normal_force_N"][-1] == 0.0  # off the wall
    assert summary["force_peak_N"] == pytest.approx(max(ts["normal_force_N"]))


def test_a_completed_job_exits_0_and_says_so(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    cfg = tmp_path / "job.toml"
    cfg.write_text(FAST)
    assert main(["simulate", "--config", str(cfg), "--out", str(tmp_path / "run"), "--json"]) == 0
    captured = capsys.readouterr()
    summary = json.loads(captured.out)
    assert summary["status"] == "completed" and summary["abort_reason"] is None
    assert "polishbot: completed" in captured.err
    assert summary["force_peak_N"] <= 2.0 * 20.0  # four times the default feed
