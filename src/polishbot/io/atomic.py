"""Atomic file and folder output: a reader never sees a half-written file.

Each file or folder is written under a hidden temporary name beside its own and renamed into
place when complete (a rename within a folder is atomic). There is no forced sync (a rename is
what makes the output atomic; ``durable=True`` adds the syncs that make it survive a power loss)
and no change of the process's umask: a new file or folder gets the mode any would."""

from __future__ import annotations

import contextlib
import io
import os
import secrets
import shutil
import socket
import time
from collections.abc import Iterator
from pathlib import Path
from typing import BinaryIO

__all__ = [
    "atomic_directory",
    "check_output_location",
    "leftovers",
    "open_atomic",
    "write_bytes_atomic",
    "write_text_atomic",
]


def check_output_location(path: str | os.PathLike[str], option: str, folder: bool = False) -> None:
    """Raise :class:`~polishbot.errors.ParameterError` naming ``option`` unless ``path`` can be
    written: its nearest existing ancestor a writable folder, ``path`` itself not an existing file
    where a folder is wanted (``folder``) nor a folder where a file is. Called before any work."""
    from polishbot.errors import ParameterError

    target = Path(path)
    if target.exists() and folder and not target.is_dir():
        raise ParameterError(option, str(target), "is a file; a folder is wanted")
    if target.exists() and not folder and target.is_dir():
        raise ParameterError(option, str(target), "is a folder; a file is wanted")
    parent = target.parent
    while not parent.exists():
        parent = parent.parent
    if not parent.is_dir():
        raise ParameterError(option, str(target), f"cannot be created: {parent} is a file, not a folder")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise ParameterError(option, str(target), f"cannot be created: {parent} is not writable")


def write_bytes_atomic(path: str | os.PathLike[str], data: bytes) -> Path:
    """Write ``data`` to ``path`` through a temporary file in the same folder, then rename it."""
    with open_atomic(path) as fh:
        fh.write(data)
    return Path(path)


def _unique(target: Path, kind: str) -> Path:
    """Return a hidden name beside ``target`` for its temporary ``kind`` ("tmp", "partial"): the
    host and process that write it, and a random part."""
    return target.with_name(f".{target.name}.{kind}-{_OWNER}-{secrets.token_hex(4)}")


#: This process, as the temporary names give it: ``<host>_<pid>`` (the host's dots kept).
_OWNER = f"{socket.gethostname().replace('-', '_')}_{os.getpid()}"


def _owner_alive(name: str) -> bool | None:
    """Return whether the process that named a temporary ``name`` still runs (None: it ran on
    another host, or the name is not one of ours)."""
    try:
        owner = name.rsplit("-", 2)[1]
        host, pid = owner.rsplit("_", 1)
        number = int(pid)
    except (IndexError, ValueError):
        return None
    if host != socket.gethostname().replace("-", "_"):
        return None
    if number == os.getpid():
        return True
    try:
        os.kill(number, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # another user's process
        return True
    return True


@contextlib.contextmanager
def open_atomic(path: str | os.PathLike[str], durable: bool = False) -> Iterator[BinaryIO]:
    """Yield a binary file that becomes ``path`` (renamed into place) only if the block succeeds;
    on any exception no file named ``path`` appears and the temporary one is gone. It has the
    mode a new file gets (0o666 less the umask). ``durable``: synced to the disk before the
    rename, and the rename's folder after it, so that it survives a power loss (slower)."""
    target = Path(path)
    target.parent.mkdir(parents=True, exist_ok=True)
    tmp = _unique(target, "tmp")
    fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_CLOEXEC", 0), 0o666)
    try:
        with io.BufferedWriter(io.FileIO(fd, "wb"), buffer_size=1 << 20) as fh:
            yield fh
            if durable:
                fh.flush()
                os.fsync(fh.fileno())
        os.replace(tmp, target)
        if durable:
            _sync_folder(target.parent)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise


def _sync_folder(folder: Path) -> None:
    """Sync a folder's entries (a rename in it) to the disk, where the system allows it."""
    try:
        fd = os.open(folder, os.O_RDONLY)
    except OSError:
        return
    try:
        with contextlib.suppress(OSError):
            os.fsync(fd)
    finally:
        os.close(fd)


def write_text_atomic(path: str | os.PathLike[str], text: str) -> Path:
    """Write ``text`` (UTF-8) to ``path`` atomically; see :func:`write_bytes_atomic`."""
    return write_bytes_atomic(path, text.encode("utf-8"))


@contextlib.contextmanager
def atomic_directory(path: str | os.PathLike[str], overwrite: bool = False) -> Iterator[Path]:
    """Yield a temporary folder beside ``path`` that becomes ``path`` only if the block succeeds.

    On any exception (also the CLI's SIGTERM and SIGINT, raised as exceptions) no folder named
    ``path`` is left behind: the temporary one is removed. After a hard kill it stays, hidden as
    ``.name.partial-<host>_<pid>-*``, until :func:`leftovers` finds it. With ``overwrite``, an
    existing folder at ``path`` is replaced. An :class:`OSError` that names no file (a full disk
    met by a writer that does not say where) is raised again naming ``path``.
    """
    target = Path(path)
    target.parent.mkdir(parents=True, exist_ok=True)
    tmp = _unique(target, "partial")
    tmp.mkdir(0o777)  # (the umask applies, as to any new folder)
    try:
        yield tmp
        if target.exists():
            if not overwrite:
                raise FileExistsError(f"{target} exists")
            old = _unique(target, "old")
            os.replace(target, old)
            os.replace(tmp, target)
            shutil.rmtree(old, ignore_errors=True)
        else:
            os.replace(tmp, target)
    except OSError as exc:
        _remove_tree(tmp)
        if exc.errno is not None and exc.filename is None:  # a writer that did not say where
            raise type(exc)(exc.errno, exc.strerror or str(exc), str(target)) from exc
        raise
    except BaseException:
        _remove_tree(tmp)
        raise


def _remove_tree(folder: Path, patience: float = 5.0) -> None:
    """Remove ``folder``, again while a writer that has not stopped yet (a thread the signal
    did not reach, finishing its file) puts something back in it, for up to ``patience`` s."""
    deadline = time.monotonic() + patience
    while True:
        shutil.rmtree(folder, ignore_errors=True)
        if not folder.exists() or time.monotonic() > deadline:
            return
        time.sleep(0.01)


def leftovers(folder: str | os.PathLike[str], remove: bool = True) -> list[str]:
    """Find the temporary files and folders a killed run left in ``folder`` (``.*.partial-*``,
    ``.*.tmp-*``, ``.*.old-*``); remove those whose process, on this host, no longer runs (with
    ``remove``); return a sentence for each found."""
    notes: list[str] = []
    try:
        entries = sorted(Path(folder).iterdir())
    except OSError:
        return notes
    for entry in entries:
        name = entry.name
        if not (name.startswith(".") and any(f".{k}-" in name for k in ("partial", "tmp", "old"))):
            continue
        alive = _owner_alive(name)
        if alive is True:
            continue  # being written now
        if alive is False and remove:
            if entry.is_dir() and not entry.is_symlink():
                shutil.rmtree(entry, ignore_errors=True)
            else:
                with contextlib.suppress(OSError):
                    entry.unlink()
            notes.append(f"removed {entry}, left by a run that was killed")
        else:
            where = "on another host" if alive is None else "that was killed"
            notes.append(f"{entry} was left by a run {where}; remove it if no run writes it")
    return notes
