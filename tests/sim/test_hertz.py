"""The Hertz contact law against Hertz's own closed forms (Johnson, Contact Mechanics (1985)
§3.4, §4.2), the pad in series against a root finder, and the plant's curvature channel against
the wall's geometry."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import brentq

from polishbot.environment import Surface
from polishbot.layout import new
from polishbot.robot import RobotParams
from polishbot.sim.plant import ArmPlant, ContactParams
from polishbot.sim.plant.arm import WALL, plant_state, wall_curvatures
from polishbot.sim.plant.contact import HERTZ, HertzParams, hertz_depth, hertz_footprint, hertz_force

R_TOOL = 0.025


def params(k: float, e_star: float, a: float, b: float, c: float = 0.0) -> np.ndarray:
    return new(HertzParams, k=k, c=c, e_star=e_star, a=a, b=b)


@pytest.mark.parametrize("e_star", [1.15e11, 1.3e7])
def test_a_sphere_on_a_flat_wall_is_hertzs(e_star: float) -> None:
    # A rigid pad (k → ∞): F = (4/3) E* √R δ^1.5; the contact radius a³ = 3FR/(4E*) and the
    # peak pressure p0 = 3F/(2πa²) (Johnson eqs. 4.22–4.23).
    p = params(1e18, e_star, 1 / R_TOOL, 1 / R_TOOL)
    for delta in (1e-7, 1e-5, 3e-4):
        f = hertz_force(p, delta, 0.0)
        assert f == pytest.approx(4 / 3 * e_star * math.sqrt(R_TOOL) * delta**1.5, rel=1e-9)
        a, p0 = hertz_footprint(p, f)
        assert a == pytest.approx((3 * f * R_TOOL / (4 * e_star)) ** (1 / 3), rel=1e-9)
        assert p0 == pytest.approx(3 * f / (2 * math.pi * a * a), rel=1e-12)


def test_the_pad_in_series_takes_its_share() -> None:
    # δ = F/k + (F/K)^(2/3), solved here by Newton, there by Brent's method
    k, e_star = 5e4, 1.3e7
    a_rel, b_rel = 40.0, 40.0 - 1 / 0.313  # a 25 mm tool in a 313 mm cylinder
    p = params(k, e_star, a_rel, b_rel)
    K = 4 / 3 * e_star / (a_rel * b_rel) ** 0.25
    for delta in (1e-6, 1e-4, 4e-4, 2e-3):
        f = hertz_force(p, delta, 0.0)
        root = brentq(
            lambda F, d=delta: F / k + (F / K) ** (2 / 3) - d, 0.0, k * delta, xtol=1e-14, rtol=1e-14
        )
        assert f == pytest.approx(root, rel=1e-10)
        assert hertz_depth(p, f) == pytest.approx(delta, rel=1e-10)
        assert f < min(k * delta, K * delta**1.5)  # softer than either alone


def test_the_tangent_is_the_forces_slope_and_the_damping_pulls_never() -> None:
    p = params(2e5, 1e8, 40.0, 36.8, c=50.0)
    f = 20.0
    delta = hertz_depth(p, f)
    h = 1e-9
    slope = (hertz_force(p, delta + h, 0.0) - hertz_force(p, delta - h, 0.0)) / (2 * h)
    k_t, c_t = HERTZ.tangent(p, f)
    assert k_t == pytest.approx(slope, rel=1e-5) and c_t == 50.0
    assert hertz_force(p, 1e-6, -1e3) == 0.0


def test_the_walls_curvatures_are_the_shells() -> None:
    R = 0.313
    wall = Surface.shell(radius=R, x0=0.5, spacing=5e-4)
    km, kh = wall_curvatures(wall)
    mid = np.argmin(np.abs(wall.s - wall.s[-1] / 2))
    assert km[mid] == pytest.approx(0.0, abs=1e-6)
    assert kh[mid] == pytest.approx(1 / R, rel=1e-9)
    # the 2:1 head's crown: radius of curvature a²/b = 2R, both ways at the pole (4 % away
    # from it: the ellipse's own change over the finite difference)
    assert km[0] == pytest.approx(1 / (2 * R), rel=1e-3)
    assert kh[0] == km[0]
    assert kh[5] == pytest.approx(km[5], rel=0.02)


def test_the_plant_hands_the_law_the_curvatures_where_it_touches() -> None:
    R = 0.313
    wall = Surface.shell(radius=R, x0=0.5)
    robot = RobotParams()
    plant = ArmPlant(robot, wall, ContactParams(law="hertz", tool_modulus_Pa=2e7, tool_poisson_ratio=0.45))
    # a tool pose touching the cylinder at its middle, 0.2 mm into the wall
    from polishbot.robot import inverse_kinematics

    x = 0.5 + R / 2 + 0.425
    q = inverse_kinematics(robot, x, R + 2e-4, 0.0)  # the contact point, 0.2 mm past the wall
    y = plant_state(q)
    out = plant.outputs(y)
    assert out["fn"] > 0.0
    cp = plant.law_params
    assert cp[HertzParams.a] == pytest.approx(1 / robot.r, rel=1e-6)
    assert cp[HertzParams.b] == pytest.approx(1 / robot.r - 1 / R, rel=1e-6)
    assert plant.tangents[0, WALL.km] == pytest.approx(1 / (2 * R), rel=1e-2)


def test_the_spiral_is_planned_on_hertzs_track_and_refuses_a_pitch_wider_than_it() -> None:
    """With the hertz law the track's half width is Hertz's a = (3 F R / (4 E*))^(1/3) of the tool's
    sphere on a flat wall, whatever the pad in series; a pitch wider than 2a is refused, naming
    the Hertz track; the linear law keeps half ``footprint_width_m``."""
    from polishbot.errors import ParameterError
    from polishbot.sim.coverage.dwell import track_half_width
    from polishbot.sim.coverage.spiral import spiral_pitch
    from polishbot.sim.job.scenario import Scenario

    sc = Scenario.model_validate(
        {"contact": {"law": "hertz", "tool_modulus_Pa": 2e7, "tool_poisson_ratio": 0.45, "stiffness": 1e6}}
    )
    c = sc.contact
    e_star = 1.0 / ((1 - 0.45**2) / 2e7 + (1 - 0.3**2) / 210e9)  # the tool's cover on steel
    assert c.contact_modulus == pytest.approx(e_star, rel=1e-12)
    for force in (5.0, 20.0):
        want = (3 * force * sc.robot.r / (4 * e_star)) ** (1 / 3)
        assert track_half_width(sc, force) == pytest.approx(want, rel=1e-9)
    a = track_half_width(sc, sc.control.desired_force_N)
    ok = sc.replace(coverage=sc.coverage.replace(strategy="spiral", pitch_m=1.9 * a))
    assert spiral_pitch(ok, None) == 1.9 * a
    wide = sc.replace(coverage=sc.coverage.replace(strategy="spiral", pitch_m=2.1 * a))
    with pytest.raises(ParameterError, match=r"coverage\.pitch_m.*Hertz"):
        spiral_pitch(wide, None)
    linear = Scenario.model_validate({})
    assert track_half_width(linear, 20.0) == 0.5 * linear.coverage.footprint_width_m


@pytest.mark.slow
def test_a_full_coverage_reports_its_hertz_contact_and_its_shell_and_removes_over_that_contact() -> None:
    """Two meridian passes on a 3 mm steel shell with a soft cover's Hertz contact: the coverage's
    summary holds the shell's modes and the passes' median contact radius, the radius the removal
    sweeps (removal_half_width)."""
    import tomllib

    from polishbot.sim.coverage.passes import run_coverage
    from polishbot.sim.coverage.result import removal_half_width
    from polishbot.sim.job.scenario import Scenario, embedded_scenario_text

    doc = tomllib.loads(embedded_scenario_text("full-coverage"))
    doc["coverage"].update(strategy="meridians", passes=2)
    doc["shell"]["thickness_m"] = 0.003
    doc["contact"].update(law="hertz", tool_modulus_Pa=2e7, tool_poisson_ratio=0.45, stiffness=1e6)
    res = run_coverage(Scenario.model_validate(doc), jobs=1)
    m = res.metrics
    radii = [p.metrics["contact_radius_mm"] for p in res.passes]
    assert all(r is not None and 1.0 < r < 5.0 for r in radii)
    assert m["contact_radius_mm"] == pytest.approx(float(np.median(radii)), rel=1e-12)
    assert m["peak_pressure_MPa"] == max(p.metrics["peak_pressure_MPa"] for p in res.passes)
    assert m["shell_modes_hz"] == res.passes[0].metrics["shell_modes_hz"] and len(m["shell_modes_hz"]) == 6
    assert removal_half_width(res.passes[0]) * 1e3 == pytest.approx(radii[0], rel=1e-12)
