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


def _play_in_runs(target: McapFile, calls: list[tuple], seed: int) -> None:  # type: ignore[type-arg]
    """Play ``calls`` with the messages between other records sent as ``add_messages`` runs of
    seeded lengths (one, a few, thousands, all that are left)."""
    rng = np.random.default_rng(seed)
    run: list[tuple[int, int, bytes]] = []

    def send() -> None:
        while run:
            take = int(rng.choice([1, 3, 50, 2000, len(run)]))
            part, run[:] = run[:take], run[take:]
            if rng.random() < 0.1:
                for channel, t, data in part:
                    target.add_message(channel, log_time=t, data=data, publish_time=t)
                continue
            channels, times, data = zip(*part, strict=True)
            target.add_messages(np.array(channels), np.array(times), list(data))

    for call in calls:
        kind, *args = call
        if kind == "message":
            run.append(tuple(args))  # type: ignore[arg-type]
            continue
        send()
        getattr(
            target, {"schema": "register_schema", "channel": "register_channel"}.get(kind, "add_metadata")
        )(*args)
    send()
    target.add_messages([], [], [])
    target.finish()


@pytest.mark.parametrize("chunk_size", [1024 * 1024, 20_000, 300])
def test_runs_of_messages_write_the_bytes_of_one_message_at_a_time(chunk_size: int) -> None:
    """add_messages against add_message, byte for byte: chunk boundaries inside and between runs,
    channels first seen inside a run, times out of order, empty messages."""
    calls = _calls(chunk_size + 1)
    one = io.BytesIO()
    _play(McapFile(one, "ros2", "polishbot test", chunk_size=chunk_size), calls)
    runs = io.BytesIO()
    _play_in_runs(McapFile(runs, "ros2", "polishbot test", chunk_size=chunk_size), calls, chunk_size)
    assert runs.getvalue() == one.getvalue()
    # A chunk filled to exactly its size stays open (it closes once it is larger).
    files = []
    for batched in (False, True):
        f = McapFile(io.BytesIO(), "ros2", "polishbot test", chunk_size=400)
        f.register_channel("/a", "cdr", f.register_schema("a/A", "ros2msg", b"int32 x\n"))
        data = [bytes(400 - f._size - 31), b"x", bytes(400 - 31 - 32), b"", b"yz"]
        if batched:
            f.add_messages([1] * 5, [1, 2, 3, 4, 5], data)
        else:
            for t, d in enumerate(data, 1):
                f.add_message(1, log_time=t, data=d, publish_time=t)
        f.finish()
        files.append(f._s.getvalue())  # type: ignore[attr-defined]
    assert files[0] == files[1]
    with pytest.raises(ValueError, match="2 messages with 1 channels"):
        McapFile(io.BytesIO(), "ros2", "x").add_messages([1], [0, 1], [b"", b""])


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
