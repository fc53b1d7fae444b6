"""A ROS 2 log in MCAP: CDR-encoded messages of the definitions in :mod:`polishbot.io.ros2_msgs`
(the ``ros2`` profile, zstd chunks), readable by Foxglove, ``ros2 bag`` and ``mcap_ros2.reader``
without a ROS installation.

:class:`Ros2Log` knows messages, not polishbot's runs: it takes times in seconds and plain
numbers, and builds each message's fields (headers, stamps, quaternions) in one place. The
messages are encoded here (:mod:`polishbot.io.cdr`), the many of one layout at once with numpy,
and written into the file's chunks by :class:`~polishbot.io.mcap_file.McapFile`;
``tests/io/test_mcap_log.py`` holds every message's bytes against mcap-ros2-support's encoder
of the same message.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import IO, Any

import numpy as np
import numpy.typing as npt

from polishbot import __version__
from polishbot.io.cdr import CdrBuffer
from polishbot.io.mcap_file import McapFile
from polishbot.io.ros2_msgs import definition, qos_profiles, schema_name

__all__ = ["MARKER", "Ros2Log", "nanoseconds", "stamp"]

Array = npt.NDArray[np.float64]
#: Marker types and actions used here (visualization_msgs/Marker's constants).
MARKER = {"LINE_STRIP": 4, "LINE_LIST": 5, "POINTS": 8, "TRIANGLE_LIST": 11, "ADD": 0, "DELETEALL": 3}


def stamp(t: float) -> dict[str, int]:
    """Return builtin_interfaces/Time for t [s] (t ≥ 0), to the nanosecond."""
    return {name: int(v) for name, v in _stamps(t).items()}


def nanoseconds(t: Any) -> npt.NDArray[np.int64]:
    """Return the times t [s] in nanoseconds (rounded half to even, as :func:`round`)."""
    return np.round(np.asarray(t, dtype=np.float64) * 1e9).astype(np.int64)


def _stamps(t: Any) -> dict[str, Any]:
    ns = nanoseconds(t)
    return {"sec": ns // 1_000_000_000, "nanosec": ns % 1_000_000_000}


def _header(buf: CdrBuffer, frame: str) -> CdrBuffer:
    """Lay out std_msgs/Header: its stamp in the slots "sec" and "nanosec"."""
    return buf.slot("sec", "i").slot("nanosec", "I").string(frame)


class Ros2Log:
    """An MCAP file being written (the ``ros2`` profile, zstd chunks); :meth:`finish` ends it.

    Every ``write_*`` takes the message's time t [s] (its log time, and its header stamp unless
    ``stamp_t`` is given) and counts the messages per topic in :attr:`counts`; the plural
    ``encode_*`` return the encoded messages of arrays of them, for :meth:`add`.
    """

    def __init__(self, stream: IO[bytes], metadata: dict[str, str] | None = None) -> None:
        from mcap.writer import LIBRARY_IDENTIFIER

        self._w = McapFile(stream, "ros2", f"polishbot/{__version__} {LIBRARY_IDENTIFIER}")
        self._schemas: dict[str, int] = {}
        self._channels: dict[str, int] = {}
        self.counts: dict[str, int] = {}
        if metadata:
            self._w.add_metadata("polishbot", dict(metadata))

    def _channel(self, topic: str, type_name: str) -> int:
        channel = self._channels.get(topic)
        if channel is None:
            schema = self._schemas.get(type_name)
            if schema is None:
                schema = self._w.register_schema(
                    schema_name(type_name), "ros2msg", definition(type_name).encode()
                )
                self._schemas[type_name] = schema
            qos = {"offered_qos_profiles": qos_profiles(topic)}
            channel = self._w.register_channel(topic, "cdr", schema, qos)
            self._channels[topic] = channel
        return channel

    def add(self, topic: str, type_name: str, data: bytes, t_ns: int) -> None:
        """Write one encoded message on ``topic`` at ``t_ns`` [ns]."""
        channel = self._channel(topic, type_name)
        self._w.add_message(channel, log_time=t_ns, data=data, publish_time=t_ns)
        self.counts[topic] = self.counts.get(topic, 0) + 1

    def add_all(self, topic: str, type_name: str, data: Sequence[bytes], t: Any) -> None:
        """Write encoded messages on ``topic`` at the times t [s], in order."""
        self.add_interleaved([(topic, type_name, data)], t)

    def add_interleaved(self, streams: Sequence[tuple[str, str, Sequence[bytes]]], t: Any) -> None:
        """Write the encoded messages of several topics at the times t [s]: at each time, the
        message of each ``(topic, type, messages)`` in turn."""
        times = np.atleast_1d(np.asarray(t, dtype=np.float64))
        for topic, _, data in streams:
            if len(data) != len(times):
                raise ValueError(f"{topic}: {len(data)} messages at {len(times)} times")
        for topic, type_name, _ in streams:  # opened and counted in their order, even with none
            self._channel(topic, type_name)
            self.counts.setdefault(topic, 0)
        # Row r of each stream in turn: the messages in time order, then stream order.
        data = [d for row in zip(*(x[2] for x in streams), strict=True) for d in row]
        which = np.tile(np.arange(len(streams)), len(times))
        self.add_mixed([(topic, type_name) for topic, type_name, _ in streams], which, data,
                       np.repeat(times, len(streams)))  # fmt: skip

    def add_mixed(self, topics: Sequence[tuple[str, str]], which: Any, data: Sequence[bytes], t: Any) -> None:
        """Write encoded messages in order, message k on the ``(topic, type)`` ``topics[which[k]]``
        at t[k] [s]; the topics' channels are opened in the order they first come."""
        which = np.asarray(which, dtype=np.int64).reshape(-1)
        if len(which) != len(data) or np.ndim(t) != 1 or len(t) != len(data):
            raise ValueError(f"{len(data)} messages with {len(which)} topic numbers at {np.size(t)} times")
        if len(which) and not (which.min() >= 0 and which.max() < len(topics)):
            raise ValueError(f"topic numbers must lie in [0, {len(topics)})")
        channels = np.zeros(len(topics), dtype=np.int64)
        counts = np.bincount(which, minlength=len(topics))
        used = np.flatnonzero(counts)
        first = [int(np.argmax(which == k)) for k in used.tolist()]  # (a few topics: no sort)
        for k in used[np.argsort(first)].tolist():
            topic, type_name = topics[k]
            channels[k] = self._channel(topic, type_name)
            self.counts[topic] = self.counts.get(topic, 0) + int(counts[k])
        self._w.add_messages(channels[which], nanoseconds(t), data)

    def finish(self) -> None:
        """End the file (the summary and the index)."""
        self._w.finish()

    # The messages, one at a time.

    def write_string(self, topic: str, text: str, t: float) -> None:
        """std_msgs/String."""
        self.add(topic, "std_msgs/String", self.encode_string(text), int(nanoseconds(t)))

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
        rows = [np.asarray(v, dtype=np.float64)[None, :] for v in (position, velocity, effort)]
        self.add_all(topic, "sensor_msgs/JointState", self.encode_joint_states([t], names, *rows), [t])

    def write_tf(
        self,
        topic: str,
        t: float,
        frames: Sequence[tuple[str, str, Sequence[float], Sequence[float]]],
    ) -> None:
        """tf2_msgs/TFMessage of (parent, child, translation [m], quaternion (x, y, z, w))."""
        pairs = [(parent, child) for parent, child, _, _ in frames]
        xyz = np.array([[f[2] for f in frames]], dtype=np.float64).reshape(1, len(frames), 3)
        quat = np.array([[f[3] for f in frames]], dtype=np.float64).reshape(1, len(frames), 4)
        self.add_all(topic, "tf2_msgs/TFMessage", self.encode_tfs([t], pairs, xyz, quat), [t])

    def write_wrench(
        self, topic: str, t: float, frame: str, force: Sequence[float], torque: Sequence[float]
    ) -> None:
        """geometry_msgs/WrenchStamped [N, N·m]."""
        f, m = np.array([force], dtype=np.float64), np.array([torque], dtype=np.float64)
        self.add_all(topic, "geometry_msgs/WrenchStamped", self.encode_wrenches([t], frame, f, m), [t])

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
        data = self.encode_ranges([t if stamp_t is None else stamp_t], frame, field_of_view, min_range,
                                  max_range, [value])  # fmt: skip
        self.add_all(topic, "sensor_msgs/Range", data, [t])

    def write_markers(self, topic: str, t: float, markers: Sequence[dict[str, Any]]) -> None:
        """visualization_msgs/MarkerArray of markers made by :meth:`marker`."""
        buf = CdrBuffer().put("I", len(markers))
        for mk in markers:
            _marker(buf, mk)
        self.add(topic, "visualization_msgs/MarkerArray", buf.encoded(), int(nanoseconds(t)))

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
        through ``points`` (n, 3) [m], one ``color`` (r, g, b, a in [0, 1]) or one per point: the
        message's fields, its points and colours as arrays (n, 3) and (n, 4)."""
        pts = np.asarray(points, dtype=np.float64).reshape(-1, 3)
        return {
            "header": {"stamp": stamp(t), "frame_id": frame},
            "ns": ns,
            "id": int(marker_id),
            "type": MARKER[kind],
            "action": MARKER["ADD"],
            "pose": {"position": _xyz((0.0, 0.0, 0.0)), "orientation": _quat((0.0, 0.0, 0.0, 1.0))},
            "scale": _xyz((width, width, width)),
            "color": _rgba(color),
            "lifetime": {"sec": 0, "nanosec": 0},
            "frame_locked": True,
            "points": pts,
            "colors": np.zeros((0, 4))
            if colors is None
            else np.asarray(colors, dtype=np.float64).reshape(-1, 4),
            "text": text,
            "mesh_resource": "",
            "mesh_use_embedded_materials": False,
        }

    # The messages, many of one layout at a time.

    @staticmethod
    def encode_string(text: str) -> bytes:
        """Return std_msgs/String."""
        return CdrBuffer().string(text).encoded()

    @staticmethod
    def encode_float64s(values: Any) -> list[bytes]:
        """Return std_msgs/Float64 of each of ``values``."""
        v = np.asarray(values, dtype=np.float64)
        return CdrBuffer().slot("v", "d").fill(len(v), {"v": v})

    @staticmethod
    def encode_joint_states(t: Any, names: Sequence[str], position: Array, velocity: Array,
                            effort: Array) -> list[bytes]:  # fmt: skip
        """Return sensor_msgs/JointState at the times t (n) of the joints ``names`` (k), their
        positions, velocities and efforts (n, k)."""
        k = len(names)
        buf = _header(CdrBuffer(), "").strings(list(names))
        for field in ("p", "v", "e"):
            buf.put("I", k)
            for j in range(k):
                buf.slot(f"{field}{j}", "d")
        values: dict[str, Any] = _stamps(t)
        for field, arr in (("p", position), ("v", velocity), ("e", effort)):
            for j in range(k):
                values[f"{field}{j}"] = arr[:, j]
        return buf.fill(len(values["sec"]), values)

    @staticmethod
    def encode_tfs(t: Any, frames: Sequence[tuple[str, str]], xyz: Array, quat: Array) -> list[bytes]:
        """Return tf2_msgs/TFMessage at the times t (n) of the transforms (parent, child) (m),
        their translations (n, m, 3) [m] and quaternions (x, y, z, w) (n, m, 4)."""
        buf = CdrBuffer().put("I", len(frames))
        values: dict[str, Any] = _stamps(t)
        for i, (parent, child) in enumerate(frames):
            _header(buf, parent).string(child)
            for c in range(3):
                buf.slot(f"t{i}{c}", "d")
                values[f"t{i}{c}"] = xyz[:, i, c]
            for c in range(4):
                buf.slot(f"q{i}{c}", "d")
                values[f"q{i}{c}"] = quat[:, i, c]
        return buf.fill(len(values["sec"]), values)

    @staticmethod
    def encode_wrenches(t: Any, frame: str, force: Array, torque: Array) -> list[bytes]:
        """Return geometry_msgs/WrenchStamped at the times t (n) [N (n, 3), N·m (n, 3)]."""
        buf = _header(CdrBuffer(), frame)
        values: dict[str, Any] = _stamps(t)
        for name, arr in (("f", force), ("m", torque)):
            for c in range(3):
                buf.slot(f"{name}{c}", "d")
                values[f"{name}{c}"] = arr[:, c]
        return buf.fill(len(values["sec"]), values)

    @staticmethod
    def encode_ranges(t: Any, frame: str, field_of_view: float, min_range: float, max_range: float,
                      values: Any) -> list[bytes]:  # fmt: skip
        """Return sensor_msgs/Range (ULTRASOUND) stamped t (n) with the ranges ``values`` (n) [m]
        (+inf without an echo)."""
        buf = _header(CdrBuffer(), frame).put("B", 0)
        buf.put("f", field_of_view).put("f", min_range).put("f", max_range).slot("range", "f")
        v = np.asarray(values, dtype=np.float64)
        return buf.fill(len(v), {**_stamps(t), "range": np.where(np.isfinite(v), v, math.inf)})

    @staticmethod
    def encode_line_markers(t: Any, frame: str, ns: str, ids: Any, points: Array, colours: Array,
                            width: float) -> list[bytes]:  # fmt: skip
        """Return visualization_msgs/MarkerArray of one LINE_STRIP each (as :meth:`marker`) at
        the times t (n): marker ``ids`` (n), ``points`` (n, m, 3) [m], ``colours`` (n, 4)."""
        n, m = points.shape[0], points.shape[1]
        buf = _header(CdrBuffer().put("I", 1), frame).string(ns).slot("id", "i")
        buf.put("i", MARKER["LINE_STRIP"]).put("i", MARKER["ADD"])
        buf.block("d", (0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0)).block("d", (width, width, width))
        values: dict[str, Any] = {**_stamps(t), "id": np.asarray(ids)}
        for c in range(4):
            buf.slot(f"c{c}", "f")
            values[f"c{c}"] = colours[:, c]
        buf.put("i", 0).put("I", 0).put("B", True).put("I", m)
        for p in range(m):
            for c in range(3):
                buf.slot(f"p{p}{c}", "d")
                values[f"p{p}{c}"] = points[:, p, c]
        buf.put("I", 0)  # no colors
        _no_texture(buf)
        buf.string("").string("").string("").put("I", 0).put("B", False)  # text, mesh, mesh_file
        return buf.fill(n, values)


def _marker(buf: CdrBuffer, mk: dict[str, Any]) -> None:
    """Lay out a visualization_msgs/Marker made by :meth:`Ros2Log.marker`."""
    st = mk["header"]["stamp"]
    buf.put("i", st["sec"]).put("I", st["nanosec"]).string(mk["header"]["frame_id"])
    buf.string(mk["ns"]).put("i", mk["id"]).put("i", mk["type"]).put("i", mk["action"])
    pose = mk["pose"]
    buf.block("d", [pose["position"][c] for c in "xyz"] + [pose["orientation"][c] for c in "xyzw"])
    buf.block("d", [mk["scale"][c] for c in "xyz"]).block("f", [mk["color"][c] for c in "rgba"])
    buf.put("i", mk["lifetime"]["sec"]).put("I", mk["lifetime"]["nanosec"]).put("B", mk["frame_locked"])
    buf.put("I", len(mk["points"])).block("d", mk["points"])
    buf.put("I", len(mk["colors"])).block("f", mk["colors"])
    _no_texture(buf)
    buf.string(mk["text"]).string(mk["mesh_resource"])
    buf.string("").put("I", 0)  # mesh_file: no file name, no data
    buf.put("B", mk["mesh_use_embedded_materials"])


def _no_texture(buf: CdrBuffer) -> None:
    """Lay out a Marker's empty texture (Humble): texture_resource "", a CompressedImage with a
    zero stamp, no frame, no format and no data, and no uv_coordinates."""
    buf.string("").put("i", 0).put("I", 0).string("").string("").put("I", 0).put("I", 0)


def _xyz(v: Sequence[float]) -> dict[str, float]:
    return {"x": float(v[0]), "y": float(v[1]), "z": float(v[2])}


def _quat(q: Sequence[float]) -> dict[str, float]:
    return {"x": float(q[0]), "y": float(q[1]), "z": float(q[2]), "w": float(q[3])}


def _rgba(c: Sequence[float]) -> dict[str, float]:
    return {"r": float(c[0]), "g": float(c[1]), "b": float(c[2]), "a": float(c[3])}
