"""The plant's kernels (polishbot.sim.plant.arm) compiled and in the interpreter: the step and
the observation on given inputs alike to 1e-12 (seeded states in and out of contact, the shell
turning, the wall moving, a spindle), and bad input refused before the kernel."""

from __future__ import annotations

import math

import numpy as np
import pytest

from polishbot.environment import Surface
from polishbot.planning import shell_inner_wall_path
from polishbot.robot import RobotParams, inverse_kinematics
from polishbot.sim.plant import ArmPlant, ContactParams, IntegrationError, WallModeParams
from polishbot.sim.plant.arm import INPUTS, N_Y, plant_state

ROBOT = RobotParams()
WALL = Surface.from_path(shell_inner_wall_path(0.313, 0.85, None, 0.5))


def _pair(spindle_rpm: float = 0.0) -> tuple[ArmPlant, ArmPlant]:
    args = (ROBOT, WALL, ContactParams(), WallModeParams(), spindle_rpm)
    return ArmPlant(*args, compiled=False), ArmPlant(*args, compiled=True)


def _states(n: int, seed: int) -> list[np.ndarray]:
    """Seeded states with the tool near the wall (inside it by up to 1 mm, or off it), moving."""
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n):
        s = rng.uniform(0.05, WALL.length - 0.05)
        p, nrm = WALL.point(s), WALL.normal(s)
        gamma = math.atan2(float(WALL.tangent(s)[1]), float(WALL.tangent(s)[0]))
        tip = p - rng.uniform(-5e-4, 1e-3) * nrm  # the tool's tip (the IK's point), into the wall
        q = inverse_kinematics(ROBOT, float(tip[0]), float(tip[1]), gamma)
        rates = rng.normal(0.0, [0.05, 0.3, 0.5])
        out.append(plant_state(q, rates, rng.normal(0, 1e-5), rng.normal(0, 1e-3)))
    return out


@pytest.mark.parametrize("spindle_rpm", [0.0, 5.0, 2000.0])
def test_the_compiled_plant_is_the_interpreted_one_to_1e_12(spindle_rpm: float) -> None:
    """200 seeded states, the shell turning and the wall moving as in the spiral: each step (RK4,
    3 substeps) and each observation agree to 1e-12 relative (the same source, run by numba and
    by Python; both walk from the same hint)."""
    interp, comp = _pair(spindle_rpm)
    touched = 0
    for i, y in enumerate(_states(200, seed=7)):
        for p in (interp, comp):
            p.inputs[INPUTS.shell_rate] = 0.8 * math.sin(i)
            p.inputs[INPUTS.shift], p.inputs[INPUTS.shift_rate] = 4e-4 * math.cos(i), 1e-3 * math.sin(i)
            p.hint[0] = -1
        o_i, o_c = interp.observe(y), comp.observe(y)
        np.testing.assert_allclose(o_c, o_i, rtol=1e-12, atol=1e-15)
        np.testing.assert_allclose(comp.obs, interp.obs, rtol=1e-12, atol=1e-12)
        touched += o_i[0] > 0.0
        u = (20.0 * math.cos(i), 5.0, -1.0)
        np.testing.assert_allclose(
            comp.step(y, u, 1e-3, 3), interp.step(y, u, 1e-3, 3), rtol=1e-12, atol=1e-15
        )
        assert comp.hint[0] == interp.hint[0]
    assert 50 < touched < 200  # both sides of the contact were exercised


@pytest.mark.parametrize(
    ("y", "u", "dt", "substeps"),
    [
        ([0.0] * 7, (0.0, 0.0, 0.0), 1e-3, 3),
        ([0.0] * (N_Y + 1), (0.0, 0.0, 0.0), 1e-3, 3),
        ([0.0] * N_Y, (0.0, 0.0), 1e-3, 3),
        ([0.0] * N_Y, (0.0, 0.0, 0.0), float("nan"), 3),
        ([0.0] * N_Y, (0.0, 0.0, 0.0), 0.0, 3),
        ([0.0] * N_Y, (0.0, 0.0, 0.0), -1e-3, 3),
        ([0.0] * N_Y, (0.0, 0.0, 0.0), 1e-3, 0),
    ],
)
def test_wrong_shapes_are_refused_before_the_kernel(
    y: list[float], u: tuple[float, ...], dt: float, substeps: int
) -> None:
    _, plant = _pair()
    words = (
        f"state has {N_Y}"
        if len(y) != N_Y
        else ("motor forces are 3" if len(u) != 3 else "must be finite and > 0")
    )
    with pytest.raises(ValueError, match=words):
        plant.step(y, u, dt, substeps)
    if len(y) != N_Y:
        with pytest.raises(ValueError, match=f"state has {N_Y}"):
            plant.observe(y)


def test_the_default_spindle_is_none() -> None:
    """Left out, the spindle is 0: the same step as with spindle = 0, in contact and tilted."""
    y = _states(1, seed=5)[0]
    bare = ArmPlant(ROBOT, WALL, ContactParams(), WallModeParams())
    zero = ArmPlant(ROBOT, WALL, ContactParams(), WallModeParams(), 0.0)
    assert np.array_equal(bare.step(y, (1.0, 2.0, 0.5), 1e-3, 2), zero.step(y, (1.0, 2.0, 0.5), 1e-3, 2))
    assert bare.observe(y) == zero.observe(y)


def test_the_runouts_shift_is_the_periods_start_value_when_observed() -> None:
    """Observed before a step and after one, the wall stands at the runout's Δy of the period's
    start: its rate moves it only within a step, so the observation does not depend on it."""
    y = _states(1, seed=7)[0]
    moving = ArmPlant(ROBOT, WALL, ContactParams(), WallModeParams())
    moving.inputs[INPUTS.shift], moving.inputs[INPUTS.shift_rate] = 4e-4, 0.05
    before = moving.observe(y)
    moving.step(y, (0.0, 0.0, 0.0), 1e-3, 2)
    assert moving.observe(y) == before
    still = ArmPlant(ROBOT, WALL, ContactParams(), WallModeParams())
    still.inputs[INPUTS.shift] = 4e-4
    assert still.outputs(y)["delta"] == moving.outputs(y)["delta"]
    plain = ArmPlant(ROBOT, WALL, ContactParams(), WallModeParams())
    assert plain.outputs(y)["delta"] != moving.outputs(y)["delta"]  # the shift matters here


@pytest.mark.parametrize("bad", [float("nan"), float("inf"), -float("inf")])
def test_a_non_finite_state_is_an_integration_error_not_a_nan(bad: float) -> None:
    """NaN or inf in the state or the input comes back as IntegrationError from the plant, never
    as a NaN state or a crash."""
    plant = ArmPlant(ROBOT, WALL)
    y = _states(1, seed=3)[0]
    with pytest.raises(IntegrationError):
        plant.step([bad, *y[1:]], (0.0, 0.0, 0.0), 1e-3, 3)
    with pytest.raises(IntegrationError):
        plant.step(y, (bad, 0.0, 0.0), 1e-3, 3)
