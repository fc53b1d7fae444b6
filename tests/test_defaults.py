"""Every default of the configuration models equals its record (tests/data/defaults.json): a
default changes only on purpose, with its record (``python tools/defaults.py --write``)."""

from __future__ import annotations

import importlib.util
import json
import math
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent


def _tool() -> object:
    spec = importlib.util.spec_from_file_location("defaults_tool", ROOT / "tools" / "defaults.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _same(a: Any, b: Any) -> bool:
    """Equal, numbers to 1e-12 relative (a default computed by libm may differ in its last bit
    between machines)."""
    if isinstance(a, bool) or isinstance(b, bool) or not isinstance(a, int | float):
        if isinstance(a, dict) and isinstance(b, dict):
            return a.keys() == b.keys() and all(_same(a[k], b[k]) for k in a)
        if isinstance(a, list) and isinstance(b, list):
            return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b, strict=True))
        return type(a) is type(b) and bool(a == b)
    return isinstance(b, int | float) and math.isclose(a, b, rel_tol=1e-12, abs_tol=0.0)


def test_every_default_equals_its_record() -> None:
    record = json.loads((ROOT / "tests" / "data" / "defaults.json").read_text(encoding="utf-8"))
    now = _tool().defaults()  # type: ignore[attr-defined]
    assert sorted(now) == sorted(record), "models added or removed: python tools/defaults.py --write"
    for model, fields in record.items():
        for key, value in fields.items():
            assert _same(now[model][key], value), f"{model}.{key}: {now[model][key]!r}, recorded {value!r}"
    assert "polishbot.sensing.estimator.EstimatorConfig" in record


def test_a_changed_default_is_told_apart() -> None:
    assert _same({"a": [0.02, "x", True]}, {"a": [0.02 * (1 + 1e-14), "x", True]})
    assert not _same({"a": [0.02]}, {"a": [0.04]})
    assert not _same(True, 1) and not _same(0.0, None) and not _same([1.0], [1.0, 2.0])
