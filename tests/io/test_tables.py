"""Time series tables as CSV and Parquet: the numbers back exactly, a CSV written in parts on
threads the same bytes as in one, and nothing left behind by a write that fails."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from polishbot.io import tables
from polishbot.io.tables import read_table_csv, write_table_csv, write_table_parquet


def _table(n: int) -> dict[str, np.ndarray]:
    rng = np.random.default_rng(n)
    return {
        "t_s": np.arange(n) * 1e-3,
        "force_N": rng.normal(20.0, 3.0, n) * 10.0 ** rng.integers(-12, 12, n),
        "mode": np.array(["pid", "hold", "bang-bang"])[rng.integers(0, 3, n)],
        "flag": rng.integers(0, 2, n).astype(np.float64),
    }


def test_a_csv_in_parts_is_the_csv_in_one_and_reads_back_exactly(tmp_path: Path) -> None:
    table = _table(1003)
    whole = write_table_csv(tmp_path / "whole.csv", table, ["one", "two"], part_rows=10**9)
    parts = write_table_csv(tmp_path / "parts.csv", table, ["one", "two"], part_rows=7)
    assert whole.read_bytes() == parts.read_bytes()
    assert whole.read_text().startswith("# one\n# two\nt_s,force_N,mode,flag\n")
    back = read_table_csv(parts)
    for name, col in table.items():
        np.testing.assert_array_equal(back[name], col)


def test_a_failed_csv_leaves_no_file(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    import pyarrow.csv as pcsv

    real = pcsv.write_csv
    calls = []

    def fail_third(*args, **kwargs):  # type: ignore[no-untyped-def]
        calls.append(1)
        if len(calls) == 3:
            raise OSError("disk full")
        return real(*args, **kwargs)

    monkeypatch.setattr(pcsv, "write_csv", fail_third)
    with pytest.raises(OSError, match="disk full"):
        write_table_csv(tmp_path / "x.csv", _table(100), part_rows=10)
    assert list(tmp_path.iterdir()) == []


def test_parquet_keeps_the_numbers_and_the_metadata(tmp_path: Path) -> None:
    import pyarrow.parquet as pq

    table = _table(500)
    path = write_table_parquet(tmp_path / "t.parquet", table, {"seed": "4"})
    back = pq.read_table(path)
    assert back.schema.metadata[b"seed"] == b"4"
    for name, col in table.items():
        np.testing.assert_array_equal(back.column(name).to_numpy(), col)
    assert tables.CSV_PART_ROWS >= 10_000
