"""Inner-wall meridians of standard vessels, pole to pole, as paths of lines and arcs.

Each function returns the upper meridian (y >= 0) of a body of revolution about the x axis,
from the near pole at ``x0`` to the far pole, travelled so that the axis side (the free side,
where the tool is) lies on the right: the convention of :mod:`polishbot.robot.kinematics`.
Every joint is tangent. These are the workpieces of the tests and examples beyond the paper's
shell (:func:`~polishbot.geometry.shell_inner_wall_path`, 2:1 ellipsoidal heads):

* :func:`dished_head_vessel`: a cylinder closed by two torispherical heads of crown radius R_c
  and knuckle radius r_k (DIN 28011 "Klöpper": R_c = D, r_k = 0.1 D; DIN 28013 "Korbbogen":
  R_c = 0.8 D, r_k = 0.154 D; ASME F&D: R_c = D, r_k = 0.06 D);
* :func:`cone_cylinder_vessel`: a cylinder closed by two cones of half-angle α, each joined to
  the cylinder by a knuckle and ended by a spherical nose at the pole;
* :func:`sphere_vessel`: a sphere (a segment of it if ``flat`` > 0 is given, as the fraction of
  the radius cut off at each pole and closed by a rounded flat end).

All lengths in metres, angles in radians.
"""

from __future__ import annotations

import math

from polishbot.errors import ParameterError
from polishbot.geometry.curves import CircularArc, Line, Path, Section

__all__ = ["cone_cylinder_vessel", "dished_head_vessel", "sphere_vessel"]


def _positive(name: str, value: float) -> float:
    v = float(value)
    if not (math.isfinite(v) and v > 0.0):
        raise ParameterError(name, value, "must be finite and > 0")
    return v


def _mirror(sections: list[Section], x_mid: float) -> list[Section]:
    """Return the far half of a symmetric vessel from its near half (mirrored about x = x_mid,
    travelled in reverse so that the free side stays on the right)."""
    out: list[Section] = []
    for sec in reversed(sections):
        if isinstance(sec, Line):
            (ax, ay), (bx, by) = sec.start, sec.end
            out.append(Line((2 * x_mid - bx, by), (2 * x_mid - ax, ay)))
        elif isinstance(sec, CircularArc):
            cx, cy = sec.centre
            end = sec.start_angle + sec.sweep
            out.append(CircularArc((2 * x_mid - cx, cy), sec.radius, math.pi - end, sec.sweep))
        else:  # pragma: no cover - only lines and arcs are built here
            raise TypeError(type(sec).__name__)
    return out


def dished_head_vessel(
    radius: float = 0.313,
    cylinder_length: float = 0.850,
    crown_radius: float | None = None,
    knuckle_radius: float | None = None,
    x0: float = 0.0,
) -> Path:
    """Return the meridian of a cylinder of inner ``radius`` closed by torispherical heads.

    The crown is a sphere of radius R_c centred on the axis, the knuckle a torus of radius r_k
    tangent to the crown and to the cylinder (defaults: Klöpper, R_c = 2·radius, r_k = 0.2·radius).
    Needs r_k < radius < R_c. Sections: crown, knuckle, cylinder, knuckle, crown.
    """
    r = _positive("radius", radius)
    cyl = _positive("cylinder_length", cylinder_length)
    rc = _positive("crown_radius", 2.0 * r if crown_radius is None else crown_radius)
    rk = _positive("knuckle_radius", 0.2 * r if knuckle_radius is None else knuckle_radius)
    if not rk < r < rc:
        raise ParameterError("knuckle_radius", rk, f"must satisfy knuckle < radius ({r}) < crown ({rc})")
    alpha = math.asin((r - rk) / (rc - rk))  # the crown's half-angle, where it meets the knuckle
    offset = math.sqrt((rc - rk) ** 2 - (r - rk) ** 2)
    depth = rc - offset
    c_crown = (x0 + rc, 0.0)
    xb = x0 + depth  # where the cylinder starts
    near: list[Section] = [
        CircularArc(c_crown, rc, math.pi, -alpha),
        CircularArc((xb, r - rk), rk, math.pi - alpha, -(0.5 * math.pi - alpha)),
    ]
    mid = xb + 0.5 * cyl
    return Path((*near, Line((xb, r), (xb + cyl, r)), *_mirror(near, mid)), position_tol=1e-9)


def cone_cylinder_vessel(
    radius: float = 0.313,
    cylinder_length: float = 0.850,
    half_angle: float = math.radians(45.0),
    knuckle_radius: float | None = None,
    nose_radius: float | None = None,
    x0: float = 0.0,
) -> Path:
    """Return the meridian of a cylinder closed by two cones of ``half_angle`` α from the axis.

    Each cone meets the cylinder through a knuckle of radius r_k (default 0.15·radius) and ends at
    the pole in a spherical nose of radius r_n (default 0.2·radius), both tangent. Sections:
    nose, cone, knuckle, cylinder, knuckle, cone, nose.
    """
    r = _positive("radius", radius)
    cyl = _positive("cylinder_length", cylinder_length)
    a = float(half_angle)
    if not (math.isfinite(a) and math.radians(5.0) <= a <= math.radians(85.0)):
        raise ParameterError("half_angle", half_angle, "must be within [5°, 85°] [rad]")
    rk = _positive("knuckle_radius", 0.15 * r if knuckle_radius is None else knuckle_radius)
    rn = _positive("nose_radius", 0.2 * r if nose_radius is None else nose_radius)
    # A cone of half-angle α from the axis rises at π/2 − α from x: the nose turns the wall from
    # square to the axis to along the cone, the knuckle from along the cone to along the cylinder.
    rise = 0.5 * math.pi - a
    c_nose = (x0 + rn, 0.0)
    nose = CircularArc(c_nose, rn, math.pi, -(0.5 * math.pi - rise))
    p_nose = nose.point(nose.length)
    # Knuckle: centre at height r − rk, tangent to the cylinder; its start on the cone.
    y_k0 = (r - rk) + rk * math.cos(rise)  # knuckle start height (on the cone)
    if y_k0 <= float(p_nose[1]):
        raise ParameterError("radius", radius, "too small for the nose and knuckle radii")
    run = (y_k0 - float(p_nose[1])) / math.tan(rise)
    x_k0 = float(p_nose[0]) + run
    xk = x_k0 + rk * math.sin(rise)  # the knuckle's centre x, where the cylinder starts
    near: list[Section] = [
        nose,
        Line((float(p_nose[0]), float(p_nose[1])), (x_k0, y_k0)),
        CircularArc((xk, r - rk), rk, 0.5 * math.pi + rise, -rise),
    ]
    mid = xk + 0.5 * cyl
    return Path((*near, Line((xk, r), (xk + cyl, r)), *_mirror(near, mid)), position_tol=1e-9)


def sphere_vessel(radius: float = 0.313, x0: float = 0.0, flat: float = 0.0) -> Path:
    """Return the meridian of a sphere of inner ``radius`` (one arc, pole to pole), or with
    ``flat`` in (0, 0.5) a sphere segment: cut at each end at ``flat``·radius from the pole and
    closed there by a flat end joined to the sphere by a rounded edge of radius 0.1·radius.
    Sections: arc; or flat, edge, sphere, edge, flat."""
    r = _positive("radius", radius)
    f = float(flat)
    if not (math.isfinite(f) and 0.0 <= f < 0.5):
        raise ParameterError("flat", flat, "must be in [0, 0.5)")
    if f == 0.0:
        return Path((CircularArc((x0 + r, 0.0), r, math.pi, -math.pi),))
    re = 0.1 * r
    # The flat end is the plane x = x0, cut at f·r from where the sphere's pole would be, so the
    # sphere's centre is at x0 + r (1 − f). The rounded edge, of radius re, is tangent to the
    # flat end and (internally) to the sphere: its centre E at distance r − re from the centre.
    cx = x0 + r * (1.0 - f)
    ex = x0 + re
    ye = math.sqrt((r - re) ** 2 - (cx - ex) ** 2)
    phi = math.atan2(ye, ex - cx)  # direction from C to E: where the edge meets the sphere
    flat_end = Line((x0, 0.0), (x0, ye))
    edge = CircularArc((ex, ye), re, math.pi, -(math.pi - phi))
    near: list[Section] = [flat_end, edge]
    sphere = CircularArc((cx, 0.0), r, phi, -(2.0 * phi - math.pi))
    return Path((*near, sphere, *_mirror(near, cx)), position_tol=1e-9)
