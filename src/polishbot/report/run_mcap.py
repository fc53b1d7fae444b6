"""The run's ROS 2 log, ``run.mcap``: the job as Foxglove, RViz and ``ros2 bag`` see a robot.

Topics (times: the job's clock from 0 s; SI units; frames those of ``polishbot export urdf``):

=========================  =================================  ===========================================
topic                      type                               content
=========================  =================================  ===========================================
/robot_description         std_msgs/String                    the URDF (its workpiece as /walls' mesh)
/tf_static                 tf2_msgs/TFMessage                 the fixed joints, once
/tf                        tf2_msgs/TFMessage                 the moving joints, at ``rate_hz``
/joint_states              sensor_msgs/JointState             d1, theta2, theta3 (= θ3 − θ2), mount,
                                                              deputy, at ``rate_hz``; efforts: the
                                                              motors' (F1, u2, u3), the mount's and the
                                                              deputy's 0 (not modelled during a pass)
/tool/wrench               geometry_msgs/WrenchStamped        the wall's force on the tool in base_link,
                                                              friction included, and its moment about
                                                              the tool's centre, at ``rate_hz``
/rangefinder_{1,2,3}/range sensor_msgs/Range                  every reading (ULTRASOUND, the beam's
                                                              field of view 2α, min and max range; +inf
                                                              without an echo), stamped when taken,
                                                              logged when delivered
/rangefinders/beams        visualization_msgs/MarkerArray     each reading's beam, face to echo (grey to
                                                              the largest range without an echo)
/walls                     visualization_msgs/MarkerArray     the drawing, the real wall and the
                                                              measured profile in the arm's plane; the
                                                              drawing revolved (the workpiece's mesh)
/removal                   visualization_msgs/MarkerArray     the removal over the surface, coloured by
                                                              its fraction of the largest, at the end
/force_control/mode        std_msgs/String                    the force controller's mode, at each change
/force_control/normal_force std_msgs/Float64                  the true contact normal force F_n [N], at
                                                              ``rate_hz`` (logged time; no header)
/force_control/set_point   std_msgs/Float64                   the force loop's set point F_ref [N]
/path_error                std_msgs/Float64                   the path error [m] (the log's)
=========================  =================================  ===========================================

With full coverage the passes follow on one clock, the deputy turning the workpiece between them.
Beside it the run folder holds ``foxglove_layout.json`` (:func:`foxglove_layout`), a layout for
Foxglove that shows these.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from typing import Any

import numpy as np

from polishbot import __version__
from polishbot.geometry.revolve import revolve_profile, thin_polyline
from polishbot.io.mcap_log import Ros2Log
from polishbot.io.urdf import (
    JOINT_NAMES,
    joint_transforms,
    shell_config_extent,
    urdf_joint_positions,
    urdf_joints,
    urdf_text,
)
from polishbot.sensing.array import READING
from polishbot.sim.coverage import CoverageResult
from polishbot.sim.job import JobResult
from polishbot.sim.job.scenario import Scenario
from polishbot.sim.loop.log import DEPUTY_LOG as DL
from polishbot.sim.loop.log import WRENCH

__all__ = [
    "DEFAULT_RATE_HZ",
    "robot_description",
    "write_description_mcap",
    "write_run_mcap",
    "write_run_mcap_file",
]

#: The rate of /joint_states, /tf and /tool/wrench [Hz].
DEFAULT_RATE_HZ = 100.0
_GREY = (0.55, 0.55, 0.55, 0.6)
_WALL_COLOURS = {
    "drawing": (0.2, 0.45, 0.9, 1.0),
    "real": (0.1, 0.1, 0.1, 1.0),
    "measured": (0.1, 0.7, 0.3, 1.0),
}
_BEAM_COLOURS = ((0.9, 0.2, 0.2, 1.0), (0.95, 0.6, 0.1, 1.0), (0.6, 0.2, 0.8, 1.0))


@dataclass(frozen=True)
class _Segment:
    """One stretch of the log on the job's clock: a pass from t0 at the shell's angle."""

    job: JobResult
    t0: float
    angle: float


def robot_description(result: JobResult | CoverageResult | Scenario) -> str:
    """Return the URDF of the run's robot (no mesh file: the workpiece is drawn by /walls)."""
    sc = result if isinstance(result, Scenario) else result.scenario
    d = sc.deputy
    sh = sc.shell
    return urdf_text(
        sc.robot,
        sc.sensing.geometry,
        deputy_inertia=d.inertia_kg_m2,
        deputy_torque_max=d.torque_max_N_m,
        deputy_speed_max=d.speed_max_rad_s,
        deputy_friction=d.friction_N_m_s,
        shell=shell_config_extent(sh.radius_m, sh.cylinder_length_m, sh.x0_m, sh.head_depth_m),
    )


def _segments(result: JobResult | CoverageResult) -> list[_Segment]:
    if isinstance(result, CoverageResult):
        return [
            _Segment(p, float(t0), float(a))
            for p, t0, a in zip(result.passes, result.start_times, result.angles, strict=True)
        ]
    return [_Segment(result, 0.0, 0.0)]


def _stride(dt: float, rate_hz: float) -> int:
    return max(1, round(1.0 / (rate_hz * dt)))


def _line(points: np.ndarray, step: float = 0.002) -> np.ndarray:
    """Return a polyline's points (n, 2) thinned to about ``step`` [m] apart, as (m, 3) at z = 0."""
    pts = thin_polyline(points, step)
    return np.column_stack([pts, np.zeros(len(pts))])


def _walls(result: JobResult | CoverageResult, first: JobResult) -> list[dict[str, Any]]:
    walls: list[tuple[str, np.ndarray]] = []
    if first.drawing is not None:
        walls.append(("drawing", first.drawing.vertices))
    else:
        walls.append(("drawing", first.trajectory.point))
    if first.real_wall is not None:
        walls.append(("real", first.real_wall.vertices))
    scan = getattr(first, "scan", None)
    if scan is not None:
        walls.append(("measured", scan.profile.points))
    markers = [
        Ros2Log.marker(0.0, "base_link", f"wall/{name}", i, "LINE_STRIP", _line(pts), _WALL_COLOURS[name])
        for i, (name, pts) in enumerate(walls)
    ]
    # The drawing revolved, the workpiece as the robot was told it (in the turning frame).
    prof = _line(walls[0][1], 0.01)[:, :2]
    verts, faces = revolve_profile(prof, 48)
    markers.append(
        Ros2Log.marker(0.0, "workpiece", "workpiece", 0, "TRIANGLE_LIST", verts[faces].reshape(-1, 3),
                       (0.75, 0.75, 0.8, 0.25), width=1.0)
    )  # fmt: skip
    return markers


def _removal_markers(result: JobResult | CoverageResult, first: JobResult, t: float) -> list[dict[str, Any]]:
    traj = first.trajectory
    if isinstance(result, CoverageResult):
        s, phi, value = result.removal_map
    else:
        s, value = (np.asarray(v, dtype=np.float64) for v in result.removal)
        phi, value = np.zeros(1), value[:, None]
    if len(s) == 0 or value.size == 0:
        return []
    x = np.interp(s, traj.s, traj.point[:, 0])
    rho = np.interp(s, traj.s, traj.point[:, 1])
    xx, pp = np.meshgrid(x, phi, indexing="ij")
    rr = np.meshgrid(rho, phi, indexing="ij")[0]
    pts = np.column_stack([xx.ravel(), (rr * np.cos(pp)).ravel(), (rr * np.sin(pp)).ravel()])
    top = float(np.max(value))
    frac = value.ravel() / top if top > 0 else np.zeros(value.size)
    colours = np.column_stack([frac, 0.3 + 0.5 * frac * (1 - frac), 1.0 - frac, np.ones(len(frac))])
    return [Ros2Log.marker(t, "workpiece", "removal", 0, "POINTS", pts, (1, 1, 1, 1), 0.006, colours)]


def write_run_mcap(
    stream: Any, result: JobResult | CoverageResult, rate_hz: float = DEFAULT_RATE_HZ
) -> dict[str, int]:
    """Write the run's MCAP log to the binary ``stream`` (see the module); return the message
    counts per topic."""
    sc = result.scenario
    segs = _segments(result)
    first = segs[0].job
    urdf = robot_description(result)
    joints = urdf_joints(urdf)
    moving = [j for j in joints if j.kind != "fixed"]
    log = Ros2Log(stream, {"polishbot_version": __version__, "seed": str(sc.seed)})
    _write_description(log, urdf, joints)
    log.write_markers("/walls", 0.0, _walls(result, first))
    spec = sc.sensing.sensor
    fov = 2.0 * spec.beam_half_angle
    mode = None
    t_end = 0.0
    for seg in segs:
        mode, t_end = _write_pass(log, seg, moving, rate_hz, fov, spec.min_range, spec.max_range, mode)
    if isinstance(result, CoverageResult):
        for move in result.moves:
            _write_move(log, move, moving, rate_hz)
    log.write_markers("/removal", t_end, _removal_markers(result, first, t_end))
    log.finish()
    return dict(log.counts)


def _write_description(log: Ros2Log, urdf: str, joints: list[Any]) -> None:
    log.write_string("/robot_description", urdf, 0.0)
    static = []
    for j in joints:
        if j.kind == "fixed":
            xyz, quat = joint_transforms(j, [0.0])
            static.append((j.parent, j.child, xyz[0], quat[0]))
    log.write_tf("/tf_static", 0.0, static)


def write_description_mcap(path: str | os.PathLike[str], scenario: Scenario) -> dict[str, int]:
    """Write an MCAP with the robot alone (/robot_description, /tf_static): the log of a job that
    stopped before it moved (a scan that found no wall)."""
    urdf = robot_description(scenario)
    with open(path, "wb") as fh:
        log = Ros2Log(fh, {"polishbot_version": __version__, "seed": str(scenario.seed)})
        _write_description(log, urdf, urdf_joints(urdf))
        log.finish()
        return dict(log.counts)


def _write_pass(
    log: Ros2Log, seg: _Segment, moving: list[Any], rate_hz: float, fov: float,
    min_range: float, max_range: float, mode: str | None,
) -> tuple[str | None, float]:  # fmt: skip
    lg = seg.job.log
    n = len(lg.t)
    dt = float(lg.t[1] - lg.t[0]) if n > 1 else 1e-3
    idx = np.arange(0, n, _stride(dt, rate_hz))
    if idx[-1] != n - 1:
        idx = np.append(idx, n - 1)
    t = lg.t[idx] + seg.t0
    mount_full = lg.mount_angle if lg.mount_angle is not None else np.full(n, math.pi / 2)
    mount_rate = np.gradient(np.unwrap(mount_full), dt) if n > 1 else np.zeros(n)
    qd = lg.qd if lg.qd is not None else np.zeros((n, 3))
    # The shell's angle: the pass's, or the deputy body's in the loop (the spiral).
    dep = lg.deputy
    shell = dep[idx, DL.phi] if dep is not None else seg.angle
    shell_rate = dep[idx, DL.rate] if dep is not None else np.zeros(len(idx))
    shell_torque = dep[idx, DL.torque] if dep is not None else np.zeros(len(idx))
    pos = urdf_joint_positions(lg.q[idx], mount_full[idx], shell)
    vel = np.column_stack([qd[idx, 0], qd[idx, 1], qd[idx, 2] - qd[idx, 1], mount_rate[idx], shell_rate])
    eff = np.column_stack([lg.u[idx], np.zeros(len(idx)), shell_torque])
    by_name = {name: pos[:, i] for i, name in enumerate(JOINT_NAMES)}
    tfs = [joint_transforms(j, by_name[j.name]) for j in moving]
    wrench = lg.contact_wrench if lg.contact_wrench is not None else np.zeros((n, 3))
    m = len(idx)
    zeros = np.zeros(m)
    joint_states = log.encode_joint_states(t, JOINT_NAMES, pos, vel, eff)
    tf_msgs = log.encode_tfs(
        t, [(j.parent, j.child) for j in moving], np.stack([x for x, _ in tfs], axis=1),
        np.stack([q for _, q in tfs], axis=1),
    )  # fmt: skip
    w = wrench[idx]
    force = np.column_stack([w[:, WRENCH.fx], w[:, WRENCH.fy], zeros])
    torque = np.column_stack([zeros, zeros, w[:, WRENCH.moment]])
    wrenches = log.encode_wrenches(t, "base_link", force, torque)
    ref = lg.force_ref if lg.force_ref is not None else np.zeros(n)
    log.add_interleaved(
        [("/joint_states", "sensor_msgs/JointState", joint_states), ("/tf", "tf2_msgs/TFMessage", tf_msgs),
         ("/tool/wrench", "geometry_msgs/WrenchStamped", wrenches),
         ("/force_control/normal_force", "std_msgs/Float64", log.encode_float64s(lg.normal_force[idx])),
         ("/force_control/set_point", "std_msgs/Float64", log.encode_float64s(ref[idx])),
         ("/path_error", "std_msgs/Float64", log.encode_float64s(lg.path_error[idx]))],
        t,
    )  # fmt: skip
    # The force controller's mode at each change (from the mode the last pass ended in).
    modes = np.asarray(lg.force_mode)
    if len(modes):
        changed = np.flatnonzero(np.concatenate([[modes[0] != mode], modes[1:] != modes[:-1]]))
        encoded = {md: log.encode_string(md) for md in np.unique(modes[changed]).tolist()}
        data = [encoded[md] for md in modes[changed].tolist()]
        log.add_all("/force_control/mode", "std_msgs/String", data, lg.t[changed] + seg.t0)
        mode = str(modes[-1])
    if lg.readings is not None and len(lg.readings):
        _write_readings(log, lg.readings, seg.t0, fov, min_range, max_range)
    return mode, float(t[-1])


def _write_readings(
    log: Ros2Log, readings: np.ndarray, t0: float, fov: float, min_range: float, max_range: float
) -> None:
    """Write each reading's Range and its beam (face to echo, grey to the largest range without
    one), in the log's order, delivered at its delivery time, stamped when taken."""
    taken, delivered = readings[:, READING.taken] + t0, readings[:, READING.delivered] + t0
    sensor = readings[:, READING.sensor].astype(np.int64)
    value = readings[:, READING.range]
    hit = np.isfinite(value)
    reach = np.where(hit, value, max_range)
    face = readings[:, [READING.face_x, READING.face_y]]
    axis = readings[:, [READING.axis_x, READING.axis_y]]
    end = face + reach[:, None] * axis
    points = np.zeros((len(readings), 2, 3))
    points[:, 0, :2], points[:, 1, :2] = face, end
    colours = np.where(hit[:, None], np.array(_BEAM_COLOURS)[sensor], np.array(_GREY))
    beams = log.encode_line_markers(delivered, "base_link", "beam", sensor, points, colours, 0.002)
    ranges: list[bytes] = [b""] * len(readings)
    for i in range(3):
        rows = np.flatnonzero(sensor == i)
        data = log.encode_ranges(taken[rows], f"rangefinder_{i + 1}", fov, min_range, max_range, value[rows])
        for r, d in zip(rows.tolist(), data, strict=True):
            ranges[r] = d
    topics = [(f"/rangefinder_{i + 1}/range", "sensor_msgs/Range") for i in range(3)]
    topics.append(("/rangefinders/beams", "visualization_msgs/MarkerArray"))
    # Each reading's Range, then its beam, both at its delivery.
    which = np.column_stack([sensor, np.full(len(sensor), 3)]).reshape(-1)
    data = [d for pair in zip(ranges, beams, strict=True) for d in pair]
    log.add_mixed(topics, which, data, np.repeat(delivered, 2))


def _write_move(log: Ros2Log, move: Any, moving: list[Any], rate_hz: float) -> None:
    """Write a deputy body's index move: the deputy's joint state and the workpiece's frame."""
    if len(move.t) < 2:
        return
    dt = float(move.t[1] - move.t[0])
    idx = np.arange(0, len(move.t), _stride(dt, rate_hz))
    deputy = next(j for j in moving if j.name == "deputy")
    rate = np.gradient(move.angle, dt)
    xyz, quat = joint_transforms(deputy, move.angle[idx])
    t = np.asarray(move.t, dtype=np.float64)[idx]
    col = [np.asarray(v, dtype=np.float64)[idx][:, None] for v in (move.angle, rate, move.torque)]
    states = log.encode_joint_states(t, ["deputy"], *col)
    tfs = log.encode_tfs(t, [(deputy.parent, deputy.child)], xyz[:, None, :], quat[:, None, :])
    log.add_interleaved(
        [("/joint_states", "sensor_msgs/JointState", states), ("/tf", "tf2_msgs/TFMessage", tfs)], t
    )


def write_run_mcap_file(path: str | os.PathLike[str], result: JobResult | CoverageResult) -> dict[str, int]:
    """Write the run's MCAP log to the file ``path``; return the counts per topic."""
    with open(path, "wb") as fh:
        return write_run_mcap(fh, result)


def foxglove_layout() -> dict[str, Any]:
    """Return a Foxglove layout (its JSON, as Foxglove's "Import layout" takes it) for a run's
    ``run.mcap``: a 3D panel following ``world`` with the robot (from /robot_description), the
    walls, the beams and the removal; a plot of the contact force against its set point; a plot
    of the path error [m]; a plot of the three rangefinders' ranges."""

    def plot(title: str, paths: list[tuple[str, str]]) -> dict[str, Any]:
        return {
            "title": title,
            "paths": [
                {"value": value, "label": label, "enabled": True, "timestampMethod": "receiveTime"}
                for value, label in paths
            ],
            "showLegend": True,
            "isSynced": True,
            "xAxisVal": "timestamp",
        }

    return {
        "configById": {
            "3D!robot": {
                "followTf": "world",
                "scene": {"enableStats": False},
                "topics": {
                    "/walls": {"visible": True},
                    "/rangefinders/beams": {"visible": True},
                    "/removal": {"visible": True},
                },
                "layers": {
                    "grid": {"layerId": "foxglove.Grid", "visible": True, "frameId": "world", "size": 4},
                    "urdf": {
                        "layerId": "foxglove.Urdf",
                        "visible": True,
                        "sourceType": "topic",
                        "topic": "/robot_description",
                    },
                },
            },
            "Plot!force": plot(
                "contact force against its set point [N]",
                [("/force_control/normal_force.data", "F_n"), ("/force_control/set_point.data", "F_ref")],
            ),
            "Plot!path": plot("path error [m]", [("/path_error.data", "path error")]),
            "Plot!ranges": plot(
                "rangefinders [m]",
                [(f"/rangefinder_{k}/range.range", f"rangefinder {k}") for k in (1, 2, 3)],
            ),
        },
        "globalVariables": {},
        "userNodes": {},
        "playbackConfig": {"speed": 1},
        "layout": {
            "direction": "row",
            "first": "3D!robot",
            "second": {
                "direction": "column",
                "first": "Plot!force",
                "second": {"direction": "column", "first": "Plot!path", "second": "Plot!ranges"},
                "splitPercentage": 40,
            },
            "splitPercentage": 60,
        },
    }
