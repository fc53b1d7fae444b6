"""Inputs that look odd but are right are taken, and what was done to them is said: a profile
listed from the far pole is reversed with a note, a spreadsheet's UTF-8 BOM is read, and a tuned
controller that diverged is null in the JSON, never NaN."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from polishbot.io import load_real_wall, read_profile_points

PROFILE = "x_mm,y_mm\n500,0\n600,250\n900,313\n1300,313\n1600,250\n1700,0\n"


def test_a_profile_from_the_far_pole_is_reversed_with_a_note(tmp_path: Path) -> None:
    f = tmp_path / "w.csv"
    head, *rows = PROFILE.strip().split("\n")
    f.write_text("\n".join([head, *reversed(rows)]) + "\n")
    wall, notes = load_real_wall(f)
    assert len(notes) == 1 and "far pole" in notes[0] and "w.csv" in notes[0]
    assert wall.point(0.0)[0] < wall.point(wall.length)[0]  # from the near pole
    assert np.allclose(wall.point(0.0), [0.5, 0.0], atol=1e-9)


def test_a_spreadsheets_byte_order_mark_is_read(tmp_path: Path) -> None:
    plain, bom = tmp_path / "a.csv", tmp_path / "b.csv"
    plain.write_text(PROFILE, encoding="utf-8")
    bom.write_text(PROFILE, encoding="utf-8-sig")
    assert bom.read_bytes().startswith(b"\xef\xbb\xbf")
    assert np.array_equal(read_profile_points(plain), read_profile_points(bom))


def test_tune_writes_null_for_a_non_finite_value() -> None:
    from polishbot.cli.tune_cmd import _finite

    doc = _finite({"a": math.nan, "b": [1.0, math.inf, {"c": -math.inf}], "d": 2})
    assert doc == {"a": None, "b": [1.0, None, {"c": None}], "d": 2}
    json.dumps(doc, allow_nan=False)
