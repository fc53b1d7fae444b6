"""The run's MCAP log read back by mcap-ros2-support (a reader no one here wrote): the topics and
their ROS 2 schema names, the counts, and the values against the run's own log.

The checks do not go through polishbot's writer: positions against the log's q with the
relative wrist angle formed here, the tool's frame by composing /tf and /tf_static here with
scipy's rotations, the force against the normal force and Coulomb's bound.
"""

from __future__ import annotations

import io
import json
import math
from collections import defaultdict
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from polishbot.sensing.array import READING
from polishbot.sim.job import JobResult, run_job
from polishbot.sim.job.scenario import Scenario

reader = pytest.importorskip("mcap_ros2.reader")

FAST = """seed = 5
[planning]
feeds_m_s = [0.2, 0.3, 0.2]
"""

SCHEMAS = {
    "/robot_description": "std_msgs/msg/String",
    "/tf_static": "tf2_msgs/msg/TFMessage",
    "/tf": "tf2_msgs/msg/TFMessage",
    "/joint_states": "sensor_msgs/msg/JointState",
    "/tool/wrench": "geometry_msgs/msg/WrenchStamped",
    "/rangefinder_1/range": "sensor_msgs/msg/Range",
    "/rangefinder_2/range": "sensor_msgs/msg/Range",
    "/rangefinder_3/range": "sensor_msgs/msg/Range",
    "/rangefinders/beams": "visualization_msgs/msg/MarkerArray",
    "/walls": "visualization_msgs/msg/MarkerArray",
    "/removal": "visualization_msgs/msg/MarkerArray",
    "/force_control/mode": "std_msgs/msg/String",
    "/force_control/normal_force": "std_msgs/msg/Float64",
    "/force_control/set_point": "std_msgs/msg/Float64",
    "/path_error": "std_msgs/msg/Float64",
}


@pytest.fixture(scope="module")
def job() -> JobResult:
    return run_job(Scenario.from_toml_text(FAST))


@pytest.fixture(scope="module")
def mcap_bytes(job: JobResult) -> bytes:
    from polishbot.report.run_mcap import write_run_mcap

    buf = io.BytesIO()
    write_run_mcap(buf, job)
    return buf.getvalue()


@pytest.fixture(scope="module")
def messages(mcap_bytes: bytes) -> dict[str, list[Any]]:
    out: dict[str, list[Any]] = defaultdict(list)
    for m in reader.read_ros2_messages(io.BytesIO(mcap_bytes)):
        assert m.schema is not None
        assert m.schema.name == SCHEMAS[m.channel.topic], m.channel.topic
        assert m.channel.message_encoding == "cdr"
        out[m.channel.topic].append(m)
    return out


def _t(stamp: Any) -> float:
    return float(stamp.sec) + 1e-9 * float(stamp.nanosec)


def test_every_topic_is_there_with_its_ros2_type(messages: dict[str, list[Any]]) -> None:
    assert set(messages) == set(SCHEMAS)
    for topic in ("/robot_description", "/tf_static", "/walls", "/removal"):
        assert len(messages[topic]) == 1, topic


def test_joint_states_at_100_hz_are_the_logged_joints(job: JobResult, messages: dict[str, list[Any]]) -> None:
    log = job.log
    js = messages["/joint_states"]
    n = len(log.t)
    expected_rows = list(range(0, n, 10)) + ([n - 1] if (n - 1) % 10 else [])
    assert len(js) == len(expected_rows)
    times = np.array([_t(m.ros_msg.header.stamp) for m in js])
    assert np.all(np.diff(times) > 0) and np.max(np.diff(times)) <= 0.01 + 1e-9  # ≥ 100 Hz
    np.testing.assert_allclose(times, log.t[expected_rows], atol=1e-9)
    pos = np.array([m.ros_msg.position for m in js])
    for m in js[:3]:
        assert list(m.ros_msg.name) == ["d1", "theta2", "theta3", "mount", "deputy"]
    q = log.q[expected_rows]
    np.testing.assert_allclose(pos[:, 0], q[:, 0], atol=0)
    np.testing.assert_allclose(pos[:, 1], q[:, 1], atol=0)
    np.testing.assert_allclose(pos[:, 2], q[:, 2] - q[:, 1], atol=1e-15)
    assert log.mount_angle is not None
    np.testing.assert_allclose(pos[:, 3], log.mount_angle[expected_rows], atol=0)
    assert np.all(pos[:, 4] == 0.0)
    eff = np.array([m.ros_msg.effort for m in js])
    np.testing.assert_allclose(eff[:, :3], log.u[expected_rows], atol=0)


def _compose(chain: list[tuple[np.ndarray, np.ndarray]]) -> tuple[np.ndarray, Rotation]:
    pos, rot = np.zeros(3), Rotation.identity()
    for xyz, quat in chain:
        pos = pos + rot.apply(xyz)
        rot = rot * Rotation.from_quat(quat)
    return pos, rot


def _tf(msg: Any) -> dict[str, tuple[str, np.ndarray, np.ndarray]]:
    out = {}
    for tr in msg.transforms:
        t, r = tr.transform.translation, tr.transform.rotation
        out[tr.child_frame_id] = (
            tr.header.frame_id,
            np.array([t.x, t.y, t.z]),
            np.array([r.x, r.y, r.z, r.w]),
        )
    return out


def test_tf_puts_the_tool_where_the_log_has_it(job: JobResult, messages: dict[str, list[Any]]) -> None:
    static = _tf(messages["/tf_static"][0].ros_msg)
    assert static["base_link"][0] == "world"
    tfs = messages["/tf"]
    assert len(tfs) == len(messages["/joint_states"])
    assert job.log.tool_centre is not None
    worst = 0.0
    for m in tfs[:: max(1, len(tfs) // 60)]:
        frames = {**static, **_tf(m.ros_msg)}
        chain, link = [], "tool"
        while link != "base_link":
            parent, xyz, quat = frames[link]
            chain.append((xyz, quat))
            link = parent
        pos, rot = _compose(chain[::-1])
        k = round(_t(m.ros_msg.transforms[0].header.stamp) / 1e-3)
        worst = max(worst, float(np.max(np.abs(pos[:2] - job.log.tool_centre[k]))))
        assert abs(pos[2]) < 1e-12
        axis = rot.apply([1.0, 0.0, 0.0])
        np.testing.assert_allclose(
            axis[:2], [math.cos(job.log.q[k, 2]), math.sin(job.log.q[k, 2])], atol=1e-12
        )
    assert worst < 1e-12


def test_the_wrench_is_the_contact_force_within_coulombs_cone(
    job: JobResult, messages: dict[str, list[Any]]
) -> None:
    mu = job.scenario.contact.friction
    w = messages["/tool/wrench"]
    assert len(w) == len(messages["/joint_states"])
    force = np.array(
        [[m.ros_msg.wrench.force.x, m.ros_msg.wrench.force.y, m.ros_msg.wrench.force.z] for m in w]
    )
    k = np.array([round(_t(m.ros_msg.header.stamp) / 1e-3) for m in w])
    fn = job.log.normal_force[k]
    mag = np.linalg.norm(force, axis=1)
    assert np.all(force[:, 2] == 0.0)
    assert np.all(mag >= fn - 1e-9) and np.all(mag <= fn * math.sqrt(1 + mu * mu) + 1e-9)
    assert (fn > 1.0).sum() > 0.5 * len(fn)  # mostly in contact: the check is not vacuous
    assert all(m.ros_msg.header.frame_id == "base_link" for m in w[:5])


def test_one_range_message_per_reading_inf_without_an_echo(
    job: JobResult, messages: dict[str, list[Any]]
) -> None:
    spec = job.scenario.sensing.sensor
    rd = job.log.readings
    assert rd is not None and len(rd) > 100
    for i in range(3):
        msgs = messages[f"/rangefinder_{i + 1}/range"]
        mine = rd[rd[:, READING.sensor] == i]
        assert len(msgs) == len(mine)
        values = np.array([m.ros_msg.range for m in msgs], dtype=np.float64)
        no_echo = ~np.isfinite(mine[:, READING.range])
        assert no_echo.any() and (~no_echo).any()
        assert np.all(np.isposinf(values[no_echo]))
        np.testing.assert_allclose(values[~no_echo], mine[~no_echo, READING.range], rtol=1e-6)  # float32
        first = msgs[0].ros_msg
        assert first.radiation_type == 0 and first.header.frame_id == f"rangefinder_{i + 1}"
        assert first.field_of_view == pytest.approx(2 * spec.beam_half_angle, rel=1e-6)
        assert (first.min_range, first.max_range) == pytest.approx((spec.min_range, spec.max_range), rel=1e-6)
        stamps = np.array([_t(m.ros_msg.header.stamp) for m in msgs])
        np.testing.assert_allclose(stamps, mine[:, READING.taken], atol=1e-9)  # stamped when taken
        np.testing.assert_allclose(
            [m.log_time_ns * 1e-9 for m in msgs], mine[:, READING.delivered], atol=1e-9
        )


def test_the_force_its_set_point_and_the_path_error_are_the_logs(
    job: JobResult, messages: dict[str, list[Any]]
) -> None:
    """At 100 Hz, as /joint_states: the log's F_n, F_ref and path error at the same samples."""
    log = job.log
    for topic, column in (
        ("/force_control/normal_force", log.normal_force),
        ("/force_control/set_point", log.force_ref),
        ("/path_error", log.path_error),
    ):
        got = messages[topic]
        assert len(got) == len(messages["/joint_states"])
        times = np.array([m.log_time_ns for m in got]) * 1e-9
        k = np.clip(np.searchsorted(log.t, times - 1e-9), 0, len(log.t) - 1)
        np.testing.assert_array_equal([m.ros_msg.data for m in got], column[k])


def test_the_foxglove_layout_shows_topics_the_file_has(mcap_bytes: bytes) -> None:
    """Every panel the layout's tree names is configured, and every topic its panels read is a
    channel of run.mcap."""
    from polishbot.report.run_mcap import foxglove_layout

    layout = json.loads(json.dumps(foxglove_layout()))
    tree = json.dumps(layout["layout"])
    for panel in layout["configById"]:
        assert f'"{panel}"' in tree
    topics = {m.channel.topic for m in reader.read_ros2_messages(io.BytesIO(mcap_bytes))}
    used = set()
    for cfg in layout["configById"].values():
        used |= {p["value"].split(".")[0] for p in cfg.get("paths", [])}
        used |= set(cfg.get("topics", {}))
        used |= {lay["topic"] for lay in cfg.get("layers", {}).values() if "topic" in lay}
    assert used and used <= topics, used - topics


def test_mode_changes_walls_and_removal(job: JobResult, messages: dict[str, list[Any]]) -> None:
    modes = [m.ros_msg.data for m in messages["/force_control/mode"]]
    changes = [job.log.force_mode[0]] + [
        b for a, b in zip(job.log.force_mode, job.log.force_mode[1:], strict=False) if a != b
    ]
    assert modes == changes
    walls = {mk.ns: mk for mk in messages["/walls"][0].ros_msg.markers}
    assert {"wall/drawing", "wall/real", "workpiece"} <= set(walls)
    assert walls["workpiece"].type == 11 and len(walls["workpiece"].points) % 3 == 0
    real = np.array([[p.x, p.y] for p in walls["wall/real"].points])
    assert job.real_wall is not None
    _, near, _ = job.real_wall.closest(real)
    assert np.max(np.hypot(*(near - real).T)) < 1e-9  # the real wall's own points
    removal = messages["/removal"][0].ros_msg.markers[0]
    assert len(removal.points) == len(job.removal[0]) == len(removal.colors)


def test_the_robot_description_loads_and_same_seed_same_bytes(
    job: JobResult, mcap_bytes: bytes, messages: dict[str, list[Any]], tmp_path: Path
) -> None:
    pin = pytest.importorskip("pinocchio")
    urdf = tmp_path / "desc.urdf"
    urdf.write_text(messages["/robot_description"][0].ros_msg.data, encoding="utf-8")
    model = pin.buildModelFromUrdf(str(urdf))
    assert {"d1", "theta2", "theta3", "mount", "deputy"} <= set(model.names)
    from polishbot.report.run_mcap import write_run_mcap

    again = io.BytesIO()
    write_run_mcap(again, job)
    assert again.getvalue() == mcap_bytes


def test_a_run_stopped_while_writing_its_mcap_leaves_no_folder(
    job: JobResult, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The MCAP is written inside the run folder's temporary twin: stopped halfway through it
    (here by an exception after half a file), no folder named --out appears."""
    import polishbot.report.run_folder as rf

    def half_then_stop(path: Path, result: JobResult) -> dict[str, int]:
        Path(path).write_bytes(b"\x89MCAP0\r\n" + b"\0" * 1000)
        raise KeyboardInterrupt

    monkeypatch.setattr(rf, "write_run_mcap_file", half_then_stop)
    out = tmp_path / "run"
    with pytest.raises(KeyboardInterrupt):
        rf.write_run_folder(out, job)
    assert not out.exists() and list(tmp_path.iterdir()) == []


def test_a_time_series_that_fails_on_its_thread_leaves_no_folder(
    job: JobResult, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The time series are written on a thread of their own while the figures and the MCAP are
    made: their failure is raised by write_run_folder, and no folder named --out appears."""
    import polishbot.report.run_folder as rf

    def half_then_fail(path: Path, table: object, metadata: object = None) -> Path:
        Path(path).write_bytes(b"PAR1" + b"\0" * 1000)
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(rf, "write_table_parquet", half_then_fail)
    out = tmp_path / "run"
    with pytest.raises(OSError, match="No space left"):
        rf.write_run_folder(out, job)
    assert not out.exists() and list(tmp_path.iterdir()) == []
