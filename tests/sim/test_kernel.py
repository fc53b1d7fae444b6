"""The compiled plant against its plain-float reference: the step and the observation on given
inputs to 1e-12 (seeded states in and out of contact, the shell turning, the wall moving, a
spindle), a closed-loop job the same bit for bit, and bad input refused before the kernel."""

from __future__ import annotations

import math
import os

import numpy as np
import pytest

from polishbot.environment import Surface
from polishbot.planning import shell_inner_wall_path
from polishbot.robot import RobotParams, inverse_kinematics
from polishbot.sim.plant.contact import ContactParams, WallModeParams
from polishbot.sim.fast import CompiledRHS, FastRHS
from polishbot.sim.plant import ArmPlant, IntegrationError

ROBOT = RobotParams()
WALL = Surface.from_path(shell_inner_wall_path(0.313, 0.85, None, 0.5))


def _pair(spindle: float = 0.0) -> tuple[FastRHS, CompiledRHS]:
    args = (ROBOT, WALL, ContactParams(), WallModeParams(), spindle)
    return FastRHS(*args), CompiledRHS(*args)


def _states(n: int, seed: int) -> list[list[float]]:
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
        out.append(
            [*map(float, q), *map(float, rates), float(rng.normal(0, 1e-5)), float(rng.normal(0, 1e-3))]
        )
    return out


@pytest.mark.parametrize("spindle", [0.0, 0.5, 200.0])
def test_the_compiled_step_equals_the_reference_to_1e_12(spindle: float) -> None:
    """200 seeded states, the shell turning and the wall moving as in the spiral: each step (RK4,
    3 substeps) and each observation agree to 1e-12 relative (the same statements in machine
    code; both walk from the same hint)."""
    ref, fast = _pair(spindle)
    touched = 0
    for i, y in enumerate(_states(200, seed=7)):
        for p in (ref, fast):
            p.shell_rate = 0.8 * math.sin(i)
            p.wall_shift = (4e-4 * math.cos(i), 1e-3 * math.sin(i))
            p.hint = -1
        o_ref, o_fast = ref.observe(y), fast.observe(y)
        np.testing.assert_allclose(o_fast, o_ref, rtol=1e-12, atol=1e-15)
        np.testing.assert_allclose(fast.last, ref.last, rtol=1e-12, atol=1e-15)
        np.testing.assert_allclose(fast.force, ref.force, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(fast.out_of_plane, ref.out_of_plane, rtol=1e-12, atol=1e-12)
        assert fast.moment == pytest.approx(ref.moment, rel=1e-12, abs=1e-12)
        touched += o_ref[0] > 0.0
        u = (20.0 * math.cos(i), 5.0, -1.0)
        np.testing.assert_allclose(fast.step(y, u, 1e-3, 3), ref.step(y, u, 1e-3, 3), rtol=1e-12, atol=1e-15)
        assert fast.hint == ref.hint
    assert 50 < touched < 200  # both sides of the contact were exercised


@pytest.mark.slow
def test_a_closed_loop_job_is_the_same_bit_for_bit_on_either_plant() -> None:
    """The default job at a fast feed on the compiled plant and on the reference: every logged
    force and joint the same, bit for bit (the kernel's arithmetic is the reference's)."""
    mutant = os.environ.get("MUTANT_UNDER_TEST", "")
    if mutant.startswith("polishbot.") and not mutant.startswith("polishbot.sim.fast."):
        # Under mutation testing: a mutant outside the reference plant changes both jobs alike,
        # so this comparison cannot catch it; it would only cost 5 s per mutant.
        pytest.skip("compares the two plants only")
    from polishbot.sim.job import plan_job, run_pass
    from polishbot.sim.job.scenario import Scenario

    sc = Scenario()
    sc = sc.model_copy(update={"planning": sc.planning.replace(feeds_m_s=[0.2, 0.3, 0.2])})
    plan, path = plan_job(sc)
    traj = plan.sample(1e-3, hold=sc.simulation.settle_s)
    fast = run_pass(sc, path, traj, plan=plan)
    reference = sc.model_copy(update={"simulation": sc.simulation.replace(plant="reference")})
    ref = run_pass(reference, path, traj, plan=plan)
    assert np.array_equal(fast.log.normal_force, ref.log.normal_force)
    assert np.array_equal(fast.log.q, ref.log.q)
    assert fast.metrics == ref.metrics


@pytest.mark.parametrize(
    ("y", "u", "dt", "substeps"),
    [
        ([0.0] * 7, (0.0, 0.0, 0.0), 1e-3, 3),
        ([0.0] * 9, (0.0, 0.0, 0.0), 1e-3, 3),
        ([0.0] * 8, (0.0, 0.0), 1e-3, 3),
        ([0.0] * 8, (0.0, 0.0, 0.0), float("nan"), 3),
        ([0.0] * 8, (0.0, 0.0, 0.0), 0.0, 3),
        ([0.0] * 8, (0.0, 0.0, 0.0), -1e-3, 3),
        ([0.0] * 8, (0.0, 0.0, 0.0), 1e-3, 0),
    ],
)
def test_wrong_shapes_are_refused_before_the_kernel(
    y: list[float], u: tuple[float, ...], dt: float, substeps: int
) -> None:
    _, fast = _pair()
    words = (
        "state has 8" if len(y) != 8 else ("motor forces are 3" if len(u) != 3 else "must be finite and > 0")
    )
    with pytest.raises(ValueError, match=words):
        fast.step(y, u, dt, substeps)  # type: ignore[arg-type]
    if len(y) != 8:
        with pytest.raises(ValueError, match="state has 8"):
            fast.observe(y)


def test_the_default_spindle_is_none_on_either_plant() -> None:
    """Left out, the spindle is 0: the same step as with spindle = 0, in contact and tilted."""
    y = _states(1, seed=5)[0]
    for cls in (FastRHS, CompiledRHS):
        bare = cls(ROBOT, WALL, ContactParams(), WallModeParams())
        zero = cls(ROBOT, WALL, ContactParams(), WallModeParams(), 0.0)
        assert bare.step(list(y), (1.0, 2.0, 0.5), 1e-3, 2) == zero.step(list(y), (1.0, 2.0, 0.5), 1e-3, 2)
        assert bare.observe(y) == zero.observe(y)


def test_the_runouts_shift_is_the_periods_start_value_when_observed() -> None:
    """Observed before a step and after one, the wall stands at the runout's Δy of the period's
    start: its rate moves it only within a step, so the observation does not depend on it."""
    y = _states(1, seed=7)[0]
    ref = FastRHS(ROBOT, WALL, ContactParams(), WallModeParams())
    ref.wall_shift = (4e-4, 0.05)
    before = ref.observe(y)
    ref.step(list(y), (0.0, 0.0, 0.0), 1e-3, 2)
    after = ref.observe(y)
    assert before == after
    # The wall's position is the period's start: the penetration is that of a wall at rest there
    # (its rate enters the damping through δ̇ only).
    still = FastRHS(ROBOT, WALL, ContactParams(), WallModeParams())
    still.wall_shift = (4e-4, 0.0)
    still.observe(y)
    ref.observe(y)
    assert ref.last[1] == still.last[1]
    plain = FastRHS(ROBOT, WALL, ContactParams(), WallModeParams())
    plain.observe(y)
    assert plain.last[1] != ref.last[1]  # the shift matters here


@pytest.mark.parametrize("bad", [float("nan"), float("inf"), -float("inf")])
def test_a_non_finite_state_is_an_integration_error_not_a_nan(bad: float) -> None:
    """NaN or inf in the state or the input comes back as IntegrationError from the plant, never
    as a NaN state or a crash."""
    plant = ArmPlant(ROBOT, WALL)
    y = _states(1, seed=3)[0]
    with pytest.raises(IntegrationError):
        plant.step_floats([bad, *y[1:]], (0.0, 0.0, 0.0), 1e-3, 3)
    with pytest.raises(IntegrationError):
        plant.step_floats(y, (bad, 0.0, 0.0), 1e-3, 3)
