"""Atomic output (polishbot.io.atomic): a file appears whole or not at all, and a large one is
synced as it is written, its pages dropped behind."""

from __future__ import annotations

import itertools
import os
from pathlib import Path

import pytest

from polishbot.io import atomic


def test_a_large_file_is_synced_and_dropped_behind_in_order_and_written_whole(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    if not atomic._CAN_DROP:
        pytest.skip("no posix_fadvise here")
    dropped: list[tuple[int, int]] = []
    real = os.posix_fadvise

    def record(fd: int, offset: int, length: int, advice: int) -> None:
        assert advice == os.POSIX_FADV_DONTNEED
        assert os.fstat(fd).st_size >= offset + length  # (written out before it is dropped)
        dropped.append((offset, length))
        real(fd, offset, length, advice)

    monkeypatch.setattr(atomic, "DROP_BEHIND_BYTES", 10_000)
    monkeypatch.setattr(atomic.os, "posix_fadvise", record)
    parts = [bytes([k % 251]) * (1000 + 337 * k) for k in range(40)]
    target = tmp_path / "big.bin"
    with atomic.open_atomic(target) as fh:
        for part in parts:
            assert fh.write(part) == len(part)
    assert target.read_bytes() == b"".join(parts)
    # The ranges dropped follow each other from the start, each at least the threshold.
    assert dropped and dropped[0][0] == 0
    for (o0, n0), (o1, _) in itertools.pairwise(dropped):
        assert o1 == o0 + n0 and n0 >= 10_000
    assert sum(n for _, n in dropped) > len(target.read_bytes()) - 10_000 - max(map(len, parts))


def test_a_failed_write_leaves_no_file_and_no_temporary(tmp_path: Path) -> None:
    target = tmp_path / "out.bin"
    with pytest.raises(RuntimeError), atomic.open_atomic(target) as fh:
        fh.write(b"x" * 100_000)
        raise RuntimeError("stopped")
    assert list(tmp_path.iterdir()) == []
