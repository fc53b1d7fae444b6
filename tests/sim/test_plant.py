"""The closed loop's plant: RK4 against DOP853, energy through contact, stiff contact at 1 kHz,
the nearest wall point against the k-d tree, compiled and interpreted alike."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from polishbot.environment import Deviations, Surface
from polishbot.kernels import call
from polishbot.robot import RobotParams, inverse_kinematics, jacobian
from polishbot.sim.plant import ArmPlant, ContactParams, WallModeParams
from polishbot.sim.plant.arm import N_Y, Y, nearest, wall_table
from polishbot.sim.plant.wall import WallModes

SHELL = Surface.shell(x0=0.5)
ROBOT = RobotParams()


def start_below_wall(gap: float, up_speed: float) -> np.ndarray:
    """Return a state with the tool `gap` below the cylinder wall, moving up at `up_speed`."""
    q = inverse_kinematics(ROBOT, 0.9, 0.313 - gap, 0.0)
    qd = np.linalg.solve(jacobian(ROBOT, q), np.array([0.0, up_speed, 0.0]))
    return np.concatenate([q, qd, np.zeros(N_Y - 6)])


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
    assert plant.outputs(y)["delta"] < 0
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
            touched |= plant.outputs(y)["delta"] > 0
        assert touched
        e = np.array(energies)
        scale = abs(e0) + 1.0
        if kind == "lossless":
            assert np.max(np.abs(e - e0)) / scale < 1e-4
        else:
            assert np.all(np.diff(e) <= 1e-6 * scale)


def test_the_walls_oscillators_exchange_energy_with_the_arm_and_lose_none_undamped() -> None:
    """Three wall oscillators of their own compliances and frequencies (as the shell's wall has),
    undamped, under a lossless bounce: the total energy, the oscillators' ½w²/a + ½ẇ²/(aω²)
    included, drifts < 1e-4 relative, and each oscillator moved (each is driven by the force)."""
    n = SHELL.vertices.shape[0]
    modes = WallModes(
        np.tile([2e-6, 1e-6, 5e-7], (n, 1)), np.tile(2 * math.pi * np.array([90.0, 170.0, 400.0]), (n, 1)),
        np.zeros((n, 3)), np.full(n, 90.0),
    )  # fmt: skip
    plant = ArmPlant(
        ROBOT.replace(c1=0.0, c2=0.0, c3=0.0),
        SHELL,
        ContactParams(damping=0.0, friction=0.0),
        wall_modes=modes,
    )
    y = start_below_wall(0.0002, 0.2)
    e0 = plant.energy(y)
    e, moved = [e0], np.zeros(3)
    for _ in range(60):
        y = plant.step(y, np.zeros(3), 1e-3, 8)
        e.append(plant.energy(y))
        moved = np.maximum(moved, np.abs(y[Y.w : Y.w + 3]))
    assert np.max(np.abs(np.array(e) - e0)) / (abs(e0) + 1.0) < 1e-4
    assert (moved > 1e-9).all()


def test_the_interpreter_steps_the_same_plant_through_contact() -> None:
    """The same kernels run by Python: the same states over a sliding bounce (to 1e-12 relative;
    numba's and Python's sines may differ in the last bit on some hosts)."""
    compiled, interpreted = ArmPlant(ROBOT, SHELL), ArmPlant(ROBOT, SHELL, compiled=False)
    y_c = start_below_wall(0.0002, 0.2)
    y_c[3] += 0.02
    y_i = y_c.copy()
    u = np.array([2.0, 1.0, -0.3])
    touched = False
    for _ in range(40):
        y_c = compiled.step(y_c, u, 1e-3, 2)
        y_i = interpreted.step(y_i, u, 1e-3, 2)
        touched |= interpreted.outputs(y_i)["delta"] > 0
        np.testing.assert_allclose(y_c, y_i, rtol=1e-12, atol=1e-14)
    assert touched


def test_stiff_contact_integrates_stably_at_1khz() -> None:
    """k = 1e6 N/m (20x the default) with 4 RK4 substeps per 1 ms: no blow-up, bounded bite."""
    plant = ArmPlant(ROBOT, SHELL, ContactParams(stiffness=1e6, damping=400.0))
    y = start_below_wall(0.0002, 0.2)
    worst = 0.0
    for _ in range(100):
        y = plant.step(y, np.zeros(3), 1e-3, 4)
        worst = max(worst, plant.outputs(y)["delta"])
    assert np.isfinite(y).all()
    assert worst < 1e-3


def test_unstable_integration_is_reported() -> None:
    """A contact far stiffer than the validated range (built past validation, as a program might)
    makes RK4 at 1 ms blow up: reported as an error, never a NaN state."""
    stiff = ContactParams.model_construct(stiffness=1e12, damping=0.0, friction=0.3, slip_velocity=1e-3)
    plant = ArmPlant(ROBOT, SHELL, stiff)
    y = start_below_wall(0.0, 0.5)
    with pytest.raises(FloatingPointError):
        for _ in range(50):
            y = plant.step(y, np.zeros(3), 1e-3, 1)


@pytest.mark.parametrize("bumpy", [False, True])
def test_local_nearest_search_matches_the_kd_tree(bumpy: bool) -> None:
    """The walk from the previous hit finds the nearest wall point (as near as the k-d tree's,
    to 1e-12 m) along a walk and after jumps on the drawing; started from the nearest vertex
    (as once every few control samples) also on a wall with sharp bumps and dents, whose distance
    from a point has several local minima; from points off the wall and slightly inside it."""
    wall = Deviations(bumps=40, bump_height=0.002, bump_width=0.004, seed=3).apply(SHELL) if bumpy else SHELL
    V = np.ascontiguousarray(wall.vertices)
    T = wall_table(wall, WallModeParams())
    hint = np.array([-1], dtype=np.int64)
    rng = np.random.default_rng(0)
    s = np.concatenate([np.linspace(0.05, 1.55, 1500), rng.uniform(0.05, 1.55, 100)])
    for si in s:
        p = wall.point(si) + wall.normal(si) * rng.uniform(-0.001, 0.03)
        qx, qy, _, _, _ = call(nearest, V, T, float(p[0]), float(p[1]), hint, bumpy)
        _, _, d = wall.closest(p)
        assert math.hypot(qx - p[0], qy - p[1]) <= d + 1e-12
