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
    "from polishbot.sim.job.scenario import Scenario, default_scenario_text\n"
    "warm()\n"
    "run_job(Scenario.from_toml_text(default_scenario_text(), 'default'))\n"
    "print(' '.join(sorted(set(compiled))) or 'none')\n"
)


EARLY = (
    "from polishbot.sim.warmup import start_helper, warm\n"
    "helper = start_helper()\n"
    "import polishbot.report.run_folder, polishbot.sim.coverage\n"  # (what simulate imports meanwhile)
    "print(helper is not None)\n"
    "warm(helper=helper)\n"
    "print(helper.returncode)\n"
)


@pytest.mark.slow
def test_after_warm_the_default_job_compiles_nothing(tmp_path: Path) -> None:
    """The helper's kernels (the estimator's) and this process's (the loop's, which takes the
    estimator's as first-class functions) together are every kernel the job calls. The helper
    is started early, as ``polishbot simulate`` starts it, and warm() waits for it."""
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path)}
    out = subprocess.run([sys.executable, "-c", EARLY], env=env, capture_output=True, text=True, check=True)
    assert out.stdout.split() == ["True", "0"]
    out = subprocess.run([sys.executable, "-c", JOB], env=env, capture_output=True, text=True, check=True)
    assert out.stdout.split() == ["none"]


def test_no_helper_is_started_for_kernels_cached_or_on_one_process(monkeypatch: pytest.MonkeyPatch) -> None:
    from polishbot.sim import warmup

    monkeypatch.setattr(warmup, "cached", lambda dispatchers: True)
    assert warmup.start_helper() is None
    monkeypatch.setattr(warmup, "cached", lambda dispatchers: False)
    assert warmup.start_helper(parallel=False) is None
    monkeypatch.setattr(warmup.os, "cpu_count", lambda: 1)
    assert warmup.start_helper() is None


def test_the_early_helper_looks_where_numba_keeps_the_refit(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Path
) -> None:
    """likely_cached() finds numba's own cache folder of the refit (its locator's path), with
    and without NUMBA_CACHE_DIR; an index file there is what it looks for."""
    from polishbot import _early_compile
    from polishbot.sensing._fit_kernel import refit_window_kernel

    assert refit_window_kernel._cache._cache_path in {str(f) for f in _early_compile._cache_folders()}
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path))
    (folder,) = _early_compile._cache_folders()
    sub = refit_window_kernel._cache._impl.locator.get_suitable_cache_subpath(
        refit_window_kernel.py_func.__code__.co_filename
    )
    assert folder == tmp_path / sub
    assert not _early_compile.likely_cached()
    folder.mkdir()
    (folder / "_fit_kernel.refit_window_kernel-451.py311.nbi").write_bytes(b"")
    assert _early_compile.likely_cached()


@pytest.mark.parametrize("how", ["stop", "no go"])
def test_an_early_helper_not_let_go_compiles_nothing(
    how: str, monkeypatch: pytest.MonkeyPatch, tmp_path: Path
) -> None:
    """The helper started before the input is checked imports, then waits: stopped (bad input),
    or its stdin ended without a go (this process gone), it ends having compiled nothing."""
    from polishbot._early_compile import EarlyHelper, spawn_helper

    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path))
    helper = EarlyHelper(spawn_helper())
    if how == "stop":
        helper.stop()
    else:
        assert helper.process.stdin is not None
        helper.process.stdin.close()
        assert helper.process.wait(timeout=120) == 0
    assert helper.process.poll() is not None
    assert list(tmp_path.rglob("*.nbi")) == []
