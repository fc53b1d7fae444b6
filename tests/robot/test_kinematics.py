"""Kinematics: FK∘IK = identity, unreachable targets, the Jacobians."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from polishbot.errors import ParameterError
from polishbot.robot import (
    RobotParams,
    UnreachableError,
    contact_point,
    forward_kinematics,
    inverse_kinematics,
    inverse_kinematics_s,
    jacobian,
    jacobian_dot,
    singularity_measure,
    tool_angle_beta,
)

P = RobotParams()
WIDE = P.replace(d1_range=(-10.0, 10.0), theta2_range=(-4.0, 4.0), theta3_range=(-7.0, 7.0))


@settings(max_examples=300, deadline=None, derandomize=True, database=None)
@given(
    d1=st.floats(-1.0, 2.0),
    th2=st.floats(-3.0, 3.0),
    th3=st.floats(-3.0, 3.0),
    gamma=st.floats(-math.pi, math.pi),
)
def test_ik_inverts_fk(d1: float, th2: float, th3: float, gamma: float) -> None:
    """Targets made by FK from random joints come back through IK to 1e-12 (m and rad)."""
    q = np.array([d1, th2, th3])
    p = contact_point(WIDE, q, gamma)
    beta = tool_angle_beta(q, gamma)
    elbow = "forward" if math.cos(th2) >= 0 else "backward"
    q_back = inverse_kinematics(WIDE, p[0], p[1], gamma, beta, elbow=elbow)
    np.testing.assert_allclose(contact_point(WIDE, q_back, gamma), p, atol=1e-12, rtol=0)
    dbeta = tool_angle_beta(q_back, gamma) - beta
    assert abs(math.remainder(dbeta, 2 * math.pi)) < 1e-12
    np.testing.assert_allclose(q_back, q, atol=1e-9)  # conditioning of arcsin near cos θ2 = 0


@settings(max_examples=500, deadline=None, derandomize=True, database=None)
@given(
    x=st.floats(0.3, 2.0),
    y=st.floats(-0.6, 0.6),
    gamma=st.floats(-4.0, 4.0),
    ref2=st.floats(-7.0, 7.0),
    ref3=st.floats(-7.0, 7.0),
)
def test_scalar_ik_equals_the_numpy_one(x: float, y: float, gamma: float, ref2: float, ref3: float) -> None:
    """The plain-float IK of the control loop gives the numpy one's answer (1e-12), or raises
    the same error with the same condition."""
    ref = np.array([0.0, ref2, ref3])
    try:
        q = inverse_kinematics(P, x, y, gamma, q_ref=ref)
    except UnreachableError as exc:
        with pytest.raises(UnreachableError) as info:
            inverse_kinematics_s(P, x, y, gamma, ref2, ref3)
        assert info.value.condition == exc.condition
        return
    np.testing.assert_allclose(inverse_kinematics_s(P, x, y, gamma, ref2, ref3), q, atol=1e-12, rtol=0)


def test_scalar_ik_rejects_nan() -> None:
    with pytest.raises(ParameterError, match="gamma"):
        inverse_kinematics_s(P, 0.6, 0.3, math.nan, 0.0, 0.0)


def test_ik_batch_both_branches() -> None:
    x = np.linspace(0.5, 1.2, 50)
    y = np.full_like(x, 0.30)
    gamma = np.zeros_like(x)
    for elbow in ("forward", "backward"):
        q = inverse_kinematics(WIDE, x, y, gamma, elbow=elbow)
        assert q.shape == (50, 3)
        assert (np.cos(q[:, 1]) >= 0).all() == (elbow == "forward")
        np.testing.assert_allclose(contact_point(WIDE, q, gamma), np.column_stack([x, y]), atol=1e-12)
        # Tool normal to the wall: axis straight up for a horizontal ceiling.
        np.testing.assert_allclose(q[:, 2], math.pi / 2, atol=1e-15)


def test_unreachable_conditions_are_named() -> None:
    with pytest.raises(UnreachableError, match=r"\|sin θ2\|") as info:
        inverse_kinematics(P, 0.5, 1.0, 0.0)
    assert info.value.condition == "sin_theta2"
    with pytest.raises(UnreachableError, match=r"d1 = .* outside") as info:
        inverse_kinematics(P, 5.0, 0.2, 0.0)
    assert info.value.condition == "d1_stroke"
    narrow = P.replace(theta2_range=(0.0, 0.5))
    with pytest.raises(UnreachableError) as info:
        inverse_kinematics(narrow, 0.6, 0.30, 0.0)
    assert info.value.condition == "theta2_range"
    narrow3 = P.replace(theta3_range=(0.0, 1.0))
    with pytest.raises(UnreachableError) as info:
        inverse_kinematics(narrow3, 0.6, 0.30, 0.0)
    assert info.value.condition == "theta3_range"
    with pytest.raises(UnreachableError) as info:
        inverse_kinematics(P, [0.6, 0.6, 0.6], [0.3, 0.3, 0.9], [0.0, 0.0, 0.0])
    assert info.value.index == 2


def test_ik_rejects_bad_input() -> None:
    with pytest.raises(ParameterError, match="x"):
        inverse_kinematics(P, math.nan, 0.3, 0.0)
    with pytest.raises(ParameterError, match="elbow"):
        inverse_kinematics(P, 0.5, 0.3, 0.0, elbow="up")  # type: ignore[arg-type]


def test_jacobian_matches_finite_differences() -> None:
    rng = np.random.default_rng(3)
    for _ in range(50):
        q = rng.uniform(-2, 2, 3)
        qd = rng.uniform(-1, 1, 3)
        h = 1e-6

        def task(qq: np.ndarray) -> np.ndarray:
            fk = forward_kinematics(P, qq)
            return np.array([*fk.tool_centre, fk.tool_axis_angle])

        jn = np.column_stack([(task(q + h * e) - task(q - h * e)) / (2 * h) for e in np.eye(3)])
        np.testing.assert_allclose(jacobian(P, q), jn, atol=1e-8)
        jdn = (jacobian(P, q + h * qd) - jacobian(P, q - h * qd)) / (2 * h)
        np.testing.assert_allclose(jacobian_dot(P, q, qd), jdn, atol=1e-8)
    batch = rng.uniform(-2, 2, (7, 3))
    assert jacobian(P, batch).shape == (7, 3, 3)


def test_singularity_measure() -> None:
    assert singularity_measure(P, np.array([0.0, math.pi / 2, 0.0])) < 1e-15
    assert singularity_measure(P, np.array([0.0, 0.0, 0.0])) == pytest.approx(1.0)
    q = np.array([0.1, 0.7, 1.0])
    assert singularity_measure(P, q) == pytest.approx(abs(np.linalg.det(jacobian(P, q))) / P.l2)


def test_fk_points() -> None:
    q = np.array([0.1, 0.0, math.pi / 2])
    fk = forward_kinematics(P, q)
    np.testing.assert_allclose(fk.forearm_joint, [0.1 + P.l1, 0.0])
    np.testing.assert_allclose(fk.wrist_joint, [0.1 + P.l1 + P.l2, 0.0])
    np.testing.assert_allclose(fk.tool_centre, [0.1 + P.l1 + P.l2, P.l3], atol=1e-15)
    np.testing.assert_allclose(fk.tool_tip, [0.1 + P.l1 + P.l2, P.l3 + P.r], atol=1e-15)
