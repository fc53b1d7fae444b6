"""Errors survive pickling (a worker process hands them to the caller intact)."""

from __future__ import annotations

import pickle

from polishbot.errors import ParameterError
from polishbot.io import ProfileFileError
from polishbot.planning import InfeasibleProfileError, plan_scurve
from polishbot.robot import RobotParams, UnreachableError, inverse_kinematics
from polishbot.sim.plant import IntegrationError


def _raised(fn: object) -> Exception:
    try:
        fn()  # type: ignore[operator]
    except Exception as exc:
        return exc
    raise AssertionError("did not raise")


def test_every_error_kind_pickles_with_its_message_and_attributes() -> None:
    errors = [
        ParameterError("contact.stiffness", -5.0, "must be > 0"),
        _raised(lambda: inverse_kinematics(RobotParams(), 0.5, 1.0, 0.0)),
        _raised(lambda: plan_scurve(0.001, 0.0, 0.5, 0.5, 1.0, 20.0)),
        IntegrationError("the plant's integration is unstable"),
        ProfileFileError("wall.csv", 3, "NaN value"),
    ]
    for err in errors:
        back = pickle.loads(pickle.dumps(err))
        assert type(back) is type(err) and str(back) == str(err)
        assert back.__dict__ == err.__dict__
    assert isinstance(errors[1], UnreachableError) and errors[1].condition == "sin_theta2"
    assert isinstance(errors[2], InfeasibleProfileError)
