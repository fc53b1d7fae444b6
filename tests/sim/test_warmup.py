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
