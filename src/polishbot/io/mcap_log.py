"""A ROS 2 log in MCAP, written with ``mcap`` and ``mcap-ros2-support``: CDR-encoded messages of
the definitions in :mod:`polishbot.io.ros2_msgs`, readable by Foxglove, ``ros2 bag`` and
``mcap_ros2.reader`` without a ROS installation.

:class:`Ros2Log` knows messages, not polishbot's runs: it takes times in seconds and plain
numbers, and builds each message's fields (headers, stamps, quaternions) in one place.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import IO, Any

from polishbot.io.ros2_msgs import definition

__all__ = ["MARKER", "Ros2Log", "stamp"]

#: Marker types and actions used here (visualization_msgs/Marker's constants).
MARKER = {"LINE_STRIP": 4, "LINE_LIST": 5, "POINTS": 8, "TRIANGLE_LIST": 11, "ADD": 0, "DELETEALL": 3}


def stamp(t: float) -> dict[str, int]:
    """Return builtin_interfaces/Time for t [s] (t ≥ 0), to the nanosecond."""
    ns = round(t * 1e9)
    return {"sec": ns // 1_000_000_000, "nanosec": ns % 1_000_000_000}


def _ns(t: float) -> int:
    return round(t * 1e9)


def _header(t: float, frame: str) -> dict[str, Any]:
    return {"stamp": stamp(t), "frame_id": frame}


def _xyz(v: Sequence[float]) -> dict[str, float]:
    return {"x": float(v[0]), "y": float(v[1]), "z": float(v[2])}


def _quat(q: Sequence[float]) -> dict[str, float]:
    return {"x": float(q[0]), "y": float(q[1]), "z": float(q[2]), "w": float(q[3])}


def _rgba(c: Sequence[float]) -> dict[str, float]:
    return {"r": float(c[0]), "g": float(c[1]), "b": float(c[2]), "a": float(c[3])}


class Ros2Log:
    """An MCAP file being written (the ``ros2`` profile, zstd chunks); :meth:`finish` ends it.

    Every ``write_*`` takes the message's time t [s] (its log time, and its header stamp unless
    ``stamp_t`` is given) and counts the messages per topic in :attr:`counts`.
    """

    def __init__(self, stream: IO[bytes], metadata: dict[str, str] | None = None) -> None:
        from mcap_ros2.writer import Writer

        self._w = Writer(stream)
        self._schemas: dict[str, Any] = {}
        self.counts: dict[str, int] = {}
        if metadata:
            self._w.add_metadata("polishbot", dict(metadata))

    def write(self, topic: str, type_name: str, message: dict[str, Any], t: float) -> None:
        """Write ``message`` (a dict of the type's fields) on ``topic`` at t [s]."""
        schema = self._schemas.get(type_name)
        if schema is None:
            schema = self._w.register_msgdef(type_name, definition(type_name))
            self._schemas[type_name] = schema
        ns = _ns(t)
        self._w.write_message(topic, schema, message, log_time=ns, publish_time=ns)
        self.counts[topic] = self.counts.get(topic, 0) + 1

    def finish(self) -> None:
        """End the file (the summary and the index)."""
        self._w.finish()  # type: ignore[no-untyped-call]

    def write_string(self, topic: str, text: str, t: float) -> None:
        """std_msgs/String."""
        self.write(topic, "std_msgs/String", {"data": text}, t)

    def write_joint_state(
        self,
        topic: str,
        t: float,
        names: Sequence[str],
        position: Sequence[float],
        velocity: Sequence[float],
        effort: Sequence[float],
    ) -> None:
        """sensor_msgs/JointState (SI: m, rad, m/s, rad/s, N, N·m)."""
        msg = {
            "header": _header(t, ""),
            "name": list(names),
            "position": [float(v) for v in position],
            "velocity": [float(v) for v in velocity],
            "effort": [float(v) for v in effort],
        }
        self.write(topic, "sensor_msgs/JointState", msg, t)

    def write_tf(
        self,
        topic: str,
        t: float,
        frames: Sequence[tuple[str, str, Sequence[float], Sequence[float]]],
    ) -> None:
        """tf2_msgs/TFMessage of (parent, child, translation [m], quaternion (x, y, z, w))."""
        transforms = [
            {
                "header": _header(t, parent),
                "child_frame_id": child,
                "transform": {"translation": _xyz(xyz), "rotation": _quat(q)},
            }
            for parent, child, xyz, q in frames
        ]
        self.write(topic, "tf2_msgs/TFMessage", {"transforms": transforms}, t)

    def write_wrench(
        self, topic: str, t: float, frame: str, force: Sequence[float], torque: Sequence[float]
    ) -> None:
        """geometry_msgs/WrenchStamped [N, N·m]."""
        msg = {"header": _header(t, frame), "wrench": {"force": _xyz(force), "torque": _xyz(torque)}}
        self.write(topic, "geometry_msgs/WrenchStamped", msg, t)

    def write_range(
        self,
        topic: str,
        t: float,
        frame: str,
        field_of_view: float,
        min_range: float,
        max_range: float,
        value: float,
        stamp_t: float | None = None,
    ) -> None:
        """sensor_msgs/Range of an ultrasonic sensor [m, rad]: ``value`` +inf without an echo
        (REP 117); the header's stamp is ``stamp_t`` (when the reading was taken), the log time t
        (when it was delivered)."""
        msg = {
            "header": _header(t if stamp_t is None else stamp_t, frame),
            "radiation_type": 0,  # ULTRASOUND
            "field_of_view": float(field_of_view),
            "min_range": float(min_range),
            "max_range": float(max_range),
            "range": float(value) if math.isfinite(value) else math.inf,
        }
        self.write(topic, "sensor_msgs/Range", msg, t)

    def write_markers(self, topic: str, t: float, markers: Sequence[dict[str, Any]]) -> None:
        """visualization_msgs/MarkerArray of markers made by :meth:`marker`."""
        self.write(topic, "visualization_msgs/MarkerArray", {"markers": list(markers)}, t)

    @staticmethod
    def marker(
        t: float,
        frame: str,
        ns: str,
        marker_id: int,
        kind: str,
        points: Any,
        color: Sequence[float],
        width: float = 0.003,
        colors: Any = None,
        text: str = "",
    ) -> dict[str, Any]:
        """Return a visualization_msgs/Marker (ADD, forever) of ``kind`` (a :data:`MARKER` name)
        through ``points`` (n, 3) [m], one ``color`` (r, g, b, a in [0, 1]) or one per point."""
        return {
            "header": _header(t, frame),
            "ns": ns,
            "id": int(marker_id),
            "type": MARKER[kind],
            "action": MARKER["ADD"],
            "pose": {"position": _xyz((0.0, 0.0, 0.0)), "orientation": _quat((0.0, 0.0, 0.0, 1.0))},
            "scale": _xyz((width, width, width)),
            "color": _rgba(color),
            "lifetime": {"sec": 0, "nanosec": 0},
            "frame_locked": True,
            "points": [
                {"x": x, "y": y, "z": z}
                for x, y, z in (points.tolist() if hasattr(points, "tolist") else points)
            ],
            "colors": [] if colors is None else [_rgba(c) for c in colors],
            "text": text,
            "mesh_resource": "",
            "mesh_use_embedded_materials": False,
        }
