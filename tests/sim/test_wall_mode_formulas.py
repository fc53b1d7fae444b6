"""The wall mode and the contact by their formulas: k_s = m_s(2πf)², c_s = 2ζ m_s 2πf; the
plant's free wall-mode ringing has the stated frequency and decay; friction on a tilted wall has
both components right; small forces are not clipped."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from polishbot.environment import Surface
from polishbot.geometry import Line, Path
from polishbot.robot import RobotParams, inverse_kinematics
from polishbot.sim.plant import ArmPlant, WallModeParams
from polishbot.sim.plant.arm import Y, contact_at, plant_state
from polishbot.sim.plant.contact import ContactParams


def test_modal_stiffness_and_damping_formulas() -> None:
    wm = WallModeParams(modal_mass=2.5, frequency=90.0, damping_ratio=0.03)
    w = 2.0 * math.pi * 90.0
    assert wm.stiffness == pytest.approx(2.5 * w * w, rel=1e-15)
    assert wm.damping == pytest.approx(2.0 * 0.03 * 2.5 * w, rel=1e-15)


def test_the_free_wall_mode_rings_at_its_frequency_and_decays_at_its_rate() -> None:
    """The tool far from the wall, the mode displaced by 10 µm: zero crossings 1/(2 f_d) apart
    (f_d = f √(1 − ζ²)) and successive peaks in the ratio exp(−2π ζ/√(1 − ζ²)), to 0.5 % (RK4 at
    10 substeps of 1 ms)."""
    robot = RobotParams()
    wall = Surface.from_path(Path((Line((0.3, 0.313), (1.6, 0.313)),)))
    wm = WallModeParams(modal_mass=3.0, frequency=120.0, damping_ratio=0.02)
    plant = ArmPlant(robot, wall, ContactParams(), wm)
    q = inverse_kinematics(robot, 0.9, 0.30, 0.0)  # 13 mm clear of the wall
    y = plant_state(q, w=1e-5)
    ws = []
    for _ in range(400):
        y = plant.step(y, np.array([0.0, (6.0 + 4.0) * 9.81 * 0.28, 4.0 * 9.81 * 0.07]), 1e-3, 10)
        ws.append(y[Y.w])
    w = np.asarray(ws)
    zero = np.flatnonzero(np.sign(w[1:]) != np.sign(w[:-1]))
    # Linear interpolation of the crossings.
    tz = np.array([(k + w[k] / (w[k] - w[k + 1])) * 1e-3 for k in zero])
    fd = 120.0 * math.sqrt(1.0 - 0.02**2)
    assert np.mean(np.diff(tz)) == pytest.approx(1.0 / (2.0 * fd), rel=5e-3)
    peaks = [np.max(np.abs(w[a:b])) for a, b in itertools.pairwise(zero)]
    ratio = np.exp(np.mean(np.log(np.asarray(peaks[2:]) / np.asarray(peaks[:-2])))) ** 0.5
    assert ratio == pytest.approx(math.exp(-math.pi * 0.02 / math.sqrt(1 - 0.02**2)), rel=5e-3)


@pytest.mark.parametrize("tilt_deg", [20.0, -35.0])
def test_friction_on_a_tilted_wall_has_both_components(tilt_deg: float) -> None:
    """A wall at angle γ, the tool sliding along it: F = F_n n̂ + F_t t̂, n̂ = (sin γ, −cos γ),
    t̂ = (cos γ, sin γ), F_t = −μ F_n sign(v) (v ≫ v_ε): both components against the formula."""
    g = math.radians(tilt_deg)
    t = np.array([math.cos(g), math.sin(g)])
    n = np.array([math.sin(g), -math.cos(g)])
    a = np.array([0.6, 0.3])
    wall = Surface.from_path(Path((Line(tuple(a), tuple(a + 0.5 * t)),)))
    r, delta, v = 0.025, 3e-4, 0.05
    params = ContactParams(damping=0.0, slip_velocity=1e-5)
    centre = a + 0.25 * t + (r - delta) * n
    st = contact_at(wall, (float(centre[0]), float(centre[1])), (float(v * t[0]), float(v * t[1])), r, params)
    fn = params.stiffness * delta
    ft = -params.friction * fn * v / math.sqrt(v * v + 1e-10)
    expected = fn * n + ft * t
    assert st["fx"] == pytest.approx(expected[0], rel=1e-9)
    assert st["fy"] == pytest.approx(expected[1], rel=1e-9)


def test_small_forces_are_not_clipped() -> None:
    """A penetration of 2 µm gives the spring's 0.1 N, not zero."""
    wall = Surface.from_path(Path((Line((0.3, 0.313), (1.6, 0.313)),)))
    r = 0.025
    st = contact_at(wall, (0.9, 0.313 - r + 2e-6), (0.0, 0.0), r, ContactParams(damping=0.0))
    assert st["fn"] == pytest.approx(5e4 * 2e-6, rel=1e-9)
