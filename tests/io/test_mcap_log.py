"""The MCAP log's messages, encoded here in CDR (polishbot.io.cdr), byte for byte against
mcap-ros2-support's encoder (a writer no one here wrote) of the same messages.

Two oracles: seeded messages of every type the run writes, written once by :class:`Ros2Log` and
once as dictionaries by ``mcap_ros2.writer.Writer``; and every message of a run's log decoded by
mcap-ros2-support and encoded again by it.
"""

from __future__ import annotations

import io
import math
from collections.abc import Iterator
from typing import Any

import numpy as np
import pytest

from polishbot.io.mcap_log import Ros2Log, nanoseconds, stamp
from polishbot.io.ros2_msgs import definition, schema_name

ros2_writer = pytest.importorskip("mcap_ros2.writer")
ros2_decoder = pytest.importorskip("mcap_ros2.decoder")
mcap_reader = pytest.importorskip("mcap.reader")


def _raw(data: bytes) -> Iterator[tuple[str, str, int, bytes]]:
    reader = mcap_reader.make_reader(io.BytesIO(data))
    for schema, channel, message in reader.iter_messages(log_time_order=False):
        yield channel.topic, schema.name, message.log_time, message.data


def _reference(messages: list[tuple[str, str, dict[str, Any], float]]) -> bytes:
    buf = io.BytesIO()
    w = ros2_writer.Writer(buf)
    schemas: dict[str, Any] = {}
    for topic, type_name, msg, t in messages:
        if type_name not in schemas:
            schemas[type_name] = w.register_msgdef(schema_name(type_name), definition(type_name))
        ns = round(t * 1e9)
        w.write_message(topic, schemas[type_name], msg, log_time=ns, publish_time=ns)
    w.finish()
    return buf.getvalue()


def _ros(markers: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Return markers made by Ros2Log.marker as mcap-ros2-support takes them (lists of dicts)."""
    out = []
    for mk in markers:
        pts = [{"x": x, "y": y, "z": z} for x, y, z in mk["points"].tolist()]
        colours = [{"r": r, "g": g, "b": b, "a": a} for r, g, b, a in mk["colors"].tolist()]
        out.append({**mk, "points": pts, "colors": colours})
    return out


def _header(t: float, frame: str) -> dict[str, Any]:
    return {"stamp": stamp(t), "frame_id": frame}


def _v(v: Any, names: str = "xyz") -> dict[str, float]:
    return {c: float(x) for c, x in zip(names, v, strict=True)}


def test_every_message_type_encodes_as_mcap_ros2_does() -> None:
    """Seeded values, +inf ranges, empty and long names, a marker without points or colours and
    one with both: the same bytes, the same log times, the same order."""
    rng = np.random.default_rng(3)
    mine = io.BytesIO()
    log = Ros2Log(mine)
    ref: list[tuple[str, str, dict[str, Any], float]] = []
    for k in range(40):
        t = float(rng.uniform(0.0, 3000.0))
        names = ["d1", "theta2", "a_much_longer_joint_name"][: 1 + k % 3]
        pos, vel, eff = (rng.normal(size=len(names)) for _ in range(3))
        log.write_joint_state("/js", t, names, pos, vel, eff)
        state = {"header": _header(t, ""), "name": names, "position": pos.tolist()}
        state.update(velocity=vel.tolist(), effort=eff.tolist())
        ref.append(("/js", "sensor_msgs/JointState", state, t))
        frames = [("world", "base_link"), ("base_link", "forearm_with_a_long_name")][: 1 + k % 2]
        tf = [(p, c, rng.normal(size=3), rng.normal(size=4)) for p, c in frames]
        log.write_tf("/tf", t, tf)
        transforms = [
            {
                "header": _header(t, p),
                "child_frame_id": c,
                "transform": {"translation": _v(x), "rotation": _v(q, "xyzw")},
            }
            for p, c, x, q in tf
        ]
        ref.append(("/tf", "tf2_msgs/TFMessage", {"transforms": transforms}, t))
        f, m = rng.normal(size=3), rng.normal(size=3)
        log.write_wrench("/w", t, "base_link", f, m)
        wrench = {"header": _header(t, "base_link"), "wrench": {"force": _v(f), "torque": _v(m)}}
        ref.append(("/w", "geometry_msgs/WrenchStamped", wrench, t))
        value = math.inf if k % 4 == 0 else float(rng.uniform(0.02, 1.5))
        taken = t - 0.01
        log.write_range("/r", t, "rangefinder_2", 0.28, 0.02, 1.5, value, taken)
        reading = {"header": _header(taken, "rangefinder_2"), "radiation_type": 0, "field_of_view": 0.28}
        reading.update(min_range=0.02, max_range=1.5, range=value)
        ref.append(("/r", "sensor_msgs/Range", reading, t))
        text = ["", "hsic: hold", "ü-mode " * (k % 5)][k % 3]
        log.write_string("/s", text, t)
        ref.append(("/s", "std_msgs/String", {"data": text}, t))
        pts = rng.normal(size=(k % 4, 3))
        colours = None if k % 2 else rng.uniform(size=(len(pts), 4))
        ns = "n" * (1 + k % 5)  # (the points' alignment varies with the strings before them)
        markers = [Ros2Log.marker(t, "workpiece", ns, k, "POINTS", pts, (0.1, 0.2, 0.3, 1.0), 0.004, colours)]
        log.write_markers("/m", t, markers)
        ref.append(("/m", "visualization_msgs/MarkerArray", {"markers": _ros(markers)}, t))
    log.finish()
    got, want = list(_raw(mine.getvalue())), list(_raw(_reference(ref)))
    assert len(got) == len(want) == 6 * 40
    for a, b in zip(got, want, strict=True):
        assert a == b


def test_many_at_once_equal_one_at_a_time() -> None:
    """The batch encoders (the run's writer uses them) give each message's bytes as the single
    write does."""
    rng = np.random.default_rng(8)
    t = np.sort(rng.uniform(0.0, 100.0, 25))
    pos, vel, eff = (rng.normal(size=(25, 2)) for _ in range(3))
    many = Ros2Log.encode_joint_states(t, ["a", "b"], pos, vel, eff)
    points, colours, ids = rng.normal(size=(25, 2, 3)), rng.uniform(size=(25, 4)), rng.integers(0, 3, 25)
    beams = Ros2Log.encode_line_markers(t, "base_link", "beam", ids, points, colours, 0.002)
    one = io.BytesIO()
    log = Ros2Log(one)
    for k in range(25):
        log.write_joint_state("/js", float(t[k]), ["a", "b"], pos[k], vel[k], eff[k])
        mk = Ros2Log.marker(
            float(t[k]), "base_link", "beam", int(ids[k]), "LINE_STRIP", points[k], colours[k], 0.002
        )
        log.write_markers("/b", float(t[k]), [mk])
    log.finish()
    singles = [d for _, _, _, d in _raw(one.getvalue())]
    assert singles[0::2] == many and singles[1::2] == beams


def test_mixed_topics_at_once_equal_one_at_a_time() -> None:
    """add_mixed writes what as many add calls write: the same messages in the same order, on
    channels opened in the order of their first message (none for a topic never used)."""
    rng = np.random.default_rng(4)
    topics = [("/a", "std_msgs/String"), ("/never", "std_msgs/String"), ("/b", "sensor_msgs/Range")]
    which = rng.choice([0, 2], 300)
    which[0] = 2
    data = [rng.bytes(int(rng.integers(0, 40))) for _ in range(300)]
    t = np.cumsum(rng.uniform(0.0, 0.01, 300))
    files = []
    for mixed in (False, True):
        buf = io.BytesIO()
        log = Ros2Log(buf)
        if mixed:
            log.add_mixed(topics, which, data, t)
        else:
            for r, (k, d) in enumerate(zip(which.tolist(), data, strict=True)):
                log.add(*topics[k], d, int(nanoseconds(t[r])))
        log.finish()
        files.append((list(_raw(buf.getvalue())), log.counts, log._channels))
    assert files[0] == files[1] and list(files[1][2]) == ["/b", "/a"]
    with pytest.raises(ValueError, match="topic numbers"):
        Ros2Log(io.BytesIO()).add_mixed(topics, [3], [b""], [0.0])
    with pytest.raises(ValueError, match="2 messages with 1 topic numbers"):
        Ros2Log(io.BytesIO()).add_mixed(topics, [0], [b"", b""], [0.0, 1.0])


def test_a_runs_log_is_what_mcap_ros2_encodes_of_its_own_decoding(tmp_path: Any) -> None:
    """Every message of a short job's run.mcap, decoded by mcap-ros2-support and encoded again by
    it: the same bytes (so every field lies where a ROS 2 reader looks for it)."""
    from polishbot.report.run_mcap import write_run_mcap
    from polishbot.sim.job import run_job
    from polishbot.sim.job.scenario import Scenario

    job = run_job(Scenario.from_toml_text("seed = 2\n[planning]\nfeeds_m_s = [0.4, 0.6, 0.4]\n"))
    buf = io.BytesIO()
    counts = write_run_mcap(buf, job)
    decoders = ros2_decoder.DecoderFactory()
    reader = mcap_reader.make_reader(io.BytesIO(buf.getvalue()), decoder_factories=[decoders])
    again: list[tuple[str, str, dict[str, Any], float]] = []
    raw = []
    for schema, channel, message, decoded in reader.iter_decoded_messages(log_time_order=False):
        own = schema.name.replace("/msg/", "/")  # the file's pkg/msg/Type, this module's pkg/Type
        again.append((channel.topic, own, decoded, message.log_time * 1e-9))
        raw.append((channel.topic, schema.name, message.log_time, message.data))
    assert len(raw) == sum(counts.values()) > 1000
    ref = list(_raw(_reference(again)))
    for a, b in zip(raw, ref, strict=True):
        assert a[0] == b[0] and a[3] == b[3], a[0]
