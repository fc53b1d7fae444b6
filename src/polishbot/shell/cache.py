"""The shell solutions' cache: one ``.npz`` per geometry, material and holding.

The folder is ``$POLISHBOT_SHELL_CACHE`` if set, else ``$XDG_CACHE_HOME/polishbot/shell``
(``~/.cache/polishbot/shell``). A key is the SHA-256 of every input of the solve and the method's
version, so a changed input or method solves afresh. A file is written whole (a temporary file
renamed over it), so a run stopped midway leaves none half written. A cache that cannot be
written is logged and skipped: the job goes on with the solution it has.
"""

from __future__ import annotations

import hashlib
import logging
import os
import tempfile
import zipfile
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

__all__ = ["folder", "key", "load", "store"]

Array = npt.NDArray[np.float64]
_log = logging.getLogger(__name__)


def folder() -> Path:
    """Return the cache's folder (not created)."""
    given = os.environ.get("POLISHBOT_SHELL_CACHE")
    if given:
        return Path(given)
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "polishbot" / "shell"


def key(*parts: Any) -> str:
    """Return the hex key of ``parts`` (arrays by their bytes, the rest by repr)."""
    h = hashlib.sha256()
    for p in parts:
        if isinstance(p, np.ndarray):
            a = np.ascontiguousarray(p, dtype=np.float64)
            h.update(str(a.shape).encode())
            h.update(a.tobytes())
        else:
            h.update(repr(p).encode())
        h.update(b"|")
    return h.hexdigest()[:32]


def load(k: str) -> dict[str, Array] | None:
    """Return the arrays stored under key ``k``, or None (none, or unreadable)."""
    path = folder() / f"{k}.npz"
    try:
        with np.load(path) as data:
            return {name: np.array(data[name]) for name in data.files}
    except FileNotFoundError:
        return None
    except (OSError, ValueError, zipfile.BadZipFile) as exc:
        _log.warning("the shell cache's %s is unreadable (%s): solving afresh", path, exc)
        return None


def store(k: str, arrays: dict[str, Array]) -> None:
    """Store ``arrays`` under key ``k``, atomically; log and skip if the folder is not writable."""
    target = folder()
    try:
        target.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=f".{k}.", suffix=".npz", dir=target)
        try:
            with os.fdopen(fd, "wb") as fh:
                np.savez(fh, **arrays)  # type: ignore[arg-type]
            os.replace(tmp, target / f"{k}.npz")
        except BaseException:
            Path(tmp).unlink(missing_ok=True)
            raise
    except OSError as exc:
        _log.warning("the shell cache's folder %s is not writable (%s): not cached", target, exc)
