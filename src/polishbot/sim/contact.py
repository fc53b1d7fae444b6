"""Contact between the spherical polishing tool and the wall, and the wall's flexible mode.

Normal force (Kelvin-Voigt, never pulling): with the sphere of radius r centred at c, the
penetration is δ = r − d(c), d the signed distance of c from the wall (positive on the free
side), and

    F_n = max(0, k·δ + c_n·δ̇)   for δ > 0,   0 otherwise,

along the wall's normal n̂ into the free side. Friction acts at the contact point p = c − r n̂ and
opposes its sliding, regularized Coulomb: the contact point of the rigid tool moves at
v_c + ω × (p − c) = v_c − r θ̇3 t̂ (θ̇3 the tool's rotation), so the in-plane sliding speed is
v_t = v_c·t̂ − r θ̇3; a spindle spinning the tool about its axis â at ω_s adds, at a contact r·sin φ
off the axis (φ the angle between â and −n̂), the surface velocity −ω_s r (â × n̂)·ẑ out of the
arm's plane; the deputy body turning the shell about x at φ̇ moves the wall's contact point out of
the plane at φ̇·p_y. The out-of-plane sliding is v_z = −ω_s r (â × n̂)·ẑ − φ̇ p_y, and
F_t = −μ F_n · v_t / sqrt(v_t² + v_z² + v_ε²) along t̂, F_z = −μ F_n · v_z / sqrt(...) along ẑ.
The arm is planar: its dynamics see F_n n̂ + F_t t̂; F_z is borne by the arm's structure (its
joints' bearings), and its reaction −F_z at the contact point loads the deputy body with the
torque −p_y F_z about x (≈ −μ F_n ρ sign φ̇ when the shell's turning dominates the sliding).
Taken at the contact point, the friction puts the moment (p − c) × F_t t̂ = −r F_t on the tool,
the wrist's link. The elastic part is conservative (potential ½kδ²), the damping, the clamp at zero and the
friction only remove energy (tested).

Distance: d is the projection (c − q)·n̂ of the centre on the normal interpolated at its nearest
wall point q, the signed distance where q lies inside a segment (the walls are 1 mm polylines;
elsewhere the two differ within the chords' sagitta, micrometres).

The wall's flexible mode: the thin shell's wall under the tool moves along its normal by w, a
single mode of modal mass m_s, frequency f_s and damping ζ_s, driven by the contact force:
m_s ẅ + c_s ẇ + k_s w = −F_n. The penetration is measured against the moved wall
(d − w). Its vibration is the measured "vibration" of the job. Defaults (documented
assumptions): k = 5e4 N/m (a compliant polishing pad), c_n = 50 N·s/m, μ = 0.3, v_ε = 1 mm/s;
f_s = 120 Hz, ζ_s = 0.02, m_s = 3 kg.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from pydantic import Field

from polishbot._model import FrozenModel
from polishbot.environment import Surface

__all__ = ["ContactParams", "ContactState", "WallModeParams", "contact_force"]


class ContactParams(FrozenModel):
    """Tool–wall contact (SI). The bounds are the validated range (tests/sim)."""

    stiffness: float = Field(5.0e4, ge=1e3, le=1e7, allow_inf_nan=False, description="k [N/m]")
    damping: float = Field(50.0, ge=0, le=1e4, allow_inf_nan=False, description="c_n [N·s/m]")
    friction: float = Field(0.3, ge=0, le=1.5, allow_inf_nan=False, description="μ")
    slip_velocity: float = Field(1e-3, ge=1e-5, le=0.1, allow_inf_nan=False, description="v_ε [m/s]")


class WallModeParams(FrozenModel):
    """The wall's flexible mode under the tool (SI)."""

    modal_mass: float = Field(3.0, gt=0, le=1e4, allow_inf_nan=False, description="m_s [kg]")
    frequency: float = Field(120.0, ge=1.0, le=2000.0, allow_inf_nan=False, description="f_s [Hz]")
    damping_ratio: float = Field(0.02, ge=0, lt=1, allow_inf_nan=False, description="ζ_s")

    @property
    def stiffness(self) -> float:
        """Return k_s = m_s (2π f_s)² [N/m]."""
        return self.modal_mass * (2.0 * math.pi * self.frequency) ** 2

    @property
    def damping(self) -> float:
        """Return c_s = 2 ζ_s m_s 2π f_s [N·s/m]."""
        return 2.0 * self.damping_ratio * self.modal_mass * 2.0 * math.pi * self.frequency


@dataclass(frozen=True)
class ContactState:
    """The contact at one instant: force on the tool [N] (world), its normal part F_n [N],
    the penetration δ [m], the wall's normal and tangent, the in-plane sliding speed of the
    contact point [m/s], the friction's moment on the tool [N·m] and the spindle's out-of-plane
    surface speed [m/s]."""

    force: tuple[float, float]
    normal_force: float
    penetration: float
    normal: tuple[float, float]
    tangent: tuple[float, float]
    slip: float
    in_contact: bool
    moment: float = 0.0
    spindle_speed: float = 0.0
    #: The contact point's sliding out of the plane v_z [m/s], the friction's force along ẑ on
    #: the tool F_z [N], and the torque about x its reaction puts on the shell [N·m].
    slip_z: float = 0.0
    force_z: float = 0.0
    shell_torque: float = 0.0


def contact_force(
    surface: Surface,
    centre: tuple[float, float],
    velocity: tuple[float, float],
    radius: float,
    params: ContactParams,
    wall_offset: float = 0.0,
    wall_velocity: float = 0.0,
    tool_rate: float = 0.0,
    tool_angle: float | None = None,
    spindle: float = 0.0,
    shell_rate: float = 0.0,
    wall_shift: tuple[float, float] = (0.0, 0.0),
) -> ContactState:
    """Return the contact of the tool's sphere (centre [m], velocity [m/s]) with the wall.

    ``wall_offset`` w [m] and ``wall_velocity`` ẇ [m/s] move the wall along its normal (the
    flexible mode; positive into the free side). ``tool_rate`` θ̇3 [rad/s] turns the tool about
    its centre; ``tool_angle`` θ3 [rad] is its axis's direction and ``spindle`` ω_s [rad/s] the
    tool's spin about it (``[tool] spindle_rpm``; None angle: along −n̂). ``shell_rate`` φ̇
    [rad/s] turns the shell (and its wall) about the x axis; ``wall_shift`` (Δy [m], its rate
    [m/s]) moves the whole wall along y (the shell's runout on the turning deputy body).
    """
    dy, vy_wall = wall_shift
    s, q, _ = surface.closest(np.asarray((centre[0], centre[1] - dy)))
    q = np.array([float(q[0]), float(q[1]) + dy])
    n = surface.normal(s)
    nx, ny = float(n[0]), float(n[1])
    cx, cy = centre
    # Signed distance of the centre from the moved wall (positive on the free side).
    d = (cx - float(q[0])) * nx + (cy - float(q[1])) * ny - wall_offset
    delta = radius - d
    tx, ty = -ny, nx  # tangent along travel: n̂ = (sin γ, −cos γ) ⇒ t̂ = (cos γ, sin γ)
    if delta <= 0.0:
        return ContactState((0.0, 0.0), 0.0, delta, (nx, ny), (tx, ty), 0.0, False)
    vx, vy = velocity
    vn = vx * nx + (vy - vy_wall) * ny - wall_velocity
    delta_dot = -vn
    fn = max(0.0, params.stiffness * delta + params.damping * delta_dot)
    vt = vx * tx + (vy - vy_wall) * ty - radius * tool_rate
    vs = 0.0
    vz = 0.0
    if spindle > 0.0 and tool_angle is not None:
        # (â × n̂)·ẑ = sin of the angle from the tool axis (cos θ3, sin θ3) to n̂.
        cross = math.cos(tool_angle) * ny - math.sin(tool_angle) * nx
        vs = spindle * radius * abs(cross)
        vz = -spindle * radius * cross
    py = cy - radius * ny  # the contact point's y: its distance from the shell's axis, signed
    vz -= shell_rate * py
    root = math.sqrt(vt * vt + vz * vz + params.slip_velocity**2)
    ft = -params.friction * fn * vt / root
    fz = -params.friction * fn * vz / root
    return ContactState(
        (fn * nx + ft * tx, fn * ny + ft * ty), fn, delta, (nx, ny), (tx, ty), vt, True, -radius * ft, vs,
        vz, fz, -py * fz,
    )  # fmt: skip
