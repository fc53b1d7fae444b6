"""Every case of the bad-input corpus (tests/cli/bad_inputs.py) across every command and file
type: exit 2, one line on stderr naming the input, no traceback, nothing written, and the refusal
before any work (the work's entry points fail the test if they are reached)."""

from __future__ import annotations

import os
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

from polishbot.cli.main import main
from tests.cli.bad_inputs import CASES

#: Where each command's work starts; a refusal must come before any of them is called.
WORK = (
    "polishbot.sim.job.run_job",
    "polishbot.sim.job.job.run_pass",
    "polishbot.sim.job.job.run_closed_loop",
    "polishbot.sim.warmup.warm",
    "polishbot.sim.coverage.run_coverage",
    "polishbot.sim.job.compare.run_matrix",
    "polishbot.sensing.scan_surface",
    "polishbot.control.tune.tune_controllers",
    "polishbot.sweep.tune.tune_force_loop",
    "polishbot.sweep.engine.run_sweep",
    "polishbot.io.urdf.write_urdf",
    "polishbot.report.run_folder.write_run_folder",
)


@pytest.fixture
def no_work(monkeypatch: pytest.MonkeyPatch) -> Iterator[None]:
    import importlib

    def refuse(*_: Any, **__: Any) -> None:
        raise AssertionError("the work started before the input was refused")

    # Import every module first: one imported while another's function is replaced would keep
    # the replacement under its own name after the test.
    modules = [(importlib.import_module(t.rsplit(".", 1)[0]), t.rsplit(".", 1)[1]) for t in WORK]
    for mod, name in modules:
        assert hasattr(mod, name), (mod, name)  # the list follows the code
        monkeypatch.setattr(mod, name, refuse)
    yield


def _tree(root: Path) -> list[str]:
    return sorted(str(p.relative_to(root)) for p in root.rglob("*"))


@pytest.mark.usefixtures("no_work")
@pytest.mark.parametrize("case", sorted(CASES))
def test_bad_input_is_refused_in_one_line_before_any_work(
    case: str, tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    argv, files = CASES[case]
    for name, content in files.items():
        f = tmp_path / name
        f.parent.mkdir(parents=True, exist_ok=True)
        if isinstance(content, bytes):
            f.write_bytes(content)
        else:
            f.write_text(content, encoding="utf-8")
    before = _tree(tmp_path)
    monkeypatch.chdir(tmp_path)
    monkeypatch.delenv("DASK_SCHEDULER_ADDRESS", raising=False)
    code = main(argv)
    _, err = capsys.readouterr()
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert code == 2, (code, err)
    assert "Traceback" not in err
    assert len(lines) == 1 and lines[0].startswith("polishbot: error: "), lines
    assert _tree(tmp_path) == before, "something was written"
    # The line points at the input: the file, the option or the key it names.
    words = {a for a in argv[1:] if len(a) >= 3 and not a.lstrip("-").replace(".", "").isdigit()}
    named = (words - {"run", "out"}) | set(files)
    assert any(n.split("/")[0] in lines[0] for n in named), lines[0]
    assert os.getcwd() == str(tmp_path)


def test_a_write_that_fails_at_the_end_is_one_line_with_exit_4(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    """The checks pass, the work runs, then the disk is full: one line naming the file, exit 4
    (the machine's trouble), and no run folder (it is written atomically)."""
    import errno

    import polishbot.report.run_folder as rf
    import polishbot.sim.job as job

    monkeypatch.setattr(job, "run_job", lambda *a, **k: _FakeResult())

    def full(out: Path, result: Any) -> Path:
        raise OSError(errno.ENOSPC, "No space left on device", str(out))

    monkeypatch.setattr(rf, "write_run_folder", full)
    code = main(["simulate", "--out", str(tmp_path / "run")])
    lines = [ln for ln in capsys.readouterr().err.splitlines() if ln.startswith("polishbot: error")]
    assert code == 4
    assert lines == [f"polishbot: error: {tmp_path / 'run'}: No space left on device"]
    assert not (tmp_path / "run").exists()


class _FakeResult:
    def __init__(self) -> None:
        self.metrics: dict[str, Any] = {"cycle_time_s": 1.0, "feeds_used_m_s": [0.05, 0.075, 0.05]}
        self.plan = None
