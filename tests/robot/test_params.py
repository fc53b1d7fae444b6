"""RobotParams: validation, immutability and TOML round trips."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from polishbot.errors import ParameterError
from polishbot.io import ConfigFileError, load_robot_params, save_robot_params
from polishbot.robot import RobotParams


def test_defaults_are_valid_and_frozen() -> None:
    p = RobotParams()
    assert p.l2 > 0 and p.m3 > 0
    with pytest.raises(Exception):  # noqa: B017 - pydantic raises its own error type on assignment
        p.m1 = 3.0  # type: ignore[misc]


@pytest.mark.parametrize(
    ("field", "value", "words"),
    [
        ("m1", -1.0, "greater than 0"),
        ("m2", 0.0, "greater than 0"),
        ("l2", -0.1, "greater than 0"),
        ("c1", -1.0, "greater than or equal to 0"),
        ("m3", math.nan, "finite"),
        ("r", math.inf, "finite"),
        ("d1_range", (1.0, 0.0), "min < max"),
        ("theta2_range", (0.0, math.inf), "finite"),
    ],
)
def test_bad_values_name_field_value_and_rule(field: str, value: object, words: str) -> None:
    with pytest.raises(ParameterError) as info:
        RobotParams(**{field: value})
    # The field, or one element of it (``theta2_range.1``: its upper bound).
    assert info.value.field == field or info.value.field.startswith(f"{field}.")
    assert words in str(info.value)
    assert field in str(info.value)


def test_unknown_keyword_is_an_error() -> None:
    with pytest.raises(ParameterError, match="unknown key"):
        RobotParams(mass1=3.0)  # type: ignore[call-arg]


def test_toml_round_trip(tmp_path: Path) -> None:
    p = RobotParams(m1=12.5, l2=0.31, theta3_range=(-1.0, 4.0))
    path = save_robot_params(p, tmp_path / "arm.toml")
    text = path.read_text()
    assert "[robot]" in text and "[kg]" in text
    assert load_robot_params(path) == p


def test_toml_unknown_key_names_file_and_key(tmp_path: Path) -> None:
    path = tmp_path / "arm.toml"
    path.write_text("[robot]\nm1 = 3.0\nlenght2 = 0.3\n")
    with pytest.raises(ConfigFileError, match=r"arm\.toml: robot\.lenght2.*unknown key"):
        load_robot_params(path)


def test_toml_bad_value_and_bad_file(tmp_path: Path) -> None:
    path = tmp_path / "arm.toml"
    path.write_text("[robot]\nm1 = -3.0\n")
    with pytest.raises(ConfigFileError, match=r"robot\.m1 = -3\.0"):
        load_robot_params(path)
    path.write_text("[robot\n")
    with pytest.raises(ConfigFileError, match="invalid TOML"):
        load_robot_params(path)
    with pytest.raises(ConfigFileError, match="no such file"):
        load_robot_params(tmp_path / "missing.toml")


def test_a_copy_with_changes_recomputes_the_cached_constants() -> None:
    p = RobotParams()
    assert p.dynamics_array[2] == p.m3  # both cached now
    q = p.model_copy(update={"m3": 9.0})
    assert q.dynamics_constants[2] == 9.0 and q.dynamics_array[2] == 9.0
    assert p.dynamics_constants[2] == p.m3 == p.replace(m3=7.5).replace(m3=p.m3).dynamics_array[2]
