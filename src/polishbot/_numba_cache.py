"""numba's cache folder, named by the sources the kernels compile from (imported before numba).

numba caches a compiled kernel beside its source and checks only that source file when it loads
it again: a kernel whose callee, in another file, has changed since would run the old callee.
So polishbot points numba's cache (``NUMBA_CACHE_DIR``, numba's public setting, read when numba
is imported) at a folder named by a key of every source that can end up in a kernel: the
package's own modules (their paths, sizes and modification times, as numba itself keys a file),
those of the installed plugins (the ``polishbot.*`` entry points' distributions), and the
versions of Python, numba and numpy. An edit anywhere gives a new key, so the next run compiles
afresh; a folder no longer in use is removed once four newer ones exist.

The folder is ``<base>/polishbot-<key>``, ``<base>`` the ``NUMBA_CACHE_DIR`` the user set, else
``$XDG_CACHE_HOME/polishbot`` (``~/.cache/polishbot``). Where numba was imported before
polishbot, its cache folder is already fixed: the kernels are then cached where numba chose, as
numba's own rules say (and may be stale after an edit of polishbot's sources).
"""

from __future__ import annotations

import hashlib
import os
import re
import shutil
import sys
from importlib import metadata
from pathlib import Path

__all__ = ["ENTRY_POINT_GROUPS", "configure", "source_key"]

#: The entry-point groups through which installed packages add plugins (:mod:`polishbot.plugins`).
ENTRY_POINT_GROUPS = ("polishbot.controllers", "polishbot.limits", "polishbot.contact_laws")
_FOLDER = re.compile(r"^polishbot-[0-9a-f]{16}$")
#: Cache folders of older sources kept besides the one in use.
KEEP = 4


def _stat_key(h: hashlib._Hash, root: Path, files: list[Path]) -> None:
    for path in sorted(files):
        try:
            st = path.stat()
        except OSError:
            continue
        h.update(f"{path.relative_to(root).as_posix()}\0{st.st_size}\0{st.st_mtime_ns}\n".encode())


def _versions() -> str:
    out = [sys.version]
    for name in ("numba", "numpy", "llvmlite"):
        try:
            out.append(f"{name} {metadata.version(name)}")
        except metadata.PackageNotFoundError:
            out.append(f"{name} -")
    return "\n".join(out)


def source_key() -> str:
    """Return the key (16 hex digits) of the sources the kernels compile from."""
    h = hashlib.sha256(_versions().encode())
    package = Path(__file__).resolve().parent
    _stat_key(h, package, list(package.rglob("*.py")))
    seen: set[str] = set()
    for group in ENTRY_POINT_GROUPS:
        for ep in metadata.entry_points(group=group):
            dist = ep.dist
            if dist is None or dist.name in seen:
                continue
            seen.add(dist.name)
            h.update(f"{group}\0{dist.name}\0{dist.version}\n".encode())
            located = [Path(str(dist.locate_file(f))) for f in (dist.files or ()) if str(f).endswith(".py")]
            _stat_key(h, Path("/"), [p.resolve() for p in located])
    return h.hexdigest()[:16]


def _base() -> Path:
    given = os.environ.get("NUMBA_CACHE_DIR", "")
    if given:
        path = Path(given)
        return path.parent if _FOLDER.match(path.name) else path
    xdg = os.environ.get("XDG_CACHE_HOME", "")
    return (Path(xdg) if xdg else Path.home() / ".cache") / "polishbot"


def _prune(base: Path, current: Path) -> None:
    """Remove the oldest cache folders of other sources, keeping :data:`KEEP` of them."""
    try:
        others = [p for p in base.iterdir() if _FOLDER.match(p.name) and p != current and p.is_dir()]
    except OSError:
        return
    others.sort(key=lambda p: p.stat().st_mtime, reverse=True)
    for stale in others[KEEP:]:
        shutil.rmtree(stale, ignore_errors=True)


def configure() -> Path | None:
    """Point numba's cache at the folder of the current sources (before numba is imported);
    return it, or None where numba was imported already."""
    if "numba" in sys.modules:
        return None
    base = _base()
    folder = base / f"polishbot-{source_key()}"
    os.environ["NUMBA_CACHE_DIR"] = str(folder)
    if not folder.exists():
        _prune(base, folder)
    return folder
