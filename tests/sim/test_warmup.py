"""The kernels compiled before a job (polishbot.sim.warmup): after warm(), on an empty cache, a
new process runs the default job, a full coverage and an unknown wall's scan without compiling."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

JOBS = (
    "import polishbot\n"  # (first: numba's cache folder is chosen before numba is imported)
    "import sys\n"
    "from numba.core import event\n"
    "compiled = []\n"
    "class Listener(event.Listener):\n"
    "    def on_start(self, ev): compiled.append(ev.data['dispatcher'].py_func.__qualname__)\n"
    "    def on_end(self, ev): pass\n"
    "event.register('numba:compile', Listener())\n"
    "from polishbot.sim import warmup\n"
    "print(warmup.needed())\n"
    "if sys.argv[1] == 'warm':\n"
    "    warmup.warm(processes=2)\n"
    "    print(warmup.needed())\n"
    "    sys.exit()\n"
    "from polishbot.sim.coverage import run_coverage\n"
    "from polishbot.sim.job import run_job\n"
    "from polishbot.sim.job.scenario import Scenario, default_scenario_text, embedded_scenario_text\n"
    "s = Scenario.from_toml_text(default_scenario_text(), 'default')\n"
    "run_job(s)\n"
    "run_job(s.model_copy(update={'workpiece': s.workpiece.replace(drawing='unknown')}))\n"
    "c = Scenario.from_toml_text(embedded_scenario_text('full-coverage'), 'full')\n"
    "run_coverage(c.model_copy(update={'coverage': c.coverage.replace(passes=2)}), jobs=1)\n"
    "print(' '.join(sorted(set(compiled))) or 'none')\n"
)


@pytest.mark.slow
def test_warm_compiles_what_the_jobs_run_and_marks_the_sources_warm(tmp_path: Path) -> None:
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path)}

    def run(what: str) -> list[str]:
        out = subprocess.run([sys.executable, "-c", JOBS, what], env=env, capture_output=True, text=True)
        assert out.returncode == 0, out.stderr[-2000:]
        return out.stdout.split("\n")[:-1]

    assert run("warm") == ["True", "False"]
    (folder,) = tmp_path.iterdir()
    marker = json.loads((folder / "warm.json").read_text())
    assert marker["compiled_s"] > 0
    # A new process finds the sources warm, and its jobs compile nothing.
    assert run("jobs") == ["False", "none"]


def test_needed_is_unknown_where_numba_chose_the_folder(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Path
) -> None:
    from polishbot.sim import warmup

    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path / "someones"))
    assert warmup.marker() is None and not warmup.needed()
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path / "polishbot-0123456789abcdef"))
    assert warmup.needed()
    (tmp_path / "polishbot-0123456789abcdef").mkdir()
    (tmp_path / "polishbot-0123456789abcdef" / "warm.json").write_text("{}")
    assert not warmup.needed()
