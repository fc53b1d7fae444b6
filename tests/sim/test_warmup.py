"""The kernels' first compilation before the job (polishbot.sim.warmup), on an empty cache."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

CHECK = (
    "from polishbot.sim.warmup import _dispatchers, cached, warm\n"
    "motion, sensing = _dispatchers()\n"
    "print(cached(motion), cached(sensing))\n"
    "warm()\n"
    "print(cached(motion), cached(sensing))\n"
)


@pytest.mark.slow
def test_warm_fills_an_empty_cache_that_the_next_process_finds(tmp_path: Path) -> None:
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path)}

    def run() -> list[str]:
        cmd = [sys.executable, "-c", CHECK]
        out = subprocess.run(cmd, env=env, capture_output=True, text=True, check=True)
        return out.stdout.split()

    assert run() == ["False", "False", "True", "True"]
    # A new process finds every kernel cached before any work, and warm() then does nothing.
    assert run() == ["True", "True", "True", "True"]


JOB = (
    "from numba.core import event\n"
    "compiled = []\n"
    "class Listener(event.Listener):\n"
    "    def on_start(self, ev): compiled.append(ev.data['dispatcher'].py_func.__qualname__)\n"
    "    def on_end(self, ev): pass\n"
    "event.register('numba:compile', Listener())\n"
    "from polishbot.sim.warmup import warm\n"
    "from polishbot.sim.job import run_job\n"
    "from polishbot.sim.scenario import Scenario, default_scenario_text\n"
    "warm()\n"
    "run_job(Scenario.from_toml_text(default_scenario_text(), 'default'))\n"
    "print(' '.join(sorted(set(compiled))) or 'none')\n"
)


@pytest.mark.slow
def test_after_warm_the_default_job_compiles_nothing(tmp_path: Path) -> None:
    """The helper's kernels (the estimator's) and this process's (the loop's, which takes the
    estimator's as first-class functions) together are every kernel the job calls."""
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path)}
    subprocess.run([sys.executable, "-c", CHECK], env=env, capture_output=True, check=True)
    out = subprocess.run([sys.executable, "-c", JOB], env=env, capture_output=True, text=True, check=True)
    assert out.stdout.split() == ["none"]
