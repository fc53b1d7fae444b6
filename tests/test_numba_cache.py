"""polishbot._numba_cache: numba's cache folder named after every source a kernel compiles from,
so that an edit of a callee in another file is compiled, never served stale from the cache."""

from __future__ import annotations

import math
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

import polishbot

# The paper's example loop, compiled: `closed_loop` (control/example.py) calls the plant's
# `difference_output` (control/plant.py) and PID's update (control/pid.py). It prints the mean
# error and the kernels numba compiled in this process (numba's event API).
RUN = (
    "import os, polishbot\n"  # (first: numba's cache folder is chosen before numba is imported)
    "from numba.core import event\n"
    "compiled = []\n"
    "class Listener(event.Listener):\n"
    "    def on_start(self, ev): compiled.append(ev.data['dispatcher'].py_func.__qualname__)\n"
    "    def on_end(self, ev): pass\n"
    "event.register('numba:compile', Listener())\n"
    "from polishbot.control.example import paper_controllers, paper_plant, reference_signal, run_loop\n"
    "r = run_loop(paper_controllers()['pid'], paper_plant(), reference_signal('step', 10.0), compiled=True)\n"
    "print(repr(r.mae))\n"
    "print(os.path.basename(os.environ['NUMBA_CACHE_DIR']))\n"
    "print(' '.join(sorted(set(compiled))) or 'none')\n"
)


def _copy(tmp: Path) -> Path:
    """Return the folder holding a copy of the package (without its caches)."""
    root = tmp / "pkg"
    shutil.copytree(
        Path(polishbot.__file__).parent, root / "polishbot", ignore=shutil.ignore_patterns("__pycache__")
    )
    return root


def _run(root: Path, cache: Path) -> tuple[float, str, set[str]]:
    env = {**os.environ, "PYTHONPATH": str(root), "NUMBA_CACHE_DIR": str(cache)}
    out = subprocess.run([sys.executable, "-c", RUN], env=env, capture_output=True, text=True, check=True)
    mae, folder, compiled = out.stdout.split("\n")[:3]
    return float(mae), folder, set(compiled.split())


@pytest.mark.slow
def test_an_edited_callee_in_another_file_is_compiled_at_the_next_run(tmp_path: Path) -> None:
    root, cache = _copy(tmp_path), tmp_path / "cache"
    mae, folder, compiled = _run(root, cache)
    assert "closed_loop" in compiled and folder.startswith("polishbot-")
    # Unchanged sources: the same folder, every kernel loaded from numba's cache.
    assert _run(root, cache) == (mae, folder, {"none"})
    # The plant's output, one file away from the loop, now halved: a new folder, compiled anew.
    plant = root / "polishbot" / "control" / "plant.py"
    text = plant.read_text()
    body = text[text.index("def difference_output") :]
    ret = body[body.index("    return ") :].split("\n", 1)[0]
    plant.write_text(text.replace(ret, ret.replace("return ", "return 0.5 * (") + ")", 1))
    edited, new_folder, recompiled = _run(root, cache)
    assert new_folder != folder and "closed_loop" in recompiled
    assert math.isfinite(edited) and edited != mae
    # The interpreter runs the edited source too: the compiled result is the edit's.
    env = {**os.environ, "PYTHONPATH": str(root), "NUMBA_CACHE_DIR": str(cache)}
    interp = subprocess.run(
        [sys.executable, "-c", RUN.replace("compiled=True", "compiled=False")],
        env=env, capture_output=True, text=True, check=True,
    )  # fmt: skip
    assert float(interp.stdout.split()[0]) == pytest.approx(edited, rel=1e-12)


def test_the_key_follows_the_sources_and_the_folder_is_under_the_base(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    from polishbot import _numba_cache

    key = _numba_cache.source_key()
    assert len(key) == 16 and int(key, 16) >= 0
    assert _numba_cache.source_key() == key  # nothing changed: the same key
    # A base the user gave is kept; a polishbot folder given (a child process's) is its base's.
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path))
    assert _numba_cache._base() == tmp_path
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path / f"polishbot-{key}"))
    assert _numba_cache._base() == tmp_path
    monkeypatch.delenv("NUMBA_CACHE_DIR")
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    assert _numba_cache._base() == tmp_path / "xdg" / "polishbot"


def test_old_folders_are_pruned_beyond_the_newest_few(tmp_path: Path) -> None:
    from polishbot import _numba_cache

    folders = []
    for i in range(7):
        f = tmp_path / f"polishbot-{i:016x}"
        f.mkdir()
        os.utime(f, (1000 + i, 1000 + i))
        folders.append(f)
    other = tmp_path / "not-ours"
    other.mkdir()
    current = tmp_path / f"polishbot-{99:016x}"
    _numba_cache._prune(tmp_path, current)
    left = sorted(p.name for p in tmp_path.iterdir())
    assert left == sorted([f.name for f in folders[-_numba_cache.KEEP :]] + ["not-ours"])
