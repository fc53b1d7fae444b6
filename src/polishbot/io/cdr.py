"""CDR, the encoding of ROS 2 messages (XCDR1, little-endian, as ``ros2 bag`` writes them), for
messages of a fixed layout written many at a time.

A message's bytes are a four-byte header (``00 01 00 00``) then its fields in the order of its
definition, each primitive aligned to its own size counted from the end of the header; a string
is its length with the terminating NUL (uint32), its UTF-8 bytes and the NUL; a sequence its
length (uint32), then its elements. Where every string and sequence length of a topic's
messages is the same (the joint names, the frames, a beam's two points), the messages differ
only in numbers at fixed offsets: :class:`CdrBuffer` lays one message out with named *slots*
for them, and :meth:`CdrBuffer.fill` writes n messages at once with numpy. Held byte for byte
against mcap-ros2-support's encoder of the same messages (``tests/io/test_mcap_log.py``).
"""

from __future__ import annotations

import struct
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

__all__ = ["CdrBuffer"]

#: The primitives by their ``struct`` code: size (and alignment) and numpy type.
_TYPES: dict[str, np.dtype[Any]] = {
    "d": np.dtype("<f8"),
    "f": np.dtype("<f4"),
    "i": np.dtype("<i4"),
    "I": np.dtype("<u4"),
    "B": np.dtype("u1"),
}


class CdrBuffer:
    """One CDR message being laid out, field by field, in the order of its definition."""

    def __init__(self) -> None:
        self._b = bytearray(b"\x00\x01\x00\x00")
        #: Each slot's offset and code, by name (a name may be given several offsets: one value
        #: written in several places, such as the stamp of every transform of a TF message).
        self.slots: dict[str, list[tuple[int, str]]] = {}

    def _align(self, size: int) -> None:
        self._b.extend(bytes(-(len(self._b) - 4) % size))

    def put(self, code: str, value: float | int | bool) -> CdrBuffer:
        """Append one primitive (``code``: d float64, f float32, i int32, I uint32, B uint8 or
        bool)."""
        size = _TYPES[code].itemsize
        self._align(size)
        self._b += struct.pack("<" + code, value)
        return self

    def slot(self, name: str, code: str) -> CdrBuffer:
        """Append a primitive to be filled by :meth:`fill` from the values named ``name``."""
        size = _TYPES[code].itemsize
        self._align(size)
        self.slots.setdefault(name, []).append((len(self._b), code))
        self._b += bytes(size)
        return self

    def string(self, text: str) -> CdrBuffer:
        """Append a string."""
        data = text.encode("utf-8")
        self.put("I", len(data) + 1)
        self._b += data + b"\x00"
        return self

    def strings(self, texts: Sequence[str]) -> CdrBuffer:
        """Append a sequence of strings."""
        self.put("I", len(texts))
        for text in texts:
            self.string(text)
        return self

    def block(self, code: str, values: Any) -> CdrBuffer:
        """Append an array of primitives as they lie (no length: a fixed array, or a sequence of
        structs of one primitive type, such as points (x, y, z), after :meth:`put` of its
        length)."""
        data = np.ascontiguousarray(values, dtype=_TYPES[code])
        if data.size:  # (an empty sequence has no padding before its nothing)
            self._align(data.itemsize)
            self._b += data.tobytes()
        return self

    def encoded(self) -> bytes:
        """Return the message's bytes (its slots zero)."""
        return bytes(self._b)

    def fill(self, n: int, values: Mapping[str, Any]) -> list[bytes]:
        """Return n messages: this layout with each slot set from ``values[name]`` (n numbers, or
        one for all), each message's bytes apart."""
        size = len(self._b)
        rows: Any = np.tile(np.frombuffer(bytes(self._b), dtype=np.uint8), (n, 1))
        for name, places in self.slots.items():
            column = np.asarray(values[name])
            for offset, code in places:
                dtype = _TYPES[code]
                view = rows[:, offset : offset + dtype.itemsize].view(dtype)
                view[:, 0] = column
        blob = rows.tobytes()
        return [blob[i : i + size] for i in range(0, n * size, size)]
