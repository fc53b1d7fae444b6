"""The second process that compiles the estimator's kernels, started before a command checks its
input (private; see :mod:`polishbot.sim.warmup`).

At a fresh install's first run, ``polishbot simulate`` spends seconds checking its input and
importing its modules before the kernels compile, and the second process (the helper) spends
seconds importing its own before it compiles. Started first, the helper imports while the
command checks, then waits: :meth:`EarlyHelper.go` lets it compile, and :meth:`EarlyHelper.stop`
(bad input, or no compiled kernel wanted) ends it before it compiles anything, so nothing is
written. It is started only where numba's cache seems to lack the estimator's refit
(:func:`likely_cached`, a look for its index file that imports nothing); the helper checks the
cache itself at the go, and :func:`polishbot.sim.warmup.warm` compiles whatever is still
missing, so a wrong guess costs time, never a kernel.

This module imports neither numpy nor numba.
"""

from __future__ import annotations

import hashlib
import os
import subprocess
import sys
from pathlib import Path

__all__ = ["EarlyHelper", "likely_cached", "spawn_helper", "start_early"]

#: The helper: its imports, then, at a "go" line on stdin, the estimator's kernels compiled if
#: numba has not cached them (anything else, or the end of stdin, ends it at once).
HELPER = (
    "import sys\n"
    "from polishbot.sim import warmup\n"
    "if sys.stdin.readline().strip() == 'go' and not warmup.cached(warmup._dispatchers()[1]):\n"
    "    warmup.warm_refit()\n"
    "    warmup.warm_estimator()\n"
)

#: The index file numba writes for the estimator's refit (``<module>.<function>-<line>...``).
_INDEX_GLOB = "_fit_kernel.refit_window_kernel-*.nbi"


def spawn_helper() -> subprocess.Popen[bytes]:
    """Start the helper (:data:`HELPER`); it waits for a line on its stdin."""
    quiet = subprocess.DEVNULL
    return subprocess.Popen([sys.executable, "-c", HELPER], stdin=subprocess.PIPE, stdout=quiet, stderr=quiet)


def _cache_folders() -> list[Path]:
    """Return where numba keeps the cache of the sensing kernels' source folder
    (numba.core.caching's locators): under NUMBA_CACHE_DIR where it is set, else beside the
    source or, where that is not writable, in the user's cache folder."""
    source = os.path.join(os.path.dirname(os.path.abspath(__file__)), "sensing")
    sub = "_".join([os.path.basename(source), hashlib.sha1(source.encode()).hexdigest()])
    if os.environ.get("NUMBA_CACHE_DIR"):
        return [Path(os.environ["NUMBA_CACHE_DIR"]) / sub]
    folders = [Path(source) / "__pycache__"]
    xdg = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    folders += [Path(xdg) / "numba" / sub, Path.home() / "Library" / "Caches" / "numba" / sub]
    return folders


def likely_cached() -> bool:
    """Return whether numba's cache seems to hold the estimator's refit (an index file of it in
    one of its folders); a guess: the helper and :func:`~polishbot.sim.warmup.warm` check."""
    return any(next(folder.glob(_INDEX_GLOB), None) is not None for folder in _cache_folders())


class EarlyHelper:
    """A helper started before the input is checked, waiting for :meth:`go` or :meth:`stop`."""

    def __init__(self, process: subprocess.Popen[bytes]) -> None:
        self.process = process

    def go(self) -> subprocess.Popen[bytes]:
        """Let the helper compile; return its process (for :func:`~polishbot.sim.warmup.warm`
        to wait for)."""
        stdin = self.process.stdin
        if stdin is not None and not stdin.closed:
            try:
                stdin.write(b"go\n")
                stdin.close()
            except OSError:  # it ended already: warm() compiles what it did not
                pass
        return self.process

    def stop(self) -> None:
        """End the helper if it is still running (before its go: it has compiled nothing)."""
        if self.process.poll() is None:
            self.process.kill()
        self.process.wait()
        if self.process.stdin is not None:
            self.process.stdin.close()


def start_early(parallel: bool = True) -> EarlyHelper | None:
    """Start the helper if the machine has two cores or more, ``parallel``, and the refit seems
    not cached; return it (None if not started)."""
    if not parallel or (os.cpu_count() or 1) < 2 or likely_cached():
        return None
    return EarlyHelper(spawn_helper())
