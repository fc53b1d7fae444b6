"""Every numeric value of a scenario has a physical lower and upper bound, and the embedded
scenario files state each one at the end of its key's comment."""

from __future__ import annotations

import typing
from typing import Any

import annotated_types as at
import pytest
from pydantic import BaseModel

from polishbot.errors import ParameterError
from polishbot.sim.job.scenario import EMBEDDED, Scenario, embedded_scenario_text
from polishbot.sim.job.scenario_bounds import annotate_bounds, key_bounds, registered_sections

#: Numeric keys bounded by a validator rather than by their type (each tested below).
BY_VALIDATOR = {"robot.d1_range", "robot.theta2_range", "robot.theta3_range", "simulation.substeps"}


def _bounded(metadata: list[Any]) -> bool:
    return any(isinstance(m, at.Ge | at.Gt) for m in metadata) and any(
        isinstance(m, at.Le | at.Lt) for m in metadata
    )


def _numeric(ann: Any) -> bool:
    """Return whether an annotation holds a float or an int (bool aside), at any depth."""
    if ann in (float, int):
        return True
    return any(_numeric(a) for a in typing.get_args(ann) if a is not bool)


def _numeric_leaves(model: type[BaseModel], prefix: str = "") -> list[tuple[str, Any, list[Any]]]:
    out = []
    for name, field in model.model_fields.items():
        ann = field.annotation
        nested = [a for a in (ann, *typing.get_args(ann)) if isinstance(a, type) and issubclass(a, BaseModel)]
        if nested:
            out.extend(_numeric_leaves(nested[0], f"{prefix}{name}."))
        elif _numeric(ann) and name != "settings":
            out.append((f"{prefix}{name}", ann, list(field.metadata)))
    for name, sub in registered_sections(model).items():  # a registered controller's or limit's keys
        out.extend(_numeric_leaves(sub, f"{prefix}{name}."))
    return out


def _elements_bounded(ann: Any) -> bool:
    """Return whether every float or int inside a tuple annotation carries both bounds."""
    ok = True
    for arg in typing.get_args(ann):
        if typing.get_origin(arg) is typing.Annotated:
            ok &= _bounded(list(getattr(typing.get_args(arg)[1], "metadata", [])))
        elif arg in (int, float):
            ok = False
        elif typing.get_args(arg):
            ok &= _elements_bounded(arg)
    return ok


LEAVES = _numeric_leaves(Scenario)


def test_the_walk_finds_the_keys() -> None:
    names = {n for n, _, _ in LEAVES}
    assert {
        "contact.stiffness",
        "control.hsic.e_thresholds_N",
        "sensing.estimator.bandwidth",
        "seed",
    } <= names
    assert len(names) > 150


@pytest.mark.parametrize(("key", "ann", "meta"), LEAVES, ids=[n for n, _, _ in LEAVES])
def test_every_numeric_key_has_both_bounds(key: str, ann: Any, meta: list[Any]) -> None:
    if key in BY_VALIDATOR:
        return
    if typing.get_origin(ann) is tuple or any(typing.get_origin(a) is tuple for a in typing.get_args(ann)):
        assert _elements_bounded(ann), key
    else:
        assert _bounded(meta), key


@pytest.mark.parametrize(
    ("toml", "needle"),
    [
        ("[robot]\nd1_range = [0.0, 1e6]\n", "robot.d1_range"),
        ("[robot]\ntheta2_range = [-100.0, 1.0]\n", "robot.theta2_range"),
        ("[simulation]\nsubsteps = 65\n", "simulation.substeps"),
    ],
)
def test_the_keys_bounded_by_a_validator_are_bounded(toml: str, needle: str) -> None:
    with pytest.raises(ParameterError, match=needle):
        Scenario.from_toml_text(toml)


@pytest.mark.parametrize("name", sorted(EMBEDDED))
def test_the_embedded_scenarios_state_every_bound(name: str) -> None:
    text = embedded_scenario_text(name)
    assert annotate_bounds(text) == text, "run python tools/scenario_bounds.py"
    section, seen = "", 0
    for line in text.splitlines():
        if line.startswith("["):
            section = line.split("]")[0][1:] + "."
        elif "=" in line and not line.startswith("#"):
            key = section + line.split("=")[0].strip()
            bounds = key_bounds(key)
            if bounds is not None:
                assert line.rstrip().endswith(bounds), line
                seen += 1
    assert seen > 80


def test_bounds_are_written_as_intervals() -> None:
    assert key_bounds("contact.stiffness") == "[1000, 1e7]"
    assert key_bounds("seed") == "[0, 2^63)"
    assert key_bounds("control.hsic.e_thresholds_N") == "(0, 10000]"
    assert key_bounds("control.controller") is None and key_bounds("no.such") is None
    line = "stiffness = 1.0   # [N/m] [0, 1]\n"
    assert annotate_bounds("[contact]\n" + line) == "[contact]\nstiffness = 1.0   # [N/m] [1000, 1e7]\n"
