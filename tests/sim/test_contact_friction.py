"""Friction at the contact point: the sliding speed includes the tool's rotation, the force puts
a moment r·F_t on the wrist, a spindle shares the friction with its out-of-plane speed, each
against its formula written out here; the plant sees, at its tool centre, that same contact;
bad tool values are refused."""

from __future__ import annotations

import math
from types import SimpleNamespace
from typing import Any

import numpy as np
import pytest

from polishbot.environment import Surface
from polishbot.errors import ParameterError
from polishbot.geometry import CircularArc, Line, Path
from polishbot.robot import RobotParams, forward_kinematics, inverse_kinematics, jacobian
from polishbot.sim.plant import ArmPlant
from polishbot.sim.plant.arm import contact_at, plant_state
from polishbot.sim.plant.contact import ContactParams

ROBOT = RobotParams()


def contact_force(*args: Any, **kwargs: Any) -> SimpleNamespace:
    """The plant's contact (:func:`contact_at`) by the names of the formulas below."""
    o = contact_at(*args, **kwargs)
    return SimpleNamespace(
        normal_force=o["fn"], penetration=o["delta"], force=(o["fx"], o["fy"]), normal=(o["nx"], o["ny"]),
        tangent=(-o["ny"], o["nx"]), slip=o["slip"], in_contact=o["delta"] > 0.0, moment=o["moment"],
        slip_z=o["slip_z"], force_z=o["force_z"], shell_torque=o["shell_torque"],
    )  # fmt: skip


WALL = Surface.from_path(Path((Line((0.3, 0.313), (1.6, 0.313)),)))  # straight, along +x


def test_sliding_along_a_straight_wall_puts_r_mu_fn_on_the_wrist() -> None:
    """A tool pressed into a straight wall by δ and sliding at constant speed far above v_ε, not
    turning: F_t = −μF_n·sign(v), the moment on the tool −r·F_t, of size r·μ·F_n (closed form)."""
    k, mu, r, delta, v = 5e4, 0.3, 0.025, 4e-4, 0.05
    params = ContactParams(stiffness=k, damping=0.0, friction=mu, slip_velocity=1e-5)
    centre = (0.9, 0.313 - r + delta)
    st = contact_force(WALL, centre, (v, 0.0), r, params)
    fn = k * delta
    assert st.normal_force == pytest.approx(fn, rel=1e-9)
    ft = -mu * fn * v / math.sqrt(v * v + 1e-10)
    assert st.force[0] == pytest.approx(ft, rel=1e-9)
    assert st.moment == pytest.approx(-r * ft, rel=1e-9)
    assert abs(st.moment) == pytest.approx(r * mu * fn, rel=1e-6)


def test_the_tools_rotation_enters_the_sliding_speed() -> None:
    """A centre at rest on the wall but the tool turning at θ̇3 slides at −r·θ̇3 where it touches;
    rolling (v = r·θ̇3) does not slide at all."""
    params = ContactParams(damping=0.0)
    r = 0.025
    centre = (0.9, 0.313 - r + 4e-4)
    spinning = contact_force(WALL, centre, (0.0, 0.0), r, params, tool_rate=2.0)
    assert spinning.slip == pytest.approx(-r * 2.0)
    rolling = contact_force(WALL, centre, (r * 2.0, 0.0), r, params, tool_rate=2.0)
    assert rolling.slip == pytest.approx(0.0, abs=1e-15)
    assert rolling.force[0] == pytest.approx(0.0, abs=1e-12) and rolling.moment == pytest.approx(
        0.0, abs=1e-12
    )


def test_a_spindle_takes_its_share_of_the_friction_out_of_the_plane() -> None:
    """Tilted by φ from the normal, a spindle of ω_s has the surface speed ω_s·r·sin φ at the
    contact: the in-plane friction becomes −μF_n·v_t/√(v_t² + v_s² + v_ε²)."""
    params = ContactParams(damping=0.0, slip_velocity=1e-5)
    r, phi, ws, v = 0.025, math.radians(10.0), 3000 * 2 * math.pi / 60, 0.05
    centre = (0.9, 0.313 - r + 4e-4)
    axis = math.pi / 2 + phi  # the tool axis, tilted by φ from +y (−n̂ on this wall)
    st = contact_force(WALL, centre, (v, 0.0), r, params, tool_angle=axis, spindle=ws)
    vs = ws * r * math.sin(phi)
    assert abs(st.slip_z) == pytest.approx(vs, rel=1e-12)
    expected = -0.3 * st.normal_force * v / math.sqrt(v * v + vs * vs + 1e-10)
    assert st.force[0] == pytest.approx(expected, rel=1e-9)


def test_the_turning_shell_loads_the_deputy_body_with_mu_fn_rho() -> None:
    """The shell turning at φ̇ under a tool at rest slides the contact point out of the plane at
    φ̇·ρ: the friction F_z = −μF_n·v_z/√(v_z² + v_ε²), its reaction's torque on the shell about x
    −p_y·F_z, which is −μ·F_n·ρ·sign(φ̇) (closed form, ρ the contact's distance from the axis)
    once φ̇ρ ≫ v_ε, and the in-plane friction vanishes."""
    params = ContactParams(damping=0.0, slip_velocity=1e-5)
    r, mu, rate = 0.025, 0.3, 0.8
    centre = (0.9, 0.313 - r + 4e-4)
    st = contact_force(WALL, centre, (0.0, 0.0), r, params, shell_rate=rate)
    rho = centre[1] + r  # the contact point p = c − r·n̂, n̂ = (0, −1) on this wall
    assert st.slip_z == pytest.approx(-rate * rho, rel=1e-12)
    assert st.force_z == pytest.approx(mu * st.normal_force * rate * rho / math.hypot(rate * rho, 1e-5))
    assert st.shell_torque == pytest.approx(-mu * st.normal_force * rho, rel=1e-8)
    assert st.force[0] == pytest.approx(0.0, abs=1e-15)
    # Sliding along the meridian as well, the friction is shared in proportion to the speeds.
    v = 0.05
    both = contact_force(WALL, centre, (v, 0.0), r, params, shell_rate=rate)
    root = math.sqrt(v * v + (rate * rho) ** 2 + 1e-10)
    assert both.force[0] == pytest.approx(-mu * both.normal_force * v / root, rel=1e-9)
    assert both.shell_torque == pytest.approx(-mu * both.normal_force * rho * rate * rho / root, rel=1e-9)


@pytest.mark.parametrize("compiled", [True, False], ids=["compiled", "interpreted"])
def test_the_plant_sees_at_its_tool_centre_the_contact_of_a_tool_there(compiled: bool) -> None:
    """In contact, sliding, turning, with a spindle, the wall mode deflected and moving, the wall
    shifted by the runout and the shell turning: the plant's observation at the arm's state is
    the contact of a tool at the state's tool centre, moving at J·q̇, turning at θ̇3."""
    wm_w, wm_rate = 1e-5, 2e-3
    plant = ArmPlant(ROBOT, WALL, ContactParams(), spindle_rpm=1200.0, compiled=compiled)
    plant.inputs[:] = 0.0
    from polishbot.sim.plant.arm import INPUTS

    plant.inputs[INPUTS.shell_rate], plant.inputs[INPUTS.shift], plant.inputs[INPUTS.shift_rate] = (
        -0.7,
        -2e-4,
        3e-3,
    )
    q = inverse_kinematics(ROBOT, 0.9, 0.313 + 4e-4, 0.2)
    qd = np.array([0.04, 0.3, -0.8])
    y = plant_state(q, qd, wm_w, wm_rate)
    seen = plant.outputs(y)
    centre = forward_kinematics(ROBOT, q).tool_centre
    velocity = jacobian(ROBOT, q)[:2] @ qd
    want = contact_at(
        WALL, (float(centre[0]), float(centre[1])), (float(velocity[0]), float(velocity[1])), ROBOT.r,
        ContactParams(), wall_offset=wm_w, wall_velocity=wm_rate, tool_rate=float(qd[2]),
        tool_angle=float(q[2]), spindle=1200.0 * 2 * math.pi / 60, shell_rate=-0.7, wall_shift=(-2e-4, 3e-3),
    )  # fmt: skip
    assert want["fn"] > 0 and abs(want["shell_torque"]) > 0.1 and abs(want["moment"]) > 1e-3
    for key, value in want.items():
        assert seen[key] == pytest.approx(value, rel=1e-9, abs=1e-12), key


def test_the_runout_shifts_the_wall_the_plant_steps_into() -> None:
    """The wall shifted along y by −0.2 mm (the runout on a turning shell): the contact has 0.2 mm
    more bite, and a step's RK4 sees the wall moving on through it."""
    from polishbot.sim.plant.arm import INPUTS

    plant = ArmPlant(ROBOT, WALL, ContactParams())
    q = inverse_kinematics(ROBOT, 0.9, 0.313 + 4e-4, 0.0)
    y = plant_state(q, [0.04, 0.0, 0.0])
    still = plant.outputs(y)["delta"]
    plant.inputs[INPUTS.shift] = -2e-4
    assert plant.outputs(y)["delta"] == pytest.approx(still + 2e-4, rel=1e-9)
    u = np.array([10.0, 5.0, 1.0])
    fixed = plant.step(y, u, 1e-3, 4)
    plant.inputs[INPUTS.shift_rate] = 0.05  # moving away along −y... toward the tool: more force
    moving = plant.step(y, u, 1e-3, 4)
    assert not np.array_equal(fixed, moving)


@pytest.mark.parametrize(
    ("section", "key", "value"),
    [("tool", "spindle_rpm", "nan"), ("tool", "spindle_rpm", "inf"), ("tool", "spindle_rpm", -1.0),
     ("contact", "stiffness", 1e9), ("contact", "friction", 3.0)],
)  # fmt: skip
def test_tool_and_contact_values_beyond_the_validated_range_are_refused(
    section: str, key: str, value: object
) -> None:
    from polishbot.sim.job.scenario import Scenario

    text = f"[{section}]\n{key} = {value}\n"
    with pytest.raises(ParameterError, match=rf"{section}\.{key}"):
        Scenario.from_toml_text(text, "job.toml")


#: A curved wall: the inner side of a circle of 0.4 m about (1.0, 0.0), its top (the tool inside).
ARC_WALL = Surface.from_path(
    Path((CircularArc((1.0, 0.0), 0.4, math.radians(160.0), math.radians(-140.0)),)), spacing=1e-4
)


@pytest.mark.parametrize("wall", [WALL, ARC_WALL], ids=["straight", "curved"])
def test_every_output_of_the_contact_against_its_formula_with_every_input_moving(wall: Surface) -> None:
    """The wall moved by its mode (w, ẇ) and by the runout (Δy, its rate), the tool sliding,
    sinking, turning, spun by a spindle at a tilt, the shell turning: each field of the contact
    state against the module's formulas, worked out here from the wall's nearest point and normal
    to the centre less the runout (on the curved wall both depend on where the centre is)."""
    k, c, mu, v_eps, r = 5e4, 50.0, 0.3, 1e-3, 0.025
    params = ContactParams(stiffness=k, damping=c, friction=mu, slip_velocity=v_eps)
    w, w_dot, dy, vy_wall = 1e-4, 0.01, 2e-3, 0.003
    s0 = 0.45 * wall.length
    p0, n0 = wall.point(s0), wall.normal(s0)
    cx, cy = p0 + (r - 3e-4) * n0 + np.array([0.0, dy])  # 0.3 mm into the shifted wall
    vx, vy, rate, angle, ws, shell = 0.04, 0.002, 1.5, math.pi / 2 + 0.2, 200.0, 0.3
    st = contact_force(
        wall, (cx, cy), (vx, vy), r, params, wall_offset=w, wall_velocity=w_dot, tool_rate=rate,
        tool_angle=angle, spindle=ws, shell_rate=shell, wall_shift=(dy, vy_wall),
    )  # fmt: skip
    s, q, _ = wall.closest(np.array([cx, cy - dy]))  # the wall found in its own frame
    nx, ny = wall.normal(s)
    tx, ty = -ny, nx
    qx, qy = q[0], q[1] + dy
    d = (cx - qx) * nx + (cy - qy) * ny - w  # the centre's distance from the moved wall
    delta = r - d
    delta_dot = -(vx * nx + (vy - vy_wall) * ny - w_dot)
    fn = k * delta + c * delta_dot
    vt = vx * tx + (vy - vy_wall) * ty - r * rate
    cross = math.cos(angle) * ny - math.sin(angle) * nx  # (â × n̂)·ẑ
    p_y = cy - r * ny  # the contact point's y
    vz = -ws * r * cross - shell * p_y
    root = math.sqrt(vt * vt + vz * vz + v_eps * v_eps)
    ft, fz = -mu * fn * vt / root, -mu * fn * vz / root
    assert st.in_contact and fn > 0
    assert st.penetration == pytest.approx(delta, rel=1e-9)
    assert st.normal_force == pytest.approx(fn, rel=1e-9)
    assert st.normal == pytest.approx((nx, ny), abs=1e-12) and st.tangent == pytest.approx(
        (tx, ty), abs=1e-12
    )
    assert st.force == pytest.approx((fn * nx + ft * tx, fn * ny + ft * ty), rel=1e-9)
    assert st.slip == pytest.approx(vt, rel=1e-9)
    assert st.slip_z == pytest.approx(vz, rel=1e-9)
    assert st.moment == pytest.approx(-r * ft, rel=1e-9)
    assert st.force_z == pytest.approx(fz, rel=1e-9)
    assert st.shell_torque == pytest.approx(-p_y * fz, rel=1e-9)
    # Found without the runout's shift, the nearest point (and on the curve, its normal) differ.
    if wall is ARC_WALL:
        s_wrong, _, _ = wall.closest(np.array([cx, cy + dy]))
        assert abs(s_wrong - s) > 1e-4


def test_off_the_wall_and_pulling_away_the_contact_gives_no_force() -> None:
    """Clear of the wall: no force, the (negative) penetration reported, not in contact. Just
    touching but leaving faster than the spring pushes (k·δ + c·δ̇ < 0): in contact, no force
    (the pad never pulls), no friction."""
    params = ContactParams(stiffness=5e4, damping=50.0)
    r = 0.025
    clear = contact_force(WALL, (0.9, 0.313 - r - 1e-3), (0.01, 0.0), r, params)
    assert not clear.in_contact and clear.normal_force == 0.0 and clear.force == (0.0, 0.0)
    assert clear.penetration == pytest.approx(-1e-3, rel=1e-9)
    leaving = contact_force(WALL, (0.9, 0.313 - r + 1e-5), (0.01, -0.5), r, params)
    assert leaving.in_contact and leaving.penetration == pytest.approx(1e-5, rel=1e-6)
    assert leaving.normal_force == 0.0 and leaving.force == (0.0, 0.0) and leaving.moment == 0.0
    # Exactly touching (δ = 0, in exact binary fractions) while approaching: not yet in contact.
    flat = Surface.from_path(Path((Line((0.0, 0.5), (1.0, 0.5)),)))
    touching = contact_force(flat, (0.5, 0.25), (0.0, 0.1), 0.25, params)
    assert touching.penetration == 0.0 and not touching.in_contact and touching.normal_force == 0.0
    assert clear.normal == pytest.approx((0.0, -1.0)) and clear.tangent == pytest.approx((1.0, 0.0))
    assert clear.slip == 0.0 and clear.moment == 0.0
    # A tilted tool with no spindle has no spin; a slow spindle (0.5 rad/s) has its share.
    tilted = contact_force(WALL, (0.9, 0.313 - r + 3e-4), (0.02, 0.0), r, params, tool_angle=2.0)
    assert tilted.slip_z == 0.0
    slow = contact_force(WALL, (0.9, 0.313 - r + 3e-4), (0.02, 0.0), r, params, tool_angle=2.0, spindle=0.5)
    assert abs(slow.slip_z) == pytest.approx(0.5 * r * abs(math.cos(2.0)), rel=1e-12)
    # Without a spindle angle the spindle adds nothing, whatever its speed.
    plain = contact_force(WALL, (0.9, 0.313 - r + 3e-4), (0.02, 0.0), r, params)
    spun = contact_force(WALL, (0.9, 0.313 - r + 3e-4), (0.02, 0.0), r, params, spindle=500.0)
    assert spun == plain and plain.slip_z == 0.0
