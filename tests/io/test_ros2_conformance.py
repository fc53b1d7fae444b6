"""run.mcap as ROS 2's own tools read it (issue 34): every message of a run decoded with rosbags'
bundled ROS 2 Humble typestore (not the file's schemas) and encoded again by it to the same
bytes; the file's message definitions the same as that store's; schema names ``pkg/msg/Type``;
every channel's QoS, the latched topics transient local; the run folder a rosbag2 bag that
rosbags' reader opens; and Foxglove's TypeScript readers (@mcap/core,
@foxglove/rosmsg2-serialization) decode it all under node, where node and tests/node's
packages are installed (CI installs them: POLISHBOT_REQUIRE_NODE=1 makes their absence fail)."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
from pathlib import Path

import pytest

from polishbot.io import ros2_msgs
from polishbot.io.rosbag2 import bag_metadata

rosbags = pytest.importorskip("rosbags")
from rosbags.highlevel import AnyReader  # noqa: E402
from rosbags.typesys import Stores, get_typestore  # noqa: E402

STORE = get_typestore(Stores.ROS2_HUMBLE)
NODE = Path(__file__).resolve().parents[1] / "node"
BUILTIN = {"bool", "byte", "char", "float32", "float64", "int8", "uint8", "int16", "uint16", "int32",
           "uint32", "int64", "uint64", "string", "wstring"}  # fmt: skip


def _fields(text: str, package: str) -> list[str]:
    """Return a message text's fields and constants, normalized as rosbags writes them: the
    default values dropped, the types qualified with their package."""
    out = []
    for line in text.strip().splitlines():
        if "=" in line:
            out.append(line.replace(" ", ""))
            continue
        kind, name = line.split()[:2]
        base = kind.split("[")[0]
        if base not in BUILTIN and "/" not in base:
            kind = f"{package}/{kind}"
        out.append(f"{kind} {name}")
    return out


@pytest.mark.parametrize("name", sorted(ros2_msgs._TEXT))
def test_each_definition_is_the_humble_stores(name: str) -> None:
    """The message's own text, field for field and constant for constant, as rosbags' Humble
    store generates it."""
    theirs, _ = STORE.generate_msgdef(ros2_msgs.schema_name(name), ros_version=2)
    own = theirs.split("=" * 80)[0]
    assert _fields(ros2_msgs._TEXT[name], name.split("/")[0]) == _fields(own, name.split("/")[0])


def _check_run(folder: Path) -> dict[str, int]:
    """Decode every message of ``folder/run.mcap`` with the Humble store and encode it again;
    check the names and QoS of its channels; return the messages per schema."""
    from mcap.reader import make_reader

    counts: dict[str, int] = {}
    with (folder / "run.mcap").open("rb") as fh:
        reader = make_reader(fh)
        summary = reader.get_summary()
        assert summary is not None
        for ch in summary.channels.values():
            name = summary.schemas[ch.schema_id].name
            assert name.count("/") == 2 and name.split("/")[1] == "msg", name
            qos = ch.metadata["offered_qos_profiles"]
            durability = 1 if ch.topic in ("/tf_static", "/robot_description") else None
            if durability is not None:
                assert "durability: 1" in qos, ch.topic
        for schema, _, message in reader.iter_messages():
            msg = STORE.deserialize_cdr(message.data, schema.name)
            assert STORE.serialize_cdr(msg, schema.name) == message.data, schema.name
            counts[schema.name] = counts.get(schema.name, 0) + 1
    return counts


def _as_bag(folder: Path, counts: dict[str, int]) -> None:
    """Open the run folder as a rosbag2 bag with rosbags' reader: its metadata.yaml written by
    the run, every message decoded, the counts those of the file."""
    assert (folder / "metadata.yaml").read_text() == bag_metadata(folder / "run.mcap")
    seen: dict[str, int] = {}
    with AnyReader([folder], default_typestore=STORE) as bag:
        for conn, _, raw in bag.messages():
            bag.deserialize(raw, conn.msgtype)
            seen[conn.msgtype] = seen.get(conn.msgtype, 0) + 1
    assert seen == counts


def _node(folder: Path) -> None:
    """Decode run.mcap with Foxglove's TypeScript readers under node."""
    if shutil.which("node") is None or not (NODE / "node_modules" / "@mcap" / "core").is_dir():
        if os.environ.get("POLISHBOT_REQUIRE_NODE"):
            pytest.fail("node or tests/node's packages missing (npm ci --prefix tests/node)")
        return
    out = subprocess.run(
        ["node", str(NODE / "decode_mcap.mjs"), str(folder / "run.mcap")],
        capture_output=True, text=True, check=False, timeout=600,
    )  # fmt: skip
    assert out.returncode == 0, out.stdout + out.stderr
    got = json.loads(out.stdout)
    assert got["failures"] == [] and got["noQos"] == [] and got["ended"]


@pytest.mark.parametrize(
    "config",
    [
        "seed = 3\n",
        "[workpiece]\ndrawing = 'unknown'\n",
        "[coverage]\npasses = 3\n[planning]\nfeeds_m_s = [0.2, 0.3, 0.2]\n",
    ],
    ids=["the default job", "an unknown wall", "full coverage, 3 passes"],
)
def test_every_message_of_a_run_reads_with_ros2s_own_definitions(tmp_path: Path, config: str) -> None:
    from polishbot.cli.main import main

    cfg = tmp_path / "job.toml"
    cfg.write_text(config)
    out = tmp_path / "run"
    assert main(["simulate", "--config", str(cfg), "--out", str(out)]) == 0
    counts = _check_run(out)
    assert sum(counts.values()) > 1000 and "visualization_msgs/msg/MarkerArray" in counts
    _as_bag(out, counts)
    _node(out)


def test_the_qos_profiles_are_rosbag2s_yaml() -> None:
    """rosbag2's YAML, parsed: one profile, reliable; transient local for the latched topics and
    volatile for the others; the durations rmw's infinite."""
    from ruamel.yaml import YAML

    for topic, durability in (("/tf_static", 1), ("/robot_description", 1), ("/tf", 2), ("/joint_states", 2)):
        (profile,) = YAML(typ="safe").load(ros2_msgs.qos_profiles(topic))
        assert profile["durability"] == durability and profile["reliability"] == 1
        assert profile["deadline"] == {"sec": 2147483647, "nsec": 4294967295}
        assert profile["avoid_ros_namespace_conventions"] is False
