"""The robot and its workpiece as URDF, for the tools of the robotics world (Pinocchio, RViz,
Foxglove, MoveIt).

The tree (SI; frame names in ``code``)::

    world                      z up, as ROS and Foxglove expect
    └─ base_link               polishbot's frame: x the shell's axis, y up (gravity along −y);
       │                       turned +90° about x from world, so that base y is world z
       ├─ d1        prismatic  along +x                         → big_arm
       │  ├─ theta2 revolute   about +z at (l1, 0, 0)           → forearm
       │  │  └─ theta3 revolute about +z at (l2, 0, 0)          → wrist
       │  │     └─ (fixed) at (l3, 0, 0)                        → tool  (the tool sphere's centre)
       │  ├─ (fixed) sensor 1's face, x along its beam (+y)     → rangefinder_1
       │  └─ mount  revolute   about +z at (l1 + l0, a, 0)      → sensor_mount
       │     ├─ (fixed) at +ψ/2, b along the beam               → rangefinder_2
       │     └─ (fixed) at −ψ/2, b along the beam               → rangefinder_3
       └─ deputy    continuous about +x                         → workpiece (the inner wall's mesh)

URDF joints are relative, polishbot's angles absolute (from the x axis): the joint positions are
``d1 = d1``, ``theta2 = θ2`` and ``theta3 = θ3 − θ2`` (:func:`urdf_joint_positions`), and the
joint efforts are the motor forces (F1, u2, u3) of :func:`polishbot.robot.motor_forces`. The
mount's position is its servo angle φ from the x axis (sensors 2 and 3 look along φ ± ψ/2), the
deputy's the shell's angle about x. Each rangefinder's frame has its x axis along the beam, as
``sensor_msgs/Range`` wants.

The masses are the model's point masses at the link ends (as eqs. (2)–(4) lump them), each
given the inertia of a small solid sphere of radius :data:`POINT_MASS_RADIUS` about its centre,
so that every moving link is a body a physics engine accepts (MuJoCo refuses a zero inertia):
that adds (2/5)·m·ρ² about z to the forearm's and the wrist's rotations (:func:`added_mass_matrix`;
on the default arm 0.008 % and 0.2 % of M(q)'s diagonal there). The sensor mount, which
polishbot does not model, is a :data:`MOUNT_MASS_KG` sphere of :data:`MOUNT_RADIUS_M` at its
joint. The workpiece link carries the deputy body: its rotor and the shell as a thin-walled
cylinder about x of the shell's radius and length, centred on the shell, its mass such that its
inertia about x is the deputy's, ``inertia_kg_m2``, exactly (m·R²; about y and z
m·(R²/2 + L²/12)). URDF has no gravity:
with world z up, a loader's default (0, 0, −9.81) m/s² is polishbot's g = 9.81 m/s² along −y;
for another ``g``, set it in the loader. The limits carry ranges, efforts and velocities
(:class:`~polishbot.robot.RobotParams`); theta3's range is the box that holds the absolute
wrist range for every forearm angle in range, which URDF cannot express exactly. The mount's
servo is not modelled (polishbot aims it at once): its limits are nominal.
"""

from __future__ import annotations

import math
import os
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path as FilePath
from typing import Any

import numpy as np

from polishbot import __version__
from polishbot.robot import RobotParams
from polishbot.sensing import ArrayGeometry

__all__ = [
    "JOINT_NAMES",
    "MOUNT_EFFORT_N_M",
    "MOUNT_MASS_KG",
    "MOUNT_RADIUS_M",
    "MOUNT_VELOCITY_RAD_S",
    "POINT_MASS_RADIUS",
    "JointFrame",
    "UrdfFiles",
    "added_mass_matrix",
    "joint_transforms",
    "shell_config_extent",
    "shell_extent",
    "urdf_joint_positions",
    "urdf_joints",
    "urdf_text",
    "workpiece_mesh_stl",
    "write_urdf",
]

#: The moving joints, in the order of :func:`urdf_joint_positions`.
JOINT_NAMES = ("d1", "theta2", "theta3", "mount", "deputy")
#: The mount servo's nominal limits (not modelled by polishbot's loop).
MOUNT_EFFORT_N_M = 2.0
MOUNT_VELOCITY_RAD_S = 10.0
#: The radius [m] of the solid sphere whose inertia each point mass of the arm gets.
POINT_MASS_RADIUS = 0.005
#: The sensor mount's head, not in polishbot's model: a solid sphere [kg], [m].
MOUNT_MASS_KG = 0.05
MOUNT_RADIUS_M = 0.01


def urdf_joint_positions(q: Any, mount_angle: Any = math.pi / 2, shell_angle: Any = 0.0) -> np.ndarray:
    """Return the URDF's joint positions (d1, theta2, theta3, mount, deputy), shape (5,) or
    (N, 5), from polishbot's q = (d1, θ2, θ3) with absolute angles: theta3 = θ3 − θ2."""
    qa = np.asarray(q, dtype=np.float64)
    d1, th2, th3 = qa[..., 0], qa[..., 1], qa[..., 2]
    mount = np.broadcast_to(np.asarray(mount_angle, dtype=np.float64), d1.shape)
    deputy = np.broadcast_to(np.asarray(shell_angle, dtype=np.float64), d1.shape)
    return np.stack([d1, th2, th3 - th2, mount, deputy], axis=-1)


def _f(v: float) -> str:
    return repr(float(v))


def _xyz(*v: float) -> str:
    return " ".join(_f(x) for x in v)


def _origin(parent: ET.Element, xyz: tuple[float, float, float], rpy: tuple[float, float, float]) -> None:
    ET.SubElement(parent, "origin", xyz=_xyz(*xyz), rpy=_xyz(*rpy))


def _sphere(mass: float, radius: float) -> tuple[float, float, float]:
    """Return a solid sphere's principal inertias [kg·m²]."""
    i = 0.4 * mass * radius * radius
    return i, i, i


def added_mass_matrix(params: RobotParams) -> np.ndarray:
    """Return what the URDF's spheres add to polishbot's M(q) in its coordinates (d1, θ2, θ3
    absolute): the forearm's and the wrist's sphere inertias about z on θ2 and θ3, and the sensor
    mount's mass on d1 (it rides the big arm); constant in q."""
    return np.diag(
        [MOUNT_MASS_KG, _sphere(params.m2, POINT_MASS_RADIUS)[2], _sphere(params.m3, POINT_MASS_RADIUS)[2]]
    )


def _inertial(
    link: ET.Element, mass: float, at: tuple[float, float, float],
    inertia: tuple[float, float, float] = (0.0, 0.0, 0.0),
) -> None:  # fmt: skip
    el = ET.SubElement(link, "inertial")
    _origin(el, at, (0.0, 0.0, 0.0))
    ET.SubElement(el, "mass", value=_f(mass))
    ixx, iyy, izz = inertia
    ET.SubElement(el, "inertia", ixx=_f(ixx), ixy="0", ixz="0", iyy=_f(iyy), iyz="0", izz=_f(izz))


def _visual(
    link: ET.Element,
    shape: str,
    attrs: dict[str, str],
    xyz: tuple[float, float, float],
    rpy: tuple[float, float, float],
    material: str,
) -> None:
    el = ET.SubElement(link, "visual")
    _origin(el, xyz, rpy)
    geo = ET.SubElement(el, "geometry")
    ET.SubElement(geo, shape, attrs)
    ET.SubElement(el, "material", name=material)


def _joint(
    robot: ET.Element,
    name: str,
    kind: str,
    parent: str,
    child: str,
    xyz: tuple[float, float, float] = (0.0, 0.0, 0.0),
    rpy: tuple[float, float, float] = (0.0, 0.0, 0.0),
    axis: tuple[float, float, float] | None = None,
    limit: dict[str, float] | None = None,
    damping: float | None = None,
) -> None:
    j = ET.SubElement(robot, "joint", name=name, type=kind)
    ET.SubElement(j, "parent", link=parent)
    ET.SubElement(j, "child", link=child)
    _origin(j, xyz, rpy)
    if axis is not None:
        ET.SubElement(j, "axis", xyz=_xyz(*axis))
    if limit is not None:
        ET.SubElement(j, "limit", {k: _f(v) for k, v in limit.items()})
    if damping is not None:
        ET.SubElement(j, "dynamics", damping=_f(damping), friction="0")


def urdf_text(
    params: RobotParams,
    geometry: ArrayGeometry | None = None,
    deputy_inertia: float = 5.0,
    deputy_torque_max: float = 40.0,
    deputy_speed_max: float = 1.0,
    deputy_friction: float = 0.5,
    mesh_filename: str | None = None,
    name: str = "polishbot",
    shell: tuple[float, float, float] = (0.313, 1.163, 0.5),
) -> str:
    """Return the URDF of the arm, its rangefinders and the deputy body (see the module).

    ``shell``: the workpiece's radius, length along x and near pole's x [m], where the deputy
    body's mass lies (:func:`shell_extent`, :func:`shell_config_extent`).

    ``mesh_filename``: the workpiece's inner wall (an STL, :func:`workpiece_mesh_stl`), as the
    URDF should reference it (relative to the URDF's folder, or a ``package://`` or ``file://``
    URI); None leaves the workpiece link without a visual.
    """
    p = params
    g = geometry or ArrayGeometry()
    robot = ET.Element("robot", name=name)
    robot.append(
        ET.Comment(
            f" written by polishbot {__version__}: SI units; polishbot's absolute angles map to the "
            "joints as theta2 = θ2, theta3 = θ3 − θ2; gravity along −y of base_link (−z of world) "
        )
    )
    for mat, rgba in (
        ("steel", "0.6 0.62 0.66 1"),
        ("blue", "0.2 0.4 0.8 1"),
        ("orange", "0.95 0.55 0.1 1"),
        ("sensor", "0.1 0.7 0.3 1"),
        ("shell", "0.75 0.75 0.8 0.35"),
    ):
        m = ET.SubElement(robot, "material", name=mat)
        ET.SubElement(m, "color", rgba=rgba)
    zero = (0.0, 0.0, 0.0)
    along_x = (0.0, math.pi / 2, 0.0)  # a cylinder's axis (z) turned onto x
    for link_name in ("world", "base_link"):
        ET.SubElement(robot, "link", name=link_name)
    _joint(robot, "world_to_base", "fixed", "world", "base_link", rpy=(math.pi / 2, 0.0, 0.0))

    big = ET.SubElement(robot, "link", name="big_arm")
    _inertial(big, p.m1, (p.l1, 0.0, 0.0), _sphere(p.m1, POINT_MASS_RADIUS))
    w = 0.04
    _visual(big, "box", {"size": _xyz(p.l1, w, w)}, (0.5 * p.l1, 0.0, 0.0), zero, "steel")
    _joint(
        robot, "d1", "prismatic", "base_link", "big_arm", axis=(1.0, 0.0, 0.0),
        limit={"lower": p.d1_range[0], "upper": p.d1_range[1], "effort": p.f1_max, "velocity": p.v1_max},
        damping=p.c1,
    )  # fmt: skip

    fore = ET.SubElement(robot, "link", name="forearm")
    _inertial(fore, p.m2, (p.l2, 0.0, 0.0), _sphere(p.m2, POINT_MASS_RADIUS))
    fore_shape = {"radius": "0.015", "length": _f(p.l2)}
    _visual(fore, "cylinder", fore_shape, (0.5 * p.l2, 0.0, 0.0), along_x, "blue")
    _joint(
        robot, "theta2", "revolute", "big_arm", "forearm", xyz=(p.l1, 0.0, 0.0), axis=(0.0, 0.0, 1.0),
        limit={"lower": p.theta2_range[0], "upper": p.theta2_range[1], "effort": p.tau2_max,
               "velocity": p.w2_max},
        damping=p.c2,
    )  # fmt: skip

    wrist = ET.SubElement(robot, "link", name="wrist")
    _inertial(wrist, p.m3, (p.l3, 0.0, 0.0), _sphere(p.m3, POINT_MASS_RADIUS))
    wrist_shape = {"radius": "0.012", "length": _f(p.l3)}
    _visual(wrist, "cylinder", wrist_shape, (0.5 * p.l3, 0.0, 0.0), along_x, "blue")
    lo3 = p.theta3_range[0] - p.theta2_range[1]
    hi3 = p.theta3_range[1] - p.theta2_range[0]
    _joint(
        robot, "theta3", "revolute", "forearm", "wrist", xyz=(p.l2, 0.0, 0.0), axis=(0.0, 0.0, 1.0),
        limit={"lower": lo3, "upper": hi3, "effort": p.tau3_max, "velocity": p.w3_max},
        damping=p.c3,
    )  # fmt: skip

    tool = ET.SubElement(robot, "link", name="tool")
    _visual(tool, "sphere", {"radius": _f(p.r)}, zero, zero, "orange")
    _joint(robot, "tool_joint", "fixed", "wrist", "tool", xyz=(p.l3, 0.0, 0.0))

    sensor_len = max(g.b, 0.01)
    # Each rangefinder's frame at its face, x along the beam; the body drawn behind the face.
    body = {"radius": "0.008", "length": _f(sensor_len)}
    body_at = (-0.5 * sensor_len, 0.0, 0.0)
    r1 = ET.SubElement(robot, "link", name="rangefinder_1")
    _visual(r1, "cylinder", body, body_at, along_x, "sensor")
    _joint(
        robot, "rangefinder_1_joint", "fixed", "big_arm", "rangefinder_1",
        xyz=(p.l1 + g.sensor1_x, g.b, 0.0), rpy=(0.0, 0.0, math.pi / 2),
    )  # fmt: skip
    mount = ET.SubElement(robot, "link", name="sensor_mount")
    _inertial(mount, MOUNT_MASS_KG, zero, _sphere(MOUNT_MASS_KG, MOUNT_RADIUS_M))
    _visual(mount, "sphere", {"radius": _f(MOUNT_RADIUS_M)}, zero, zero, "sensor")
    _joint(
        robot, "mount", "revolute", "big_arm", "sensor_mount", xyz=(p.l1 + g.l0, g.a, 0.0),
        axis=(0.0, 0.0, 1.0),
        limit={"lower": -math.pi, "upper": math.pi, "effort": MOUNT_EFFORT_N_M,
               "velocity": MOUNT_VELOCITY_RAD_S},
    )  # fmt: skip
    for k, sign in ((2, 1.0), (3, -1.0)):
        half = sign * 0.5 * g.psi
        link = ET.SubElement(robot, "link", name=f"rangefinder_{k}")
        _visual(link, "cylinder", body, body_at, along_x, "sensor")
        _joint(
            robot, f"rangefinder_{k}_joint", "fixed", "sensor_mount", f"rangefinder_{k}",
            xyz=(g.b * math.cos(half), g.b * math.sin(half), 0.0), rpy=(0.0, 0.0, half),
        )  # fmt: skip

    wp = ET.SubElement(robot, "link", name="workpiece")
    # The deputy's rotor and shell: a thin-walled cylinder about x whose inertia about x is the
    # deputy's (see the module).
    rad, length, x0 = shell
    m_wp = deputy_inertia / (rad * rad)
    i_side = m_wp * (0.5 * rad * rad + length * length / 12.0)
    _inertial(wp, m_wp, (x0 + 0.5 * length, 0.0, 0.0), (deputy_inertia, i_side, i_side))
    if mesh_filename is not None:
        _visual(wp, "mesh", {"filename": mesh_filename}, zero, zero, "shell")
    _joint(
        robot, "deputy", "continuous", "base_link", "workpiece", axis=(1.0, 0.0, 0.0),
        limit={"effort": deputy_torque_max, "velocity": deputy_speed_max}, damping=deputy_friction,
    )  # fmt: skip
    ET.indent(robot)
    return '<?xml version="1.0"?>\n' + ET.tostring(robot, encoding="unicode") + "\n"


def workpiece_mesh_stl(points: Any, segments: int = 64) -> bytes:
    """Return the inner wall of the profile ``points`` (n, 2) [m] revolved about x, as binary STL
    (written with trimesh), its normals into the shell."""
    import trimesh

    from polishbot.geometry.revolve import revolve_profile

    verts, faces = revolve_profile(np.asarray(points, dtype=np.float64), segments)
    mesh = trimesh.Trimesh(vertices=verts, faces=faces, process=False)
    data = mesh.export(file_type="stl")
    assert isinstance(data, bytes)
    return data


@dataclass(frozen=True)
class UrdfFiles:
    """What :func:`write_urdf` wrote: the URDF, and the workpiece's mesh (or None)."""

    urdf: FilePath
    mesh: FilePath | None


def write_urdf(
    path: str | os.PathLike[str],
    urdf: str,
    mesh: bytes | None = None,
) -> UrdfFiles:
    """Write ``urdf`` to ``path`` and ``mesh`` (STL bytes) beside it as ``<stem>_workpiece.stl``,
    each atomically, the mesh first. The URDF should reference the mesh by
    :func:`mesh_name_for` (relative to its folder)."""
    from polishbot.io.atomic import write_bytes_atomic, write_text_atomic

    target = FilePath(path)
    mesh_path = None
    if mesh is not None:
        mesh_path = target.with_name(mesh_name_for(target))
        write_bytes_atomic(mesh_path, mesh)
    write_text_atomic(target, urdf)
    return UrdfFiles(target, mesh_path)


def mesh_name_for(urdf_path: str | os.PathLike[str]) -> str:
    """Return the file name of the workpiece mesh written beside the URDF at ``urdf_path``."""
    return f"{FilePath(urdf_path).stem}_workpiece.stl"


@dataclass(frozen=True)
class JointFrame:
    """One joint of a URDF: its name, type, parent and child links, origin (xyz [m], rpy [rad])
    and axis."""

    name: str
    kind: str
    parent: str
    child: str
    xyz: tuple[float, float, float]
    rpy: tuple[float, float, float]
    axis: tuple[float, float, float]


def _triple(el: ET.Element | None, key: str, default: str) -> tuple[float, float, float]:
    text = default if el is None else el.get(key, default)
    a, b, c = (float(v) for v in text.split())
    return a, b, c


def urdf_joints(urdf: str) -> list[JointFrame]:
    """Return the joints of the URDF text ``urdf`` in document order (the transforms of the MCAP
    log's ``/tf`` come from them, so that they agree with the URDF by construction)."""
    root = ET.fromstring(urdf)
    out = []
    for j in root.iter("joint"):
        parent, child = j.find("parent"), j.find("child")
        assert parent is not None and child is not None
        origin = j.find("origin")
        out.append(
            JointFrame(
                j.get("name", ""),
                j.get("type", ""),
                parent.get("link", ""),
                child.get("link", ""),
                _triple(origin, "xyz", "0 0 0"),
                _triple(origin, "rpy", "0 0 0"),
                _triple(j.find("axis"), "xyz", "1 0 0"),
            )
        )
    return out


def joint_transforms(joint: JointFrame, position: Any) -> tuple[np.ndarray, np.ndarray]:
    """Return the child's pose in the parent's frame at the joint positions ``position`` (N,)
    [m or rad]: translations (N, 3) [m] and rotations as quaternions (N, 4), (x, y, z, w)."""
    from scipy.spatial.transform import Rotation

    pos = np.atleast_1d(np.asarray(position, dtype=np.float64))
    origin = Rotation.from_euler("xyz", joint.rpy)  # URDF rpy: fixed axes x, y, z
    axis = np.asarray(joint.axis, dtype=np.float64)
    axis = axis / np.linalg.norm(axis)
    xyz = np.broadcast_to(np.asarray(joint.xyz, dtype=np.float64), (len(pos), 3))
    if joint.kind in ("revolute", "continuous"):
        rot = origin * Rotation.from_rotvec(pos[:, None] * axis)
        return xyz.copy(), rot.as_quat()
    quat = np.broadcast_to(origin.as_quat(), (len(pos), 4)).copy()
    if joint.kind == "prismatic":
        return xyz + pos[:, None] * origin.apply(axis), quat
    return xyz.copy(), quat


def shell_extent(points: Any) -> tuple[float, float, float]:
    """Return (largest radius, length along x, smallest x) [m] of a drawing's profile points
    (n, 2) [m], for :func:`urdf_text`'s ``shell``."""
    p = np.asarray(points, dtype=np.float64)
    x = p[:, 0]
    return float(np.max(np.abs(p[:, 1]))), float(np.max(x) - np.min(x)), float(np.min(x))


def shell_config_extent(
    radius: float, cylinder_length: float, x0: float, head_depth: float | None = None
) -> tuple[float, float, float]:
    """Return :func:`shell_extent` of the ``[shell]`` drawing (ellipsoidal heads, 2:1 unless
    ``head_depth`` says otherwise, and a cylinder) of these dimensions [m]."""
    from polishbot.geometry.shell import shell_inner_wall_path

    wall = shell_inner_wall_path(radius, cylinder_length, head_depth, x0)
    return shell_extent(wall.point(np.linspace(0.0, wall.length, 256)))
