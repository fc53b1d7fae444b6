"""The run folder as a rosbag2 bag: ``metadata.yaml`` beside ``run.mcap``, so that ``ros2 bag
info`` and ``ros2 bag play`` (Humble, with the MCAP storage plugin) take the folder as it is.

The metadata is rosbag2's bag-file information, version 5 (Humble's): the storage ``mcap``, the
file, its start, duration and message count, and per topic its type (``pkg/msg/Type``), the
serialization ``cdr``, the offered QoS profiles (the channel's own, as :mod:`polishbot.io.ros2_msgs`
writes them) and its message count; all read back from the MCAP file's summary, so that the two
cannot disagree. Strings are written as YAML double-quoted scalars (JSON's), which any YAML
reader takes.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

__all__ = ["METADATA_VERSION", "bag_metadata", "write_bag_metadata"]

#: rosbag2's bag-file information version of Humble.
METADATA_VERSION = 5


def bag_metadata(mcap_path: str | os.PathLike[str]) -> str:
    """Return the ``metadata.yaml`` text of the bag made of the one MCAP file ``mcap_path``."""
    from mcap.reader import make_reader

    path = Path(mcap_path)
    with path.open("rb") as fh:
        summary = make_reader(fh).get_summary()
    if summary is None or summary.statistics is None:
        raise ValueError(f"{path}: the MCAP file has no summary")
    stats = summary.statistics
    start, end = int(stats.message_start_time), int(stats.message_end_time)
    total = int(stats.message_count)
    q = json.dumps
    lines = [
        "rosbag2_bagfile_information:",
        f"  version: {METADATA_VERSION}",
        "  storage_identifier: mcap",
        "  duration:",
        f"    nanoseconds: {end - start}",
        "  starting_time:",
        f"    nanoseconds_since_epoch: {start}",
        f"  message_count: {total}",
        "  topics_with_message_count:",
    ]
    for cid in sorted(summary.channels):
        ch = summary.channels[cid]
        schema = summary.schemas[ch.schema_id]
        lines += [
            "    - topic_metadata:",
            f"        name: {q(ch.topic)}",
            f"        type: {q(schema.name)}",
            f"        serialization_format: {q(ch.message_encoding)}",
            f"        offered_qos_profiles: {q(ch.metadata.get('offered_qos_profiles', ''))}",
            f"      message_count: {int(stats.channel_message_counts.get(cid, 0))}",
        ]
    lines += [
        '  compression_format: ""',
        '  compression_mode: ""',
        "  relative_file_paths:",
        f"    - {q(path.name)}",
        "  files:",
        f"    - path: {q(path.name)}",
        "      starting_time:",
        f"        nanoseconds_since_epoch: {start}",
        "      duration:",
        f"        nanoseconds: {end - start}",
        f"      message_count: {total}",
    ]
    return "\n".join(lines) + "\n"


def write_bag_metadata(mcap_path: str | os.PathLike[str]) -> Path:
    """Write ``metadata.yaml`` beside the MCAP file ``mcap_path`` (atomically); return its path."""
    from polishbot.io.atomic import write_text_atomic

    return write_text_atomic(Path(mcap_path).with_name("metadata.yaml"), bag_metadata(mcap_path))
