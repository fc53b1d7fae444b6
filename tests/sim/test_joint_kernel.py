"""The joint block compiled against the interpreter's run of the same source.

``JointBlock(compiled=True)`` runs :func:`~polishbot.sim.blocks.joints.joint_law` and the
inverse kinematics' core (:func:`~polishbot.robot.kinematics.ik_core`) compiled by numba;
``compiled=False`` runs the same functions in the interpreter. Both evaluate the same IEEE
operations in the same order, so every output agrees bit for bit, sample after sample.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from polishbot.errors import ParameterError
from polishbot.robot import RobotParams, UnreachableError, inverse_kinematics_s
from polishbot.sim.blocks.joints import JOINT_CONTROL, JointBlock


@pytest.mark.parametrize("mode", JOINT_CONTROL)
def test_compiled_block_equals_the_interpreted_one_over_a_run(mode: str) -> None:
    robot = RobotParams()
    rng = np.random.default_rng(7)
    q0 = inverse_kinematics_s(robot, 0.9, 0.25, 0.1, 0.9, -0.6)
    blocks = [JointBlock(robot, mode, 15.0, 1e-3, q0, compiled=c) for c in (False, True)]
    y = [*q0, 0.0, 0.0, 0.0, 0.0, 0.0]
    saturated = 0
    for k in range(400):
        # Targets wandering over the workspace, rates and accelerations large enough to saturate.
        cx, cy = 0.9 + 0.1 * math.sin(0.01 * k), 0.27 + 0.03 * math.cos(0.02 * k)
        g = 0.3 * math.sin(0.005 * k)
        qd = tuple(rng.normal(0.0, 0.5, 3).tolist())
        qdd = tuple(rng.normal(0.0, 50.0 if k % 50 < 5 else 2.0, 3).tolist())
        refs = [b.reference(cx, cy, g) for b in blocks]
        assert refs[0] == refs[1]
        outs = [b.step(y, refs[0], qd, qdd) for b in blocks]
        assert outs[0] == outs[1]
        assert blocks[0].saturated is blocks[1].saturated
        assert blocks[0].integ == blocks[1].integ
        saturated += blocks[0].saturated
        # The state moves (a crude Euler step toward the reference: only the inputs matter here).
        moved = [0.9 * a + 0.1 * b for a, b in zip(y[:3], refs[0], strict=True)]
        y = [*moved, *rng.normal(0, 0.3, 3).tolist(), 0.0, 0.0]
    assert saturated > 0  # the saturation's branch was taken


def test_an_unreachable_target_raises_the_same_error_compiled() -> None:
    robot = RobotParams()
    q0 = inverse_kinematics_s(robot, 0.9, 0.25, 0.1, 0.9, -0.6)
    messages = []
    for compiled in (False, True):
        block = JointBlock(robot, "computed-torque", 15.0, 1e-3, q0, compiled=compiled)
        with pytest.raises(UnreachableError) as info:
            block.reference(0.9, 2.0, 0.0)  # far beyond the forearm's reach
        messages.append(str(info.value))
        with pytest.raises(ParameterError):  # a NaN target is refused as the reference does
            block.reference(math.nan, 0.25, 0.0)
    assert messages[0] == messages[1]
