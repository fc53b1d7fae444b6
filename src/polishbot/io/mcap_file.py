"""An MCAP file written with ``mcap``'s records, its messages packed into chunks here.

``mcap.writer.Writer`` spends some 15 µs of Python on each message (a record object, its
fields written one by one, the chunk's index entry); a full-coverage run logs over a million.
:class:`McapFile` writes the same file: the header, schemas, channels, metadata, chunks, their
message indexes and the summary as ``mcap``'s Writer lays them out (its record classes write all
but two), with each Message record packed in one ``struct`` call, or a run of them laid out by
numpy at once, and each chunk's message index from numpy. ``tests/io/test_mcap_file.py`` holds
the file against ``mcap``'s Writer's, byte for byte, on the same calls, and a run of messages
against as many single ones.
"""

from __future__ import annotations

import struct
import zlib
from collections.abc import Sequence
from typing import IO, Any

import numpy as np

__all__ = ["McapFile"]

_MAGIC = b"\x89MCAP0\r\n"
_MESSAGE = struct.Struct("<BQHIQQ")  # opcode, length, channel, sequence, log and publish time
_INDEX = struct.Struct("<BQHI")  # opcode, length, channel, the records' byte length
_OP_MESSAGE, _OP_MESSAGE_INDEX = 0x05, 0x07
#: A Message record's head as a packed numpy row, for many at once (the layout of _MESSAGE).
_MESSAGE_ROW = np.dtype(
    [
        ("op", "u1"),
        ("length", "<u8"),
        ("channel", "<u2"),
        ("sequence", "<u4"),
        ("log", "<u8"),
        ("publish", "<u8"),
    ]
)


class McapFile:
    """An MCAP file being written to ``stream`` (zstd chunks of about ``chunk_size`` bytes, every
    index and the summary, as ``mcap.writer.Writer`` writes them by default)."""

    def __init__(self, stream: IO[bytes], profile: str, library: str, chunk_size: int = 1024 * 1024) -> None:
        from mcap.data_stream import RecordBuilder
        from mcap.records import Header

        self._s = stream
        self._chunk_size = chunk_size
        self._rb = RecordBuilder()
        self._schemas: list[Any] = []
        self._channels: list[Any] = []
        self._metadata_indexes: list[Any] = []
        self._chunk_indexes: list[Any] = []
        self._counts: dict[int, int] = {}
        self._n_messages = 0
        self._t_min = self._t_max = 0
        self._chunks = 0
        self._metadata = 0
        stream.write(_MAGIC)
        Header(profile, library).write(self._rb)
        self._flush()
        self._reset_chunk()

    def _flush(self) -> None:
        self._s.write(self._rb.end())  # type: ignore[no-untyped-call]

    def _reset_chunk(self) -> None:
        self._parts: list[bytes] = []
        self._size = 0
        self._n_chunk = 0
        self._c_min = self._c_max = 0
        self._index: dict[int, tuple[list[int], list[int]]] = {}

    def _record_into_chunk(self, record: Any) -> None:
        from mcap.data_stream import RecordBuilder

        rb = RecordBuilder()
        record.write(rb)
        data = rb.end()  # type: ignore[no-untyped-call]
        self._parts.append(data)
        self._size += len(data)
        if self._size > self._chunk_size:
            self._finish_chunk()

    def register_schema(self, name: str, encoding: str, data: bytes) -> int:
        """Return the new schema's id."""
        from mcap.records import Schema

        schema = Schema(id=len(self._schemas) + 1, name=name, encoding=encoding, data=data)
        self._schemas.append(schema)
        self._record_into_chunk(schema)
        return int(schema.id)

    def register_channel(
        self, topic: str, message_encoding: str, schema_id: int, metadata: dict[str, str] | None = None
    ) -> int:
        """Return the new channel's id."""
        from mcap.records import Channel

        channel = Channel(
            id=len(self._channels) + 1, topic=topic, message_encoding=message_encoding, schema_id=schema_id,
            metadata=dict(metadata or {}),
        )  # fmt: skip
        self._channels.append(channel)
        self._record_into_chunk(channel)
        return int(channel.id)

    def add_metadata(self, name: str, data: dict[str, str]) -> None:
        """Write a Metadata record (outside the chunks, indexed in the summary)."""
        from mcap.records import Metadata, MetadataIndex

        offset = self._s.tell()
        Metadata(name=name, metadata=data).write(self._rb)
        self._metadata_indexes.append(MetadataIndex(offset=offset, length=self._rb.count, name=name))
        self._metadata += 1
        self._flush()

    def add_message(self, channel: int, log_time: int, data: bytes, publish_time: int) -> None:
        """Add a message to the chunk being built (sequence 0)."""
        if self._n_chunk == 0 or log_time < self._c_min:
            self._c_min = log_time
        if log_time > self._c_max:
            self._c_max = log_time
        if self._n_messages == 0 or log_time < self._t_min:
            self._t_min = log_time
        if log_time > self._t_max:
            self._t_max = log_time
        index = self._index.setdefault(channel, ([], []))
        index[0].append(log_time)
        index[1].append(self._size)
        head = _MESSAGE.pack(_OP_MESSAGE, 22 + len(data), channel, 0, log_time, publish_time)
        self._parts.append(head)
        self._parts.append(data)
        self._size += 31 + len(data)
        self._n_chunk += 1
        self._n_messages += 1
        self._counts[channel] = self._counts.get(channel, 0) + 1
        if self._size > self._chunk_size:
            self._finish_chunk()

    def add_messages(self, channels: Any, times: Any, data: Sequence[bytes]) -> None:
        """Add messages in order, message k on ``channels[k]`` at ``times[k]`` [ns] (its log and
        publish time; sequence 0): the bytes of as many :meth:`add_message` calls, with the
        records of each chunk laid out by numpy in one go."""
        n = len(data)
        ch = np.asarray(channels, dtype=np.int64).reshape(-1)
        ts = np.asarray(times, dtype=np.int64).reshape(-1)
        if len(ch) != n or len(ts) != n:
            raise ValueError(f"{n} messages with {len(ch)} channels and {len(ts)} times")
        if n == 0:
            return
        sizes = np.fromiter(map(len, data), dtype=np.int64, count=n) + 31
        ends = np.cumsum(sizes)  # the records' bytes up to and with message k
        i = 0
        while i < n:
            # The chunk takes messages until the one after which its size exceeds chunk_size.
            before = int(ends[i - 1]) if i else 0
            k = int(np.searchsorted(ends, self._chunk_size - self._size + before, side="right"))
            j = min(k + 1, n)
            self._add_run(ch[i:j], ts[i:j], sizes[i:j], ends[i:j] - before, data[i:j])
            if k < n:
                self._finish_chunk()
            i = j

    def _add_run(self, ch: Any, ts: Any, sizes: Any, ends: Any, data: Sequence[bytes]) -> None:
        """Append messages that all go into the chunk being built (``ends``: their cumulative
        record sizes from this run's start)."""
        n = len(data)
        lo, hi = int(ts.min()), int(ts.max())
        self._c_min = lo if self._n_chunk == 0 else min(self._c_min, lo)
        self._c_max = max(self._c_max, hi)
        self._t_min = lo if self._n_messages == 0 else min(self._t_min, lo)
        self._t_max = max(self._t_max, hi)
        starts = ends - sizes  # each record's offset from this run's start
        offsets = starts + self._size
        uniq, first = np.unique(ch, return_index=True)
        for channel in uniq[np.argsort(first)].tolist():  # in the order they first come
            mask = ch == channel
            index = self._index.setdefault(channel, ([], []))
            index[0].extend(ts[mask].tolist())
            index[1].extend(offsets[mask].tolist())
            self._counts[channel] = self._counts.get(channel, 0) + int(mask.sum())
        head = np.zeros(n, dtype=_MESSAGE_ROW)
        head["op"], head["length"], head["channel"] = _OP_MESSAGE, sizes - 9, ch
        head["log"] = head["publish"] = ts
        total = int(ends[-1])
        out = np.empty(total, dtype=np.uint8)
        is_head = np.zeros(total, dtype=bool)
        is_head[(starts[:, None] + np.arange(31)).reshape(-1)] = True
        out[is_head] = head.view(np.uint8)
        out[~is_head] = np.frombuffer(b"".join(data), dtype=np.uint8)
        self._parts.append(out.tobytes())
        self._size += total
        self._n_chunk += n
        self._n_messages += n

    def _finish_chunk(self) -> None:
        import zstandard
        from mcap.records import Chunk, ChunkIndex

        if self._n_chunk == 0:
            return
        self._chunks += 1
        data = b"".join(self._parts)
        compressed = zstandard.compress(data)
        chunk = Chunk(
            compression="zstd", data=compressed, message_start_time=self._c_min, message_end_time=self._c_max,
            uncompressed_crc=zlib.crc32(data), uncompressed_size=len(data),
        )  # fmt: skip
        start = self._s.tell()
        chunk.write(self._rb)
        length = self._rb.count
        self._flush()
        index_start = self._s.tell()
        offsets: dict[int, int] = {}
        parts = []
        at = 0
        for channel, (times, places) in self._index.items():
            offsets[channel] = index_start + at
            pairs = np.empty((len(times), 2), dtype="<u8")
            pairs[:, 0], pairs[:, 1] = times, places
            body = pairs.tobytes()
            parts.append(_INDEX.pack(_OP_MESSAGE_INDEX, 6 + len(body), channel, len(body)))
            parts.append(body)
            at += 15 + len(body)
        self._s.write(b"".join(parts))
        self._chunk_indexes.append(
            ChunkIndex(
                message_start_time=chunk.message_start_time, message_end_time=chunk.message_end_time,
                chunk_start_offset=start, chunk_length=length, message_index_offsets=offsets,
                message_index_length=at, compression="zstd", compressed_size=len(compressed),
                uncompressed_size=len(data),
            )
        )  # fmt: skip
        self._reset_chunk()

    def finish(self) -> None:
        """End the file: the last chunk, the data's end, the summary (schemas, channels,
        statistics, chunk and metadata indexes), the summary's offsets and the footer."""
        from mcap.data_stream import RecordBuilder
        from mcap.opcode import Opcode
        from mcap.records import DataEnd, Footer, Statistics, SummaryOffset

        self._finish_chunk()
        DataEnd(0).write(self._rb)
        self._flush()
        summary_start = self._s.tell()
        rb = RecordBuilder()
        offsets = []
        statistics = Statistics(
            message_count=self._n_messages, schema_count=len(self._schemas),
            channel_count=len(self._channels), attachment_count=0, metadata_count=self._metadata,
            chunk_count=self._chunks, message_start_time=self._t_min, message_end_time=self._t_max,
            channel_message_counts=self._counts,
        )  # fmt: skip
        groups: tuple[tuple[int, list[Any]], ...] = (
            (Opcode.SCHEMA, self._schemas),
            (Opcode.CHANNEL, self._channels),
            (Opcode.STATISTICS, [statistics]),
            (Opcode.CHUNK_INDEX, self._chunk_indexes),
            (Opcode.ATTACHMENT_INDEX, []),
            (Opcode.METADATA_INDEX, self._metadata_indexes),
        )
        for opcode, records in groups:
            begin = rb.count
            for record in records:
                record.write(rb)
            offsets.append(SummaryOffset(opcode, summary_start + begin, rb.count - begin))
        summary_offset_start = summary_start + rb.count
        for offset in offsets:
            offset.write(rb)
        summary = rb.end()  # type: ignore[no-untyped-call]
        start = 0 if len(summary) == 0 else summary_start
        crc = zlib.crc32(summary)
        crc = zlib.crc32(struct.pack("<BQQQ", Opcode.FOOTER, 20, start, summary_offset_start), crc)
        self._s.write(summary)
        Footer(summary_start=start, summary_offset_start=summary_offset_start, summary_crc=crc).write(
            self._rb
        )
        self._flush()
        self._s.write(_MAGIC)
