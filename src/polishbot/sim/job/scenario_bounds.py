"""Each scenario key's bounds, from its model, for the scenario files' comments.

Every numeric key of :class:`~polishbot.sim.job.scenario.Scenario` has a lower and an upper bound
(``ge``/``gt``, ``le``/``lt``; a tuple's elements each have theirs). :func:`key_bounds` states
them as ``[lo, hi]`` (``(`` and ``)`` for open ends); :func:`annotate_bounds` writes them at the
end of each key's comment in a scenario file, so that the file a user starts from says what each
value may be (``python tools/scenario_bounds.py`` rewrites the embedded ones;
tests/sim/test_scenario_bounds.py checks that they are current).
"""

from __future__ import annotations

import re
import typing
from typing import Any

import annotated_types as at
from pydantic import BaseModel

from polishbot.sim.job.scenario import Scenario

__all__ = ["annotate_bounds", "key_bounds", "registered_sections"]

_KEY = re.compile(r"^(?P<key>[A-Za-z_][A-Za-z0-9_]*)\s*=\s*(?P<value>.*)$")
_SECTION = re.compile(r"^\[(?P<name>[A-Za-z0-9_.]+)\]")
#: A bounds token as written at a comment's end: "[0, 1]", "(0, 1e4]", "[-10, 10]".
_TOKEN = re.compile(r"\s*[\[(]-?[0-9.e+^-]+, -?[0-9.e+^-]+[\])]\s*$")


def _number(x: float) -> str:
    if x == 2.0**63:
        return "2^63"
    return f"{x:.6g}".replace("e+0", "e").replace("e+", "e").replace("e-0", "e-")


def _bounds_of(metadata: list[Any]) -> str | None:
    lo = hi = None
    for m in metadata:
        if isinstance(m, at.Ge):
            lo = f"[{_number(float(m.ge))}"  # type: ignore[arg-type]
        elif isinstance(m, at.Gt):
            lo = f"({_number(float(m.gt))}"  # type: ignore[arg-type]
        elif isinstance(m, at.Le):
            hi = f"{_number(float(m.le))}]"  # type: ignore[arg-type]
        elif isinstance(m, at.Lt):
            hi = f"{_number(float(m.lt))})"  # type: ignore[arg-type]
    return f"{lo}, {hi}" if lo and hi else None


def _element_bounds(annotation: Any) -> str | None:
    """Return the bounds of a tuple's (first) bounded element, or None."""
    for arg in typing.get_args(annotation):
        if typing.get_origin(arg) is typing.Annotated:
            info = typing.get_args(arg)[1]
            found = _bounds_of(list(getattr(info, "metadata", [])))
            if found:
                return found
        found = _element_bounds(arg)
        if found:
            return found
    return None


def registered_sections(model: type[BaseModel]) -> dict[str, type[BaseModel]]:
    """Return a model's sections that the registries add (a controller's keys under
    ``[control]``, a plugin limit's under ``[supervisor]``), by name."""
    sections = getattr(model, "sections", None)
    return dict(sections()) if callable(sections) else {}


def key_bounds(dotted: str) -> str | None:
    """Return the bounds of the scenario key ``dotted`` (e.g. ``"contact.stiffness"``) as
    ``"[lo, hi]"``, or None for a key that is not numeric (or not a key)."""
    model: type[BaseModel] = Scenario
    parts = dotted.split(".")
    for i, part in enumerate(parts):
        field = model.model_fields.get(part)
        registered = registered_sections(model).get(part)
        if registered is not None and i < len(parts) - 1:
            model = registered
            continue
        if field is None:
            return None
        ann = field.annotation
        nested = [a for a in (ann, *typing.get_args(ann)) if isinstance(a, type) and issubclass(a, BaseModel)]
        if i < len(parts) - 1:
            if not nested:
                return None
            model = nested[0]
            continue
        if nested:
            return None
        return _bounds_of(list(field.metadata)) or _element_bounds(ann)
    return None


def _split_comment(value: str) -> tuple[str, str | None]:
    """Return (the value, the comment after its '#' or None), a '#' inside quotes not counted."""
    quote = None
    for i, ch in enumerate(value):
        if quote:
            if ch == quote:
                quote = None
        elif ch in "\"'":
            quote = ch
        elif ch == "#":
            return value[:i], value[i + 1 :]
    return value, None


def annotate_bounds(text: str) -> str:
    """Return the scenario TOML ``text`` with each numeric key's bounds at its comment's end
    (replacing bounds written there before); other lines unchanged."""
    section = ""
    out = []
    for line in text.splitlines():
        m = _SECTION.match(line)
        if m:
            section = m.group("name") + "."
            out.append(line)
            continue
        k = _KEY.match(line)
        bounds = key_bounds(section + k.group("key")) if k else None
        if k is None or bounds is None:
            out.append(line)
            continue
        value, comment = _split_comment(k.group("value"))
        head = f"{k.group('key')} = {value.rstrip()}"
        pad = value[len(value.rstrip()) :] or " " * max(2, 32 - len(head))
        if comment is None:
            out.append(f"{head}{pad}# {bounds}")
            continue
        body = _TOKEN.sub("", comment).rstrip()
        out.append(f"{head}{pad}#{body} {bounds}" if body.strip() else f"{head}{pad}# {bounds}")
    return "\n".join(out) + ("\n" if text.endswith("\n") else "")
