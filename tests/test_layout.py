"""The layouts' declarations refuse what is not a declaration: a name that is not an
identifier, an unknown dtype, a length below one, a unit that is a sentence; every layout of the
package passes."""

from __future__ import annotations

import importlib
import pkgutil

import pytest
from numba import types

import polishbot
from polishbot.kernels import FunctionKind
from polishbot.layout import Field, layout, new, spec, unpack


@pytest.mark.parametrize(
    "unit",
    [
        "",
        "m",
        "m/s²",
        "N·m·s",
        "kg·m², N·m·s, N·m, 1/s², 1/s",
        "u/(e·s)",
        "N/(m·s), N·m/(rad·s)",
        "mm",
        "s^-1",
    ],
)
def test_units_made_of_units_are_taken(unit: str) -> None:
    assert Field("x", unit, "a slot").unit == unit


@pytest.mark.parametrize("unit", ["the clock: the last update's time", "m s", "N, per second", "x" * 25])
def test_a_unit_that_is_a_sentence_is_refused(unit: str) -> None:
    with pytest.raises(ValueError, match="is not a unit"):
        Field("x", unit, "a slot")


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"name": "1x"}, "identifier"),
        ({"name": "_x"}, "identifier"),
        ({"name": "class"}, "identifier"),
        ({"dtype": "f4"}, "dtype"),
        ({"length": 0}, "length"),
        ({"length": 2, "columns": (("a", "m"),)}, "columns"),
    ],
)
def test_a_field_refuses_a_bad_declaration(kwargs: dict[str, object], match: str) -> None:
    base: dict[str, object] = {"name": "x", "unit": "m", "doc": "a slot"}
    with pytest.raises(ValueError, match=match):
        Field(**{**base, **kwargs})  # type: ignore[arg-type]


def test_every_layout_of_the_package_is_declared_in_units() -> None:
    """Importing every module builds every layout (a bad unit refuses at import)."""
    names = [m.name for m in pkgutil.walk_packages(polishbot.__path__, "polishbot.")]
    for name in names:
        importlib.import_module(name)
    assert len(names) > 50


def test_slots_by_name_round_trip() -> None:
    L = layout("demo", Field("a", "m", "one"), Field("v", "m/s", "three", length=3))
    assert (L.a, L.v, spec(L).size) == (0, 1, 4)
    arr = new(L, a=2.0)
    assert unpack(L, arr)["a"] == 2.0


def test_a_function_kind_needs_a_name() -> None:
    sig = types.void(types.float64)
    assert FunctionKind("a kind", sig).name == "a kind"
    for bad in ("", sig, None):
        with pytest.raises(TypeError, match="name must be a non-empty string"):
            FunctionKind(bad, sig)  # type: ignore[arg-type]
