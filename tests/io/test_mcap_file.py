"""polishbot's MCAP container writer against ``mcap``'s own Writer: the same calls, the same
bytes (chunks, message indexes, statistics, summary, CRCs), and its files read back by
``mcap``'s reader, the indexes and CRCs checked."""

from __future__ import annotations

import io

import numpy as np
import pytest

from polishbot.io.mcap_file import McapFile

writer = pytest.importorskip("mcap.writer")
reader = pytest.importorskip("mcap.reader")


def _calls(seed: int) -> list[tuple]:  # type: ignore[type-arg]
    """Seeded calls: schemas and channels registered between messages, metadata, messages out
    of time order and of every size, enough of them for many chunks."""
    rng = np.random.default_rng(seed)
    calls: list[tuple] = [("schema", "a/A", "ros2msg", b"int32 x\n"), ("channel", "/a", "cdr", 1)]  # type: ignore[type-arg]
    calls.append(("metadata", "polishbot", {"seed": str(seed), "v": "é"}))
    channels = 1
    t = 0
    for k in range(6000):
        if k in (700, 2500):
            calls.append(("schema", f"b/B{k}", "ros2msg", b"float64 y\n" * (1 + k % 7)))
            calls.append(("channel", f"/b{k}", "cdr", 1 + (k > 700)))
            channels += 1
        if k == 4000:
            calls.append(("metadata", "more", {}))
        t += int(rng.integers(-5_000, 1_000_000))  # now and then back in time
        size = int(rng.choice([0, 4, 13, 200, 5000]))
        calls.append(("message", int(rng.integers(1, channels + 1)), max(t, 0), rng.bytes(size)))
    return calls


def _play(target: object, calls: list[tuple]) -> None:  # type: ignore[type-arg]
    for call in calls:
        kind, *args = call
        if kind == "schema":
            target.register_schema(*args)  # type: ignore[attr-defined]
        elif kind == "channel":
            target.register_channel(*args)  # type: ignore[attr-defined]
        elif kind == "metadata":
            target.add_metadata(*args)  # type: ignore[attr-defined]
        else:
            channel, t, data = args
            target.add_message(channel, log_time=t, data=data, publish_time=t)  # type: ignore[attr-defined]
    target.finish()  # type: ignore[attr-defined]


@pytest.mark.parametrize("chunk_size", [1024 * 1024, 20_000])
def test_the_same_calls_write_the_same_bytes_as_mcaps_writer(chunk_size: int) -> None:
    calls = _calls(chunk_size)
    theirs = io.BytesIO()
    w = writer.Writer(theirs, chunk_size=chunk_size)
    w.start(profile="ros2", library="polishbot test")
    _play(w, calls)
    mine = io.BytesIO()
    _play(McapFile(mine, "ros2", "polishbot test", chunk_size=chunk_size), calls)
    assert len(mine.getvalue()) > 1_000_000
    assert mine.getvalue() == theirs.getvalue()


def test_its_file_reads_back_through_the_index_with_crcs_checked() -> None:
    calls = _calls(3)
    mine = io.BytesIO()
    _play(McapFile(mine, "ros2", "polishbot test", chunk_size=50_000), calls)
    sent = [(c[1], c[2], c[3]) for c in calls if c[0] == "message"]
    r = reader.make_reader(io.BytesIO(mine.getvalue()), validate_crcs=True)
    summary = r.get_summary()
    assert summary is not None and summary.statistics is not None
    assert summary.statistics.message_count == len(sent) and len(summary.chunk_indexes) > 20
    got = [(m.channel_id, m.log_time, m.data) for _, _, m in r.iter_messages(log_time_order=False)]
    assert got == sent
    in_order = [m.log_time for _, _, m in r.iter_messages()]  # through the indexes, sorted
    assert in_order == sorted(t for _, t, _ in sent)
    assert {m.name: dict(m.metadata) for m in r.iter_metadata()}["polishbot"]["v"] == "é"
