"""The one message of distributed DPC, as bytes (what the links carry, and what is counted).

A :class:`State` message is an agent's whole public state: its latest path
with its version number, and its announcement (the version vector of a
consistent, violation-free plan it has heard from everyone, or none). It is
originated when that state changes, and again every few rounds while it does
not (to repair losses); ``seq`` numbers an origin's broadcasts so that relays
forward each one once.

Wire format (little-endian): a 15-byte header ``<B H I I H H`` (kind, origin,
seq, version, path length ``n``, vector length ``m``), then ``n`` cells as
``int16`` pairs and ``m`` versions as ``uint32``.

Examples
--------
>>> m = State(origin=1, seq=3, version=2, cells=((0, 1), (1, 1)), announce=(1, 2))
>>> raw = m.encode()
>>> len(raw), State.decode(raw) == m
(31, True)
"""

from __future__ import annotations

import struct
from dataclasses import dataclass

import numpy as np

__all__ = ["State", "HEADER"]

HEADER = struct.Struct("<BHIIHH")
KIND_STATE = 1


@dataclass(frozen=True)
class State:
    """``origin``'s path ``cells`` (version ``version``) and its ``announce`` vector (or None)."""

    origin: int
    seq: int
    version: int
    cells: tuple[tuple[int, int], ...]
    announce: tuple[int, ...] | None

    def encode(self) -> bytes:
        vector = () if self.announce is None else self.announce
        head = HEADER.pack(
            KIND_STATE, self.origin, self.seq, self.version, len(self.cells), len(vector)
        )
        body = np.asarray(self.cells, dtype="<i2").tobytes()
        return head + body + np.asarray(vector, dtype="<u4").tobytes()

    @staticmethod
    def peek(raw: bytes) -> tuple[int, int, int]:
        """``(origin, seq, version)`` from the header alone (to skip duplicates cheaply)."""
        _, origin, seq, version, _, _ = HEADER.unpack_from(raw)
        return origin, seq, version

    @staticmethod
    def body(raw: bytes) -> tuple[np.ndarray, tuple[int, ...] | None]:
        """The path as an ``(n, 2)`` int array and the announcement, without building a State."""
        kind, _, _, _, n, m = HEADER.unpack_from(raw)
        if kind != KIND_STATE or len(raw) != HEADER.size + 4 * n + 4 * m:
            raise ValueError("not a DPC state message")
        cells = np.frombuffer(raw, dtype="<i2", count=2 * n, offset=HEADER.size).reshape(n, 2)
        vector = np.frombuffer(raw, dtype="<u4", count=m, offset=HEADER.size + 4 * n)
        return cells.astype(np.int64), (tuple(vector.tolist()) if m else None)

    @classmethod
    def decode(cls, raw: bytes) -> State:
        kind, origin, seq, version, n, m = HEADER.unpack_from(raw)
        if kind != KIND_STATE or len(raw) != HEADER.size + 4 * n + 4 * m:
            raise ValueError("not a DPC state message")
        cells = np.frombuffer(raw, dtype="<i2", count=2 * n, offset=HEADER.size).reshape(n, 2)
        vector = np.frombuffer(raw, dtype="<u4", count=m, offset=HEADER.size + 4 * n)
        return cls(
            origin,
            seq,
            version,
            tuple((int(x), int(y)) for x, y in cells),
            tuple(int(v) for v in vector) if m else None,
        )
