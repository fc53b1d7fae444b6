"""Atomic output (polishbot.io.atomic): a file or folder appears whole or not at all, with the
mode any new one gets, without forced syncs (unless durable) or umask changes; what a killed run
leaves is found, and removed once its process is gone."""

from __future__ import annotations

import os
import socket
import subprocess
import sys
from pathlib import Path

import pytest

from polishbot.io import atomic


def test_a_file_is_renamed_into_place_whole_and_a_failed_one_leaves_nothing(tmp_path: Path) -> None:
    target = tmp_path / "out.bin"
    with atomic.open_atomic(target) as fh:
        fh.write(b"x" * 100_000)
        assert not target.exists() and len(list(tmp_path.iterdir())) == 1  # (the temporary)
    assert target.read_bytes() == b"x" * 100_000
    with pytest.raises(RuntimeError), atomic.open_atomic(target) as fh:
        fh.write(b"y" * 10)
        raise RuntimeError("stopped")
    assert list(tmp_path.iterdir()) == [target] and target.read_bytes() == b"x" * 100_000


def _umask_now() -> int:
    """The umask, read in a child process (reading it here would change it for a moment)."""
    out = subprocess.run(
        [sys.executable, "-c", "import os; m = os.umask(0); print(m)"], capture_output=True, text=True
    )
    return int(out.stdout)


def test_modes_are_a_new_files_and_the_umask_is_never_touched(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    mask = _umask_now()

    def refuse(_: int) -> int:
        raise AssertionError("the process's umask was changed")

    monkeypatch.setattr(os, "umask", refuse)
    atomic.write_text_atomic(tmp_path / "a.txt", "a")
    with atomic.atomic_directory(tmp_path / "run") as tmp:
        (tmp / "f").write_text("f")
    assert (tmp_path / "a.txt").stat().st_mode & 0o777 == 0o666 & ~mask
    assert (tmp_path / "run").stat().st_mode & 0o777 == 0o777 & ~mask


def test_syncs_only_when_durable(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    calls: list[int] = []
    real = os.fsync
    monkeypatch.setattr(os, "fsync", lambda fd: (calls.append(fd), real(fd))[1])
    monkeypatch.setattr(os, "fdatasync", lambda fd: calls.append(fd), raising=False)
    with atomic.open_atomic(tmp_path / "fast.bin") as fh:
        fh.write(b"z" * (3 << 20))
    assert calls == []
    with atomic.open_atomic(tmp_path / "safe.bin", durable=True) as fh:
        fh.write(b"z" * 10)
    assert len(calls) == 2  # the file, then its folder's entry
    assert (tmp_path / "safe.bin").read_bytes() == b"z" * 10


def test_a_failed_folder_leaves_nothing_and_an_existing_one_is_kept_unless_overwritten(
    tmp_path: Path,
) -> None:
    target = tmp_path / "run"
    with pytest.raises(KeyboardInterrupt), atomic.atomic_directory(target) as tmp:
        (tmp / "half").write_text("half")
        raise KeyboardInterrupt
    assert list(tmp_path.iterdir()) == []
    with atomic.atomic_directory(target) as tmp:
        (tmp / "one").write_text("1")
    with pytest.raises(FileExistsError), atomic.atomic_directory(target) as tmp:
        (tmp / "two").write_text("2")
    assert sorted(p.name for p in target.iterdir()) == ["one"]
    with atomic.atomic_directory(target, overwrite=True) as tmp:
        (tmp / "two").write_text("2")
    assert sorted(p.name for p in target.iterdir()) == ["two"]
    assert list(tmp_path.iterdir()) == [target]


def _dead_pid() -> int:
    proc = subprocess.Popen([sys.executable, "-c", "pass"])
    proc.wait()
    return proc.pid


def test_leftovers_of_a_dead_process_are_removed_of_a_live_one_kept_of_another_host_reported(
    tmp_path: Path,
) -> None:
    host = socket.gethostname().replace("-", "_")
    dead = tmp_path / f".run.partial-{host}_{_dead_pid()}-00ff00ff"
    dead.mkdir()
    (dead / "timeseries.csv").write_text("half")
    dead_file = tmp_path / f".summary.json.tmp-{host}_{_dead_pid()}-0a0b0c0d"
    dead_file.write_text("{")
    mine = tmp_path / f".other.partial-{host}_{os.getpid()}-12345678"
    mine.mkdir()
    away = tmp_path / ".run2.partial-someone_else_1-deadbeef"
    away.mkdir()
    kept = tmp_path / ".hidden"
    kept.mkdir()
    notes = atomic.leftovers(tmp_path)
    assert not dead.exists() and not dead_file.exists()
    assert mine.exists() and away.exists() and kept.exists()
    assert len(notes) == 3
    assert any(str(dead) in n and "removed" in n for n in notes)
    assert any(str(away) in n and "another host" in n for n in notes)
    # Reported only, without ``remove``.
    again = tmp_path / f".run.partial-{host}_{_dead_pid()}-00000001"
    again.mkdir()
    assert any("was killed" in n for n in atomic.leftovers(tmp_path, remove=False)) and again.exists()


def test_a_full_disk_met_by_a_writer_that_names_no_file_is_named_by_the_folder(tmp_path: Path) -> None:
    """pyarrow, or a writer thread, raises ENOSPC without a file name: the folder's path is put
    on it (the CLI's one line names it, exit 4), and nothing is left."""
    import errno

    target = tmp_path / "run"
    with pytest.raises(OSError) as err, atomic.atomic_directory(target) as tmp:
        (tmp / "a.txt").write_text("x")
        raise OSError(errno.ENOSPC, "No space left on device")
    assert err.value.errno == errno.ENOSPC and err.value.filename == str(target)
    assert not target.exists() and list(tmp_path.iterdir()) == []


def test_a_full_tmpfs_exits_4_naming_the_folder_and_leaves_nothing(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """The issue's check on a real 1 MiB tmpfs, where this machine lets a test mount one."""
    from polishbot.cli.main import main

    tiny = tmp_path / "tiny"
    tiny.mkdir()
    mount = ["mount", "-t", "tmpfs", "-o", "size=1m", "tmpfs", str(tiny)]
    if subprocess.run(mount, capture_output=True, check=False).returncode:
        pytest.skip("cannot mount a tmpfs here")
    try:
        assert main(["simulate", "--out", str(tiny / "run")]) == 4
        lines = capsys.readouterr().err.strip().splitlines()
        assert lines[-1] == f"polishbot: error: {tiny / 'run'}: No space left on device"
        assert list(tiny.iterdir()) == []
    finally:
        subprocess.run(["umount", str(tiny)], check=False)
