"""The joint block and the supervisor compiled against the interpreter's run of the same source.

``JointBlock(compiled=True)`` runs :func:`~polishbot.sim.loop.blocks.joints.joint_law` and the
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
from polishbot.sim.loop.blocks.joints import JOINT_CONTROL, JointBlock
from polishbot.sim.loop.blocks.supervisor import Supervisor, SupervisorLimits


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


LIMITS = SupervisorLimits(
    force_max=40.0, penetration_max=0.002, tool_angle_max=0.2, contact_loss_s=0.03,
    joint_ranges=((0.0, 1.5), (-1.2, 1.5), (-3.5, 0.5)), joint_margin=(0.01, 0.02, 0.03),
    workspace_x=(0.3, 1.8), workspace_y=(0.0, 0.35), approach_timeout_s=0.5,
)  # fmt: skip


def _sequence(kind: int, n: int, rng: np.random.Generator) -> list[tuple[object, ...]]:
    """Return n supervisor inputs drifting toward violation ``kind`` (0: none)."""
    rows = []
    for k in range(n):
        t = k * 1e-3
        ramp = k / n
        phase = "approach" if kind == 8 else ("retract" if kind == 10 and k > n // 3 else "polish")
        fn = 20.0 + rng.normal(0, 1.0) + (30.0 * ramp if kind == 1 else 0.0)
        if kind in (9, 10) and k > n // 3:
            fn = 0.0
        pen = 0.0005 + (0.003 * ramp if kind == 2 else 0.0)
        ang = 0.05 + (0.3 * ramp if kind == 3 else 0.0)
        q = [0.7, 0.5, -1.2]
        if kind in (4, 5, 6):
            q[kind - 4] += (1.0 if kind != 6 else 2.0) * ramp
        cx, cy = 0.9 + (1.0 * ramp if kind == 7 else 0.0), 0.25
        rows.append((t, phase, tuple(q), fn, pen, ang, cx, cy, 0.1 * ramp, True, t))
    return rows


@pytest.mark.parametrize("kind", range(11))
def test_compiled_supervisor_equals_the_interpreted_one(kind: int) -> None:
    rng = np.random.default_rng(kind)
    sups = [Supervisor(LIMITS, compiled=c) for c in (False, True)]
    verdicts = []
    for row in _sequence(kind, 600, rng):
        got = [s.step(*row) for s in sups]  # type: ignore[arg-type]
        assert got[0] == got[1]
        assert sups[0].force_peak == sups[1].force_peak
        verdicts += [g for g in got[:1] if g is not None]
    names = (None, "force", "penetration", "tool_angle", *("joint_limit",) * 3, "workspace", "no_contact")
    expected = (*names, "contact_lost", None)[kind]
    assert [v.what for v in verdicts] == ([expected] if expected else [])
