"""The closed loop's plant: RK4 accuracy, energy through contact, stiff contact at 1 kHz."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from polishbot.environment import Surface
from polishbot.robot import RobotParams, inverse_kinematics, jacobian
from polishbot.sim import ArmPlant, ContactParams, WallModeParams

SHELL = Surface.shell(x0=0.5)
ROBOT = RobotParams()


def start_below_wall(gap: float, up_speed: float) -> np.ndarray:
    """Return a state with the tool `gap` below the cylinder wall, moving up at `up_speed`."""
    q = inverse_kinematics(ROBOT, 0.9, 0.313 - gap, 0.0)
    qd = np.linalg.solve(jacobian(ROBOT, q), np.array([0.0, up_speed, 0.0]))
    return np.concatenate([q, qd, [0.0, 0.0]])


def test_rk4_matches_dop853_in_free_motion() -> None:
    """No contact, no input: 4 RK4 substeps per 1 ms against DOP853 (rtol 1e-11) over 0.2 s."""
    plant = ArmPlant(ROBOT, SHELL)
    y0 = start_below_wall(0.05, -0.05)
    u = np.zeros(3)
    y = y0.copy()
    for _ in range(200):
        y = plant.step(y, u, 1e-3, 4)
    ref = solve_ivp(
        lambda _t, x: plant.derivative(x, u), (0.0, 0.2), y0, method="DOP853", rtol=1e-11, atol=1e-12
    )
    assert not plant.outputs(y).contact.in_contact
    np.testing.assert_allclose(y[:3], ref.y[:3, -1], atol=1e-9)


def test_contact_conserves_energy_without_losses_and_never_adds_energy() -> None:
    """A bounce off the wall: lossless, the total energy drifts < 1e-4 relative; with contact
    damping, friction, wall-mode damping and joint damping it never rises (tol 1e-6 relative)."""
    lossless = ArmPlant(
        ROBOT.replace(c1=0.0, c2=0.0, c3=0.0),
        SHELL,
        ContactParams(damping=0.0, friction=0.0),
        WallModeParams(damping_ratio=0.0),
    )
    lossy = ArmPlant(
        ROBOT, SHELL, ContactParams(damping=80.0, friction=0.5), WallModeParams(damping_ratio=0.05)
    )
    for plant, kind in ((lossless, "lossless"), (lossy, "lossy")):
        y = start_below_wall(0.0002, 0.2)  # fast enough to beat gravity to the wall
        y[3] += 0.02  # slide along the wall too
        e0 = plant.energy(y)
        energies = [e0]
        touched = False
        for _ in range(60):
            y = plant.step(y, np.zeros(3), 1e-3, 8)
            energies.append(plant.energy(y))
            touched |= plant.outputs(y).contact.in_contact
        assert touched
        e = np.array(energies)
        scale = abs(e0) + 1.0
        if kind == "lossless":
            assert np.max(np.abs(e - e0)) / scale < 1e-4
        else:
            assert np.all(np.diff(e) <= 1e-6 * scale)


def test_fast_step_equals_reference_step_through_contact() -> None:
    """The plain-float RK4 equals the numpy one (relative 1e-12) over a sliding bounce."""
    plant = ArmPlant(ROBOT, SHELL)
    y_fast = start_below_wall(0.0002, 0.2)
    y_fast[3] += 0.02
    y_ref = y_fast.copy()
    u = np.array([2.0, 1.0, -0.3])
    touched = False
    for _ in range(40):
        y_fast = plant.step(y_fast, u, 1e-3, 2)
        y_ref = plant.step_reference(y_ref, u, 1e-3, 2)
        touched |= plant.outputs(y_ref).contact.in_contact
        np.testing.assert_allclose(y_fast, y_ref, rtol=1e-12, atol=1e-14)
    assert touched


def test_stiff_contact_integrates_stably_at_1khz() -> None:
    """k = 1e6 N/m (20x the default) with 4 RK4 substeps per 1 ms: no blow-up, bounded bite."""
    plant = ArmPlant(ROBOT, SHELL, ContactParams(stiffness=1e6, damping=400.0))
    y = start_below_wall(0.0002, 0.2)
    worst = 0.0
    for _ in range(100):
        y = plant.step(y, np.zeros(3), 1e-3, 4)
        worst = max(worst, plant.outputs(y).contact.penetration)
    assert np.isfinite(y).all()
    assert worst < 1e-3


def test_unstable_integration_is_reported() -> None:
    """A contact far stiffer than the validated range (built past validation, as a program might)
    makes RK4 at 1 ms blow up: reported as an error, never a NaN state."""
    stiff = ContactParams.model_construct(
        stiffness=1e12, damping=0.0, friction=0.3, slip_velocity=1e-3, spindle_rpm=0.0
    )
    plant = ArmPlant(ROBOT, SHELL, stiff)
    y = start_below_wall(0.0, 0.5)
    with pytest.raises(FloatingPointError):
        for _ in range(50):
            y = plant.step(y, np.zeros(3), 1e-3, 1)


@pytest.mark.parametrize("bumpy", [False, True])
def test_local_nearest_search_matches_the_kd_tree(bumpy: bool) -> None:
    """The walk from the previous hit finds the nearest wall point (as near as the k-d tree's,
    to 1e-12 m) along a walk and after jumps on the drawing; started from the tree (as once per
    control sample) also on a wall with sharp bumps and dents, whose distance from a point
    has several local minima; from points off the wall and slightly inside it."""
    from polishbot.environment import Deviations
    from polishbot.sim.fast import FastRHS

    wall = Deviations(bumps=40, bump_height=0.002, bump_width=0.004, seed=3).apply(SHELL) if bumpy else SHELL
    plant = ArmPlant(ROBOT, wall)
    rhs = FastRHS(ROBOT, wall, plant.contact, plant.wall_mode)
    rng = np.random.default_rng(0)
    s = np.concatenate([np.linspace(0.05, 1.55, 1500), rng.uniform(0.05, 1.55, 100)])
    for si in s:
        p = wall.point(si) + wall.normal(si) * rng.uniform(-0.001, 0.03)
        qx, qy, _, _ = rhs._nearest(float(p[0]), float(p[1]), exact=bumpy)
        _, _, d = wall.closest(p)
        assert math.hypot(qx - p[0], qy - p[1]) <= d + 1e-12
