"""Drawings from DXF and CSV files: chaining whatever the entities' direction, bulged polylines,
units, corners, and one-line refusals of what cannot be a wall profile."""

from __future__ import annotations

import math
from pathlib import Path

import ezdxf
import numpy as np
import pytest

from polishbot.geometry import CircularArc, EllipticalArc, Line, dished_head_vessel, shell_inner_wall_path
from polishbot.io import ProfileFileError, load_drawing
from polishbot.io.dxf_drawing import write_dxf_drawing

R, X0 = 313.0, 500.0  # mm


def _doc(units: int = 4) -> tuple[ezdxf.document.Drawing, object]:
    doc = ezdxf.new()
    doc.units = units
    return doc, doc.modelspace()


def _same(path_a: object, path_b: object, tol: float) -> float:
    s = np.linspace(0.0, path_b.length, 777)  # type: ignore[attr-defined]
    return float(np.abs(path_a.point(s) - path_b.point(s)).max())  # type: ignore[attr-defined]


def test_a_dxf_of_the_shell_gives_its_three_sections_exactly(tmp_path: Path) -> None:
    """The paper's shell written as ELLIPSE, LINE, ELLIPSE (mm) reads back as the planner's own
    sections: an elliptical arc, a line, an elliptical arc, to rounding."""
    shell = shell_inner_wall_path(0.313, 0.85, None, 0.5)
    write_dxf_drawing(shell, tmp_path / "shell.dxf")
    d = load_drawing(tmp_path / "shell.dxf")
    assert [type(s) for s in d.path.sections] == [EllipticalArc, Line, EllipticalArc]
    assert _same(d.path, shell, 0.0) < 1e-12
    assert abs(d.path.length - shell.length) < 1e-12


def test_entities_chain_whatever_their_direction_and_order(tmp_path: Path) -> None:
    """A torispherical vessel drawn as arcs (always counter-clockwise in DXF) and a line drawn
    backwards, listed out of order: one chain from the near pole, each entity one section."""
    v = dished_head_vessel(0.313, 0.85, 0.626, 0.0626, 0.5)
    doc, msp = _doc()
    entities = []
    for sec in v.sections:
        if isinstance(sec, Line):
            entities.append(("line", sec.end, sec.start))  # reversed
        else:
            assert isinstance(sec, CircularArc)
            a0, a1 = sec.start_angle, sec.start_angle + sec.sweep
            lo, hi = min(a0, a1), max(a0, a1)
            entities.append(("arc", sec.centre, sec.radius, math.degrees(lo), math.degrees(hi)))
    for e in (entities[3], entities[0], entities[4], entities[2], entities[1]):
        if e[0] == "line":
            msp.add_line((e[1][0] * 1e3, e[1][1] * 1e3), (e[2][0] * 1e3, e[2][1] * 1e3))
        else:
            msp.add_arc((e[1][0] * 1e3, e[1][1] * 1e3), e[2] * 1e3, e[3], e[4])
    doc.saveas(tmp_path / "v.dxf")
    d = load_drawing(tmp_path / "v.dxf")
    assert len(d.path.sections) == 5
    assert _same(d.path, v, 0.0) < 1e-9
    p0 = d.path.point(0.0)
    assert abs(p0[0] - 0.5) < 1e-12 and abs(p0[1]) < 1e-12  # starts at the near pole


def test_a_bulged_polyline_becomes_arcs_and_lines(tmp_path: Path) -> None:
    """An LWPOLYLINE of the sphere's two quarter arcs (bulge tan(90°/4)) and no straight part:
    two circular arcs of the sphere's radius."""
    doc, msp = _doc()
    b = -math.tan(math.pi / 8)  # clockwise quarter circles
    msp.add_lwpolyline([(X0, 0, 0, 0, b), (X0 + R, R, 0, 0, b), (X0 + 2 * R, 0)], format="xyseb")
    doc.saveas(tmp_path / "sphere.dxf")
    d = load_drawing(tmp_path / "sphere.dxf")
    assert [type(s) for s in d.path.sections] == [CircularArc, CircularArc]
    assert all(abs(s.radius - 0.313) < 1e-12 for s in d.path.sections)  # type: ignore[attr-defined]
    assert abs(d.path.length - math.pi * 0.313) < 1e-9


@pytest.mark.parametrize(("units", "scale"), [(4, 1.0), (6, 1e-3), (1, 1.0 / 25.4), (5, 0.1)])
def test_the_drawing_units_are_honoured(tmp_path: Path, units: int, scale: float) -> None:
    """The same 626 mm sphere drawn in mm, m, inches and cm: the same wall in metres."""
    doc, msp = _doc(units)
    msp.add_arc(((X0 + R) * scale, 0.0), R * scale, 0.0, 180.0)
    doc.saveas(tmp_path / "s.dxf")
    d = load_drawing(tmp_path / "s.dxf")
    assert abs(d.path.length - math.pi * 0.313) < 1e-9
    assert d.notes == ()


def test_a_unitless_drawing_is_read_as_millimetres_and_says_so(tmp_path: Path) -> None:
    doc, msp = _doc(0)
    msp.add_arc((X0 + R, 0.0), R, 0.0, 180.0)
    doc.saveas(tmp_path / "s.dxf")
    d = load_drawing(tmp_path / "s.dxf")
    assert abs(d.path.length - math.pi * 0.313) < 1e-9
    assert "millimetres" in d.notes[0]


def test_a_corner_between_two_lines_is_rounded(tmp_path: Path) -> None:
    """A cone–cylinder drawn with sharp corners: each corner becomes a fillet of the corner
    radius, tangent to both lines, and a note says so."""
    doc, msp = _doc()
    msp.add_line((X0, 0), (X0 + 300, R))
    msp.add_line((X0 + 300, R), (X0 + 1150, R))
    msp.add_line((X0 + 1150, R), (X0 + 1450, 0))
    doc.saveas(tmp_path / "cone.dxf")
    d = load_drawing(tmp_path / "cone.dxf", corner_radius=0.05)
    kinds = [type(s) for s in d.path.sections]
    assert kinds == [Line, CircularArc, Line, CircularArc, Line]
    assert d.path.sections[1].radius == pytest.approx(0.05)  # type: ignore[attr-defined]
    assert len(d.notes) == 2 and "fillet" in d.notes[0]


def _refused(tmp_path: Path, build: object, *needles: str) -> str:
    doc, msp = _doc()
    build(msp)  # type: ignore[operator]
    f = tmp_path / "bad.dxf"
    doc.saveas(f)
    with pytest.raises(ProfileFileError) as info:
        load_drawing(f)
    msg = str(info.value)
    assert "\n" not in msg and str(f) in msg
    for n in needles:
        assert n in msg, msg
    return msg


def test_a_gap_over_the_tolerance_is_refused_with_the_handle_and_the_gap(tmp_path: Path) -> None:
    handles: list[str] = []

    def build(msp: object) -> None:
        a = msp.add_line((X0, 0), (X0, 100))  # type: ignore[attr-defined]
        b = msp.add_line((X0, 100.5), (X0 + 600, R))  # type: ignore[attr-defined]
        c = msp.add_line((X0 + 600, R), (X0 + 900, 0))  # type: ignore[attr-defined]
        handles.extend([a.dxf.handle, b.dxf.handle, c.dxf.handle])

    msg = _refused(tmp_path, build, "do not chain", "0.5 mm")
    assert handles[0] in msg or handles[1] in msg


def test_3d_and_off_plane_entities_are_refused(tmp_path: Path) -> None:
    _refused(tmp_path, lambda m: m.add_3dface([(0, 0, 0), (1, 0, 0), (1, 1, 1)]), "3D entity")
    _refused(tmp_path, lambda m: m.add_line((X0, 0, 5), (X0 + 600, 0, 5)), "off the XY plane")


def test_profiles_that_are_no_wall_are_refused(tmp_path: Path) -> None:
    # y < 0; not from pole to pole; crossing itself; an empty drawing.
    _refused(tmp_path, lambda m: m.add_arc((X0 + R, 0), R, 180.0, 360.0), "y =", "< 0")
    _refused(tmp_path, lambda m: m.add_arc((X0 + R, 0), R, 30.0, 180.0), "pole to pole")

    def crossing(m: object) -> None:
        m.add_line((X0, 0), (X0 + 400, 300))  # type: ignore[attr-defined]
        m.add_line((X0 + 400, 300), (X0 + 400, 100))  # type: ignore[attr-defined]
        m.add_line((X0 + 400, 100), (X0 + 100, 250))  # type: ignore[attr-defined]
        m.add_line((X0 + 100, 250), (X0 + 700, 0))  # type: ignore[attr-defined]

    _refused(tmp_path, crossing)
    _refused(tmp_path, lambda m: m.add_text("hello"), "empty")
    f = tmp_path / "junk.dxf"
    f.write_text("this is not a DXF file\n")
    with pytest.raises(ProfileFileError, match="not a readable DXF"):
        load_drawing(f)


def test_a_csv_profile_is_split_where_its_curvature_jumps(tmp_path: Path) -> None:
    """A Klöpper vessel sampled every 2 mm: the spline through the points is cut into five
    sections within 4 mm of the true knuckles; a sphere stays one section."""
    from polishbot.environment import Surface
    from polishbot.geometry import sphere_vessel
    from polishbot.io import write_profile_csv

    v = dished_head_vessel(0.313, 0.85, 0.626, 0.0626, 0.5)
    write_profile_csv(Surface.from_path(v), tmp_path / "v.csv", step=0.002)
    d = load_drawing(tmp_path / "v.csv")
    assert len(d.path.sections) == 5
    assert np.abs(d.path.joint_s[1:-1] - v.joint_s[1:-1]).max() < 0.004
    write_profile_csv(Surface.from_path(sphere_vessel(0.313, 0.5)), tmp_path / "s.csv", step=0.002)
    assert len(load_drawing(tmp_path / "s.csv").path.sections) == 1


def test_a_csv_profile_listed_from_the_far_pole_is_reversed_and_says_so(tmp_path: Path) -> None:
    pts = shell_inner_wall_path(0.313, 0.85, None, 0.5).point(np.linspace(0, 1.608, 400))[::-1]
    f = tmp_path / "rev.csv"
    f.write_text("\ufeffx_m,y_m\n" + "\n".join(f"{float(x)!r},{max(float(y), 0.0)!r}" for x, y in pts) + "\n")
    d = load_drawing(f)  # the byte-order mark is accepted
    assert abs(d.path.point(0.0)[0] - 0.5) < 1e-9
    assert "reverse" in d.notes[0]


def test_a_corner_between_a_line_and_an_arc_is_blended(tmp_path: Path) -> None:
    """A sphere segment drawn with sharp flat ends (LINE, ARC, LINE meeting at 27°): each corner
    is trimmed back and joined by a blend tangent to both (the path's joints are tangent to
    1e-4 rad), and notes say so."""
    doc, msp = _doc()
    rs, rc = 330.0, 150.0
    h = math.sqrt(rs**2 - rc**2)
    cx = X0 + h
    msp.add_line((X0, 0), (X0, rc))
    a = math.degrees(math.atan2(rc, h))
    msp.add_arc((cx, 0), rs, a, 180 - a)
    msp.add_line((cx + h, rc), (cx + h, 0))
    doc.saveas(tmp_path / "seg.dxf")
    d = load_drawing(tmp_path / "seg.dxf", corner_radius=0.05)
    assert len(d.path.sections) == 5 and len(d.notes) == 2
    for a_sec, b_sec in zip(d.path.sections[:-1], d.path.sections[1:], strict=True):
        ta, tb = a_sec.tangent(a_sec.length), b_sec.tangent(0.0)
        assert abs(math.atan2(ta[0] * tb[1] - ta[1] * tb[0], ta @ tb)) < 1e-4
    # Away from the corners the wall is the drawn one.
    mid = d.path.point(0.5 * d.path.length)
    assert abs(math.hypot(mid[0] - cx / 1e3, mid[1]) - rs / 1e3) < 1e-9
