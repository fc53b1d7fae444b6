"""Drawings from DXF files (read with ezdxf): a profile of lines, arcs, ellipses, polylines and
splines in the XY plane, chained into the planner's sections.

Each entity becomes one section of the path, so that the sections of a CAD drawing are the
paper's motion sections, joined at speed (Fig. 6): a LINE a :class:`~polishbot.geometry.Line`,
an ARC (and each bulged segment of an LWPOLYLINE) a :class:`~polishbot.geometry.CircularArc`, an
ELLIPSE with its axes along x and y an :class:`~polishbot.geometry.EllipticalArc` (a rotated one,
and a SPLINE, a :class:`~polishbot.geometry.SplineCurve` through the entity flattened to 1 µm).

* Units: the drawing's ``$INSUNITS`` (mm, m, inches, ...); a unitless drawing is read as mm,
  and a note says so.
* Chaining: entity ends closer than ``tolerance`` (default 1 µm) are joined, whatever each
  entity's direction; the chain must be one line of entities without branches, and runs from
  its end nearer x = −∞ (the near pole) to the other.
* Corners: ends whose tangents differ by more than ``tangent_tol`` (1e-4 rad) form a corner,
  which no feed can follow at speed. A corner of up to 120° is rounded, and a note says so:
  between two lines by a fillet arc of ``corner_radius`` (default 50 mm, twice the default
  tool's radius: the tool's centre then turns on a 25 mm arc), between other entities (a flat
  end meeting a sphere) by trimming both by what that fillet would trim, ρ·tan(θ/2), and
  joining them with a cubic blend tangent to both. A sharper corner, or one between entities too
  short to trim, is refused with the handles.
* Refused, one line naming the file: 3D entities (faces, solids, meshes, 3D polylines) or
  entities off the XY plane; ends that do not chain (the entity's handle and the gap); a
  branch; fewer than one curve entity; an unreadable file. Text, dimensions, points, hatches
  and other annotation are ignored; pick the profile's layer with ``layer`` when the drawing
  holds other geometry.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from pathlib import Path as FilePath
from typing import Any

import numpy as np

from polishbot.geometry import CircularArc, EllipticalArc, Line, Path, Section, SplineCurve
from polishbot.io.profile_csv import ProfileFileError

__all__ = ["DxfDrawing", "load_dxf_drawing", "write_dxf_drawing"]

#: Entities that carry no profile geometry (skipped).
ANNOTATION = {
    "TEXT", "MTEXT", "DIMENSION", "ARC_DIMENSION", "LARGE_RADIAL_DIMENSION", "LEADER", "MLEADER",
    "MULTILEADER", "POINT", "HATCH", "MPOLYGON", "ATTDEF", "ATTRIB", "VIEWPORT", "IMAGE", "WIPEOUT",
    "XLINE", "RAY", "TOLERANCE", "SHAPE", "OLE2FRAME", "UNDERLAY", "PDFUNDERLAY", "DWFUNDERLAY",
    "DGNUNDERLAY", "TABLE",
}  # fmt: skip
#: Entities of three dimensions: refused.
SOLID_3D = {
    "3DFACE",
    "3DSOLID",
    "MESH",
    "SURFACE",
    "BODY",
    "REGION",
    "POLYFACE",
    "POLYMESH",
    "SOLID",
    "TRACE",
}
Z_TOL = 1e-9  # [drawing units] how far off z = 0 a point may be


@dataclass(frozen=True)
class DxfDrawing:
    """The path read from a DXF file, the handle of each section's entity, and notes."""

    path: Path
    handles: tuple[str, ...]
    notes: tuple[str, ...]


@dataclass
class _Piece:
    section: Section
    handle: str

    @property
    def start(self) -> np.ndarray:
        return np.asarray(self.section.point(0.0), dtype=np.float64)

    @property
    def end(self) -> np.ndarray:
        return np.asarray(self.section.point(self.section.length), dtype=np.float64)


def _reverse(sec: Section) -> Section:
    if isinstance(sec, Line):
        return Line(sec.end, sec.start)
    if isinstance(sec, CircularArc):
        return CircularArc(sec.centre, sec.radius, sec.start_angle + sec.sweep, -sec.sweep)
    if isinstance(sec, EllipticalArc):
        return EllipticalArc(sec.centre, sec.ax, sec.by, sec.t_end, sec.t_start)
    if isinstance(sec, SplineCurve):
        pts = sec.point(np.linspace(0.0, sec.length, 2001))
        return SplineCurve.through_points(pts[::-1])
    raise TypeError(type(sec).__name__)  # pragma: no cover


def _flat(file: FilePath, handle: str, kind: str, zs: list[float], extrusion: Any = None) -> None:
    if any(abs(z) > Z_TOL for z in zs):
        raise ProfileFileError(
            f"{file}: entity {handle} ({kind}) lies off the XY plane (z = {max(zs, key=abs):.6g}): "
            "a profile is drawn in the XY plane"
        )
    if extrusion is not None and (abs(extrusion[0]) > 1e-9 or abs(extrusion[1]) > 1e-9):
        raise ProfileFileError(
            f"{file}: entity {handle} ({kind}) is not in the XY plane (extrusion {tuple(extrusion)})"
        )


def _arc(file: FilePath, e: Any, handle: str, scale: float) -> Section:
    ext = e.dxf.extrusion
    _flat(file, handle, "ARC", [e.dxf.center[2]], ext)
    sign = 1.0 if ext[2] > 0 else -1.0
    centre = e.ocs().to_wcs(e.dxf.center)
    start = e.start_point
    sweep = math.radians((e.dxf.end_angle - e.dxf.start_angle) % 360.0) or 2 * math.pi
    a0 = math.atan2(start[1] - centre[1], start[0] - centre[0])
    return CircularArc((centre[0] * scale, centre[1] * scale), e.dxf.radius * scale, a0, sign * sweep)


def _ellipse(file: FilePath, e: Any, handle: str, scale: float) -> Section:
    ct = e.construction_tool()
    _flat(file, handle, "ELLIPSE", [ct.center[2], ct.major_axis[2], ct.minor_axis[2]])
    c = (ct.center[0] * scale, ct.center[1] * scale)
    maj = np.array((ct.major_axis[0], ct.major_axis[1])) * scale
    mnr = np.array((ct.minor_axis[0], ct.minor_axis[1])) * scale
    t0, t1 = float(ct.start_param), float(ct.end_param)
    if t1 <= t0:
        t1 += 2.0 * math.pi
    # point(t) = c + cos t · maj + sin t · minor; an arc with axes along x and y is an EllipticalArc
    # c + (ax cos t', by sin t') for t' = ±t (+ π/2 when the major axis lies along y).
    a_len, b_len = float(np.hypot(*maj)), float(np.hypot(*mnr))
    if abs(maj[1]) <= 1e-12 * a_len and abs(mnr[0]) <= 1e-12 * b_len:
        sx, sy = math.copysign(1.0, maj[0]), math.copysign(1.0, mnr[1])
        if sx > 0 and sy > 0:
            return EllipticalArc(c, a_len, b_len, t0, t1)
        if sx > 0 > sy:
            return EllipticalArc(c, a_len, b_len, -t0, -t1)
        if sy > 0 > sx:
            return EllipticalArc(c, a_len, b_len, math.pi - t0, math.pi - t1)
        return EllipticalArc(c, a_len, b_len, math.pi + t0, math.pi + t1)
    if abs(maj[0]) <= 1e-12 * a_len and abs(mnr[1]) <= 1e-12 * b_len:
        sy, sx = math.copysign(1.0, maj[1]), math.copysign(1.0, mnr[0])
        # c + (sx·b sin t, sy·a cos t) = c + (b cos t', a sin t'), t' per sign pair.
        if sx > 0 and sy > 0:
            return EllipticalArc(c, b_len, a_len, 0.5 * math.pi - t0, 0.5 * math.pi - t1)
        if sx < 0 and sy > 0:
            return EllipticalArc(c, b_len, a_len, 0.5 * math.pi + t0, 0.5 * math.pi + t1)
        if sx > 0 > sy:
            return EllipticalArc(c, b_len, a_len, t0 - 0.5 * math.pi, t1 - 0.5 * math.pi)
        return EllipticalArc(c, b_len, a_len, -0.5 * math.pi - t0, -0.5 * math.pi - t1)
    t = np.linspace(t0, t1, 4001)
    pts = np.array(c) + np.cos(t)[:, None] * maj + np.sin(t)[:, None] * mnr
    return SplineCurve.through_points(pts)


def _pieces(file: FilePath, e: Any, scale: float) -> list[_Piece]:
    kind = e.dxftype()
    handle = str(e.dxf.handle)
    if kind == "LINE":
        s, t = e.dxf.start, e.dxf.end
        _flat(file, handle, kind, [s[2], t[2]])
        return [_Piece(Line((s[0] * scale, s[1] * scale), (t[0] * scale, t[1] * scale)), handle)]
    if kind == "ARC":
        return [_Piece(_arc(file, e, handle, scale), handle)]
    if kind == "ELLIPSE":
        return [_Piece(_ellipse(file, e, handle, scale), handle)]
    if kind == "SPLINE":
        pts = np.array([(v[0], v[1], v[2]) for v in e.flattening(1e-6 / scale)])
        _flat(file, handle, kind, pts[:, 2].tolist())
        return [_Piece(SplineCurve.through_points(pts[:, :2] * scale), handle)]
    if kind in ("LWPOLYLINE", "POLYLINE"):
        if kind == "POLYLINE" and not e.is_2d_polyline:
            raise ProfileFileError(
                f"{file}: entity {handle} is a 3D POLYLINE: a profile is drawn in the XY plane"
            )
        ext = e.dxf.extrusion
        elevation = e.dxf.elevation if kind == "LWPOLYLINE" else e.dxf.elevation[2]
        _flat(file, handle, kind, [elevation], ext)
        out: list[_Piece] = []
        for i, sub in enumerate(e.virtual_entities()):
            out.extend(_Piece(p.section, f"{handle}#{i + 1}") for p in _pieces(file, sub, scale))
        return out
    if kind == "CIRCLE":
        raise ProfileFileError(f"{file}: entity {handle} is a CIRCLE: a profile runs from pole to pole")
    if kind in SOLID_3D or kind.startswith("3D"):
        raise ProfileFileError(
            f"{file}: entity {handle} is a 3D entity ({kind}): a profile is drawn in the XY plane"
        )
    if kind in ANNOTATION:
        return []
    raise ProfileFileError(
        f"{file}: entity {handle} ({kind}) is not supported (LINE, ARC, ELLIPSE, LWPOLYLINE, SPLINE)"
    )


def _chain(file: FilePath, pieces: list[_Piece], tol: float) -> list[_Piece]:
    """Return the pieces in chain order, each turned to run along it (see the module)."""
    from scipy.spatial import cKDTree

    ends = np.array([p.start for p in pieces] + [p.end for p in pieces])
    n = len(pieces)
    tree = cKDTree(ends)
    partner: dict[int, int] = {}
    for i, pt in enumerate(ends):
        near = [j for j in tree.query_ball_point(pt, tol) if j != i and j % n != i % n]
        if len(near) > 1:
            names = ", ".join(sorted({pieces[j % n].handle for j in near} | {pieces[i % n].handle}))
            raise ProfileFileError(
                f"{file}: entities {names} meet at one point ({pt[0]:.6g}, {pt[1]:.6g}) m: a profile "
                "is one chain, without branches"
            )
        if near:
            partner[i] = near[0]
    free = [i for i in range(2 * n) if i not in partner]
    if len(free) != 2:
        # Name the first open end that is not a chain end, with the gap to the nearest other end.
        worst = None
        for i in free:
            d, js = tree.query(ends[i], k=min(3, 2 * n))
            for dist, j in zip(np.atleast_1d(d), np.atleast_1d(js), strict=True):
                if j != i and j % n != i % n:
                    if worst is None or dist < worst[0]:
                        worst = (float(dist), i, int(j))
                    break
        if worst is None or n == 1:  # pragma: no cover - two free ends always exist then
            raise ProfileFileError(f"{file}: the entities do not form one chain")
        dist, i, j = worst
        raise ProfileFileError(
            f"{file}: entities do not chain: the {'start' if i < n else 'end'} of entity "
            f"{pieces[i % n].handle} is {dist * 1e3:.6g} mm from the nearest end (entity "
            f"{pieces[j % n].handle}), more than the tolerance {tol * 1e3:.6g} mm"
        )
    first = min(free, key=lambda i: (ends[i][0], abs(ends[i][1])))
    order: list[_Piece] = []
    i = first
    for _ in range(n):
        piece = pieces[i % n]
        if i >= n:  # entered at its end: reverse it
            piece = _Piece(_reverse(piece.section), piece.handle)
        order.append(piece)
        other = (i + n) % (2 * n)  # the piece's far end
        if other not in partner:
            break
        i = partner[other]
    if len(order) != n:  # a closed loop beside the chain
        raise ProfileFileError(f"{file}: the entities do not form one chain (a closed loop beside it)")
    return order


def _fillet(a: Line, b: Line, radius: float) -> tuple[Line, CircularArc, Line] | None:
    """Return a's and b's lines shortened and the arc of ``radius`` rounding their corner, or
    None if the lines are too short for it."""
    p = np.array(a.end)
    d1 = (p - np.array(a.start)) / a.length
    d2 = (np.array(b.end) - p) / b.length
    cross = d1[0] * d2[1] - d1[1] * d2[0]
    theta = math.atan2(abs(cross), float(d1 @ d2))
    t = radius * math.tan(0.5 * theta)
    if t >= a.length or t >= b.length:
        return None
    p0, p1 = p - t * d1, p + t * d2
    sign = 1.0 if cross > 0 else -1.0
    normal = sign * np.array([-d1[1], d1[0]])  # toward the centre
    centre = p0 + radius * normal
    a0 = math.atan2(p0[1] - centre[1], p0[0] - centre[0])
    return (
        Line(a.start, (float(p0[0]), float(p0[1]))),
        CircularArc((float(centre[0]), float(centre[1])), radius, a0, sign * theta),
        Line((float(p1[0]), float(p1[1])), b.end),
    )


def _trim(sec: Section, length: float, at_end: bool) -> Section | None:
    """Return ``sec`` shortened by ``length`` [m] at its end (or its start), or None if too short."""
    if length >= 0.9 * sec.length:
        return None
    if isinstance(sec, Line):
        p = sec.point(sec.length - length if at_end else length)
        q = (float(p[0]), float(p[1]))
        return Line(sec.start, q) if at_end else Line(q, sec.end)
    if isinstance(sec, CircularArc):
        d = math.copysign(length / sec.radius, sec.sweep)
        if at_end:
            return CircularArc(sec.centre, sec.radius, sec.start_angle, sec.sweep - d)
        return CircularArc(sec.centre, sec.radius, sec.start_angle + d, sec.sweep - d)
    if isinstance(sec, EllipticalArc):
        t = float(sec.parameter(sec.length - length if at_end else length))
        return (
            EllipticalArc(sec.centre, sec.ax, sec.by, sec.t_start, t)
            if at_end
            else EllipticalArc(sec.centre, sec.ax, sec.by, t, sec.t_end)
        )
    if isinstance(sec, SplineCurve):
        parts = sec.split([sec.length - length if at_end else length])
        return parts[0] if at_end else parts[1]
    return None  # pragma: no cover


def _blend(a: Section, b: Section, radius: float) -> tuple[Section, Section, Section] | None:
    """Return a and b trimmed back from their corner by what a fillet of ``radius`` would trim,
    ρ·tan(θ/2), and the cubic Hermite blend that joins them tangent to both; None if a section is
    too short. Between two lines the blend is the circular fillet itself."""
    if isinstance(a, Line) and isinstance(b, Line):
        return _fillet(a, b, radius)
    ta, tb = a.tangent(a.length), b.tangent(0.0)
    theta = abs(math.atan2(float(ta[0] * tb[1] - ta[1] * tb[0]), float(ta @ tb)))
    cut = radius * math.tan(0.5 * theta)
    a2, b2 = _trim(a, cut, at_end=True), _trim(b, cut, at_end=False)
    if a2 is None or b2 is None:
        return None
    p0, p1 = np.asarray(a2.point(a2.length)), np.asarray(b2.point(0.0))
    t0, t1 = np.asarray(a2.tangent(a2.length)), np.asarray(b2.tangent(0.0))
    chord = float(np.hypot(*(p1 - p0)))
    tau = np.linspace(0.0, 1.0, 201)[:, None]
    h00, h10 = 2 * tau**3 - 3 * tau**2 + 1, tau**3 - 2 * tau**2 + tau
    h01, h11 = -2 * tau**3 + 3 * tau**2, tau**3 - tau**2
    pts = h00 * p0 + h10 * (t0 * chord) + h01 * p1 + h11 * (t1 * chord)
    return a2, SplineCurve.through_points(pts), b2


def load_dxf_drawing(
    path: str | os.PathLike[str],
    layer: str | None = None,
    tolerance: float = 1e-6,
    tangent_tol: float = 1e-4,
    corner_radius: float = 0.05,
) -> DxfDrawing:
    """Return the profile drawn in the DXF file at ``path`` as a path (see the module).

    ``tolerance`` [m] joins entity ends; ``tangent_tol`` [rad] is the largest change of tangent
    taken as tangent; ``corner_radius`` [m] rounds a corner between two lines. Raises
    :class:`~polishbot.io.ProfileFileError` naming the file and the problem.
    """
    import ezdxf
    from ezdxf import units as dxf_units

    file = FilePath(path)
    try:
        doc = ezdxf.readfile(str(file))  # type: ignore[attr-defined]
    except FileNotFoundError:
        raise ProfileFileError(f"{file}: no such file") from None
    except (OSError, ezdxf.DXFError, UnicodeDecodeError, ValueError) as exc:  # type: ignore[attr-defined]
        raise ProfileFileError(f"{file}: not a readable DXF file ({type(exc).__name__}: {exc})") from None
    notes: list[str] = []
    code = int(doc.header.get("$INSUNITS", 0) or 0)
    if code == 0:
        scale = 1e-3
        notes.append(f"{file.name}: the drawing has no units ($INSUNITS = 0); read as millimetres")
    else:
        try:
            scale = float(dxf_units.conversion_factor(code, dxf_units.M))  # type: ignore[arg-type]
        except (KeyError, ValueError, ZeroDivisionError):
            raise ProfileFileError(f"{file}: $INSUNITS = {code} is not a unit of length") from None
    pieces: list[_Piece] = []
    for e in doc.modelspace():
        if layer is not None and e.dxf.get("layer", "0") != layer:
            continue
        try:
            pieces.extend(_pieces(file, e, scale))
        except ProfileFileError:
            raise
        except (ValueError, ArithmeticError) as exc:
            raise ProfileFileError(
                f"{file}: entity {e.dxf.handle} ({e.dxftype()}) is degenerate ({exc})"
            ) from None
    if not pieces:
        where = f" on layer {layer!r}" if layer is not None else ""
        raise ProfileFileError(
            f"{file}: no LINE, ARC, ELLIPSE, LWPOLYLINE or SPLINE entity{where}: the drawing is empty"
        )
    chain = _chain(file, pieces, tolerance)
    # Corners: round those between two lines, refuse the others.
    out: list[_Piece] = [chain[0]]
    for nxt in chain[1:]:
        prev = out[-1]
        ta = prev.section.tangent(prev.section.length)
        tb = nxt.section.tangent(0.0)
        kink = abs(math.atan2(float(ta[0] * tb[1] - ta[1] * tb[0]), float(ta @ tb)))
        if kink > tangent_tol:
            if kink < math.radians(120.0):
                rounded = _blend(prev.section, nxt.section, corner_radius)
                if rounded is not None:
                    out[-1] = _Piece(rounded[0], prev.handle)
                    out.append(_Piece(rounded[1], f"{prev.handle}/{nxt.handle}"))
                    out.append(_Piece(rounded[2], nxt.handle))
                    notes.append(
                        f"{file.name}: the corner of {math.degrees(kink):.3g}° between entities "
                        f"{prev.handle} and {nxt.handle} is rounded by a {corner_radius * 1e3:g} mm fillet"
                    )
                    continue
            raise ProfileFileError(
                f"{file}: entities {prev.handle} and {nxt.handle} meet at a corner of "
                f"{math.degrees(kink):.4g}°, too sharp (or the entities too short) to round by a "
                f"{corner_radius * 1e3:g} mm fillet: round it in the drawing"
            )
        out.append(nxt)
    try:
        p = Path(tuple(q.section for q in out), position_tol=max(tolerance, 1e-9), tangent_tol=tangent_tol)
    except ValueError as exc:  # pragma: no cover - the chain and corners were checked above
        raise ProfileFileError(f"{file}: {exc}") from None
    return DxfDrawing(p, tuple(q.handle for q in out), tuple(notes))


def write_dxf_drawing(path: Path, file: str | os.PathLike[str], units: str = "mm") -> FilePath:
    """Write ``path``'s sections as DXF entities (LINE, ARC, ELLIPSE, SPLINE through points),
    in ``units`` ("mm" or "m", recorded in ``$INSUNITS``), atomically; return the file."""
    import io

    import ezdxf
    from ezdxf import units as dxf_units

    from polishbot.io.atomic import write_text_atomic

    if units not in ("mm", "m"):
        raise ValueError(f"units must be 'mm' or 'm', got {units!r}")
    f = 1e3 if units == "mm" else 1.0
    doc = ezdxf.new()  # type: ignore[attr-defined]
    doc.units = dxf_units.MM if units == "mm" else dxf_units.M
    msp = doc.modelspace()
    for sec in path.sections:
        if isinstance(sec, Line):
            msp.add_line((sec.start[0] * f, sec.start[1] * f), (sec.end[0] * f, sec.end[1] * f))
        elif isinstance(sec, CircularArc):
            a0, a1 = sec.start_angle, sec.start_angle + sec.sweep
            lo, hi = (a0, a1) if sec.sweep > 0 else (a1, a0)
            msp.add_arc(
                (sec.centre[0] * f, sec.centre[1] * f), sec.radius * f, math.degrees(lo), math.degrees(hi)
            )
        elif isinstance(sec, EllipticalArc):
            lo, hi = sorted((sec.t_start, sec.t_end))
            if sec.ax >= sec.by:
                major, ratio, shift = (sec.ax * f, 0.0, 0.0), sec.by / sec.ax, 0.0
            else:  # major axis along y: t' = t − π/2 in the entity's parameter
                major, ratio, shift = (0.0, sec.by * f, 0.0), sec.ax / sec.by, -0.5 * math.pi
            msp.add_ellipse(
                (sec.centre[0] * f, sec.centre[1] * f, 0.0), major_axis=major, ratio=ratio,
                start_param=lo + shift, end_param=hi + shift,
            )  # fmt: skip
        else:
            pts = sec.point(np.linspace(0.0, sec.length, max(int(sec.length / 0.002), 8)))
            msp.add_spline([(float(x) * f, float(y) * f) for x, y in pts])
    buf = io.StringIO()
    doc.write(buf)
    return write_text_atomic(file, buf.getvalue())
