"""Atomic file and folder output: a reader never sees a half-written file."""

from __future__ import annotations

import contextlib
import io
import os
import shutil
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import Any, BinaryIO

__all__ = [
    "atomic_directory",
    "check_output_location",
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


#: Bytes a file is written in between two of :class:`_DropBehind`'s syncs.
DROP_BEHIND_BYTES = 64 * 2**20


class _DropBehind(io.BufferedWriter):
    """A buffered file that, every :data:`DROP_BEHIND_BYTES` written, syncs what it wrote and
    tells the kernel it will not read it again (``POSIX_FADV_DONTNEED``), so that the page cache
    recycles the same pages for the rest of the file instead of taking fresh memory for all of
    it (as ``dd oflag=nocache`` does). On this machine's virtual memory each fresh page costs a
    fault to the host: writing 760 MB took 4–6 s of system time at worst, and 0.3–0.4 s with
    this. Where the calls do not exist (not Linux), a plain buffered file."""

    def __init__(self, raw: io.FileIO) -> None:
        super().__init__(raw, buffer_size=1 << 20)
        self._synced = 0
        self._written = 0

    def write(self, data: Any) -> int:
        n = super().write(data)
        self._written += n
        if self._written - self._synced >= DROP_BEHIND_BYTES and _CAN_DROP:
            self.flush()
            fd = self.fileno()
            os.fdatasync(fd)
            os.posix_fadvise(fd, self._synced, self._written - self._synced, os.POSIX_FADV_DONTNEED)
            self._synced = self._written
        return n


_CAN_DROP = hasattr(os, "posix_fadvise") and hasattr(os, "fdatasync")


@contextlib.contextmanager
def open_atomic(path: str | os.PathLike[str]) -> Iterator[BinaryIO]:
    """Yield a binary file that becomes ``path`` (synced, then renamed) only if the block
    succeeds; on any exception no file named ``path`` appears and the temporary one is gone.
    A large file is synced as it is written, its pages left to the page cache to reuse
    (:class:`_DropBehind`)."""
    target = Path(path)
    target.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=target.parent)
    try:
        with _DropBehind(io.FileIO(fd, "wb")) as fh:
            yield fh
            fh.flush()
            os.fsync(fh.fileno())
        os.chmod(tmp, 0o666 & ~_umask())  # mkstemp makes it private; give it the usual mode
        os.replace(tmp, target)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise


def _umask() -> int:
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def write_text_atomic(path: str | os.PathLike[str], text: str) -> Path:
    """Write ``text`` (UTF-8) to ``path`` atomically; see :func:`write_bytes_atomic`."""
    return write_bytes_atomic(path, text.encode("utf-8"))


@contextlib.contextmanager
def atomic_directory(path: str | os.PathLike[str], overwrite: bool = False) -> Iterator[Path]:
    """Yield a temporary folder beside ``path`` that becomes ``path`` only if the block succeeds.

    On any exception (or a kill before the rename) no folder named ``path`` is left behind:
    the temporary one is removed, or, after a hard kill, stays hidden as ``.name.partial-*``.
    With ``overwrite``, an existing folder at ``path`` is replaced.
    """
    target = Path(path)
    target.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{target.name}.partial-", dir=target.parent))
    os.chmod(tmp, 0o777 & ~_umask())
    try:
        yield tmp
        if target.exists():
            if not overwrite:
                raise FileExistsError(f"{target} exists")
            old = target.with_name(f".{target.name}.old-{os.getpid()}")
            os.replace(target, old)
            os.replace(tmp, target)
            shutil.rmtree(old, ignore_errors=True)
        else:
            os.replace(tmp, target)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
