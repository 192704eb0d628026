"""The one message of distributed DPC, as bytes (what the links carry, and what is counted).

A :class:`State` message is an agent's whole public state: its latest path
with its version number, and its announcement: the version vector of a
consistent, violation-free plan it has heard from everyone (or none), with
the set of agents it knows to have announced that same vector (``support``,
itself included), so that this knowledge spreads transitively. It is
originated when that state changes, and again after some quiet rounds (to
repair losses); ``seq`` numbers an origin's broadcasts so that relays forward
each one once.

Wire format (little-endian): a 15-byte header ``<B H I I H H`` (kind, origin,
seq, version, path length ``n``, vector length ``m``), then ``n`` cells as
``int16`` pairs, ``m`` versions as ``uint32`` and the support as a bit mask
of ``ceil(m / 8)`` bytes (agent ``i`` is bit ``i``).

Examples
--------
>>> m = State(origin=1, seq=3, version=2, cells=((0, 1), (1, 1)), announce=(1, 2), support=3)
>>> raw = m.encode()
>>> len(raw), State.decode(raw) == m, State.peek(raw)
(32, True, (1, 3, 2))
"""

from __future__ import annotations

import struct
from dataclasses import dataclass

import numpy as np

__all__ = ["State", "HEADER"]

HEADER = struct.Struct("<BHIIHH")
KIND_STATE = 1


def _mask_bytes(m: int) -> int:
    return (m + 7) // 8


@dataclass(frozen=True)
class State:
    """``origin``'s path ``cells`` (version ``version``), its ``announce`` vector and ``support``.

    Attributes
    ----------
    origin : int
        The agent that originated the message (``< 2**16``).
    seq : int
        The origin's broadcast number, growing by one per broadcast (``< 2**32``).
    version : int
        The version of the origin's path, growing when it changes (``< 2**32``).
    cells : tuple of (int, int)
        The path, one cell ``(x, y)`` per step (``int16`` on the wire).
    announce : tuple of int or None
        The version vector the origin announces (one version per agent), or None.
    support : int
        Bit mask of the agents the origin knows to have announced the same
        vector (bit ``i``: agent ``i``); 0 without an announcement (default).

    Examples
    --------
    >>> m = State(origin=0, seq=1, version=1, cells=((0, 0),), announce=None)
    >>> State.decode(m.encode()) == m, len(m.encode())  # header and one cell
    (True, 19)
    """

    origin: int
    seq: int
    version: int
    cells: tuple[tuple[int, int], ...]
    announce: tuple[int, ...] | None
    support: int = 0

    def encode(self) -> bytes:
        """The message's bytes in the wire format (module docstring).

        Returns
        -------
        bytes
            ``15 + 4 * len(cells) + 4 * m + ceil(m / 8)`` bytes, ``m`` the
            length of ``announce`` (0 when None).

        Raises
        ------
        struct.error
            When a header field does not fit its width.

        Examples
        --------
        >>> raw = State(2, 7, 3, ((1, 1), (1, 2)), (1, 1, 3), support=0b101).encode()
        >>> len(raw), State.body(raw)[1:]
        (36, ((1, 1, 3), 5))
        """
        vector = () if self.announce is None else self.announce
        head = HEADER.pack(
            KIND_STATE, self.origin, self.seq, self.version, len(self.cells), len(vector)
        )
        body = np.asarray(self.cells, dtype="<i2").tobytes()
        mask = int(self.support).to_bytes(_mask_bytes(len(vector)), "little") if vector else b""
        return head + body + np.asarray(vector, dtype="<u4").tobytes() + mask

    @staticmethod
    def peek(raw: bytes) -> tuple[int, int, int]:
        """``(origin, seq, version)`` from the header alone (to skip duplicates cheaply).

        Parameters
        ----------
        raw : bytes
            An encoded message (at least its 15-byte header).

        Returns
        -------
        (int, int, int)
        """
        _, origin, seq, version, _, _ = HEADER.unpack_from(raw)
        return origin, seq, version

    @staticmethod
    def body(raw: bytes) -> tuple[np.ndarray, tuple[int, ...] | None, int]:
        """The path as an ``(n, 2)`` int array, the announcement and the support mask.

        Parameters
        ----------
        raw : bytes
            An encoded message.

        Returns
        -------
        cells : (n, 2) int64 array
        announce : tuple of int or None
        support : int

        Raises
        ------
        ValueError
            When ``raw`` is not a state message of the length its header announces.
        """
        kind, _, _, _, n, m = HEADER.unpack_from(raw)
        if kind != KIND_STATE or len(raw) != HEADER.size + 4 * n + 4 * m + _mask_bytes(m):
            raise ValueError("not a DPC state message")
        cells = np.frombuffer(raw, dtype="<i2", count=2 * n, offset=HEADER.size).reshape(n, 2)
        at = HEADER.size + 4 * n
        vector = np.frombuffer(raw, dtype="<u4", count=m, offset=at)
        support = int.from_bytes(raw[at + 4 * m :], "little")
        return cells.astype(np.int64), (tuple(vector.tolist()) if m else None), support

    @classmethod
    def decode(cls, raw: bytes) -> State:
        """The :class:`State` encoded in ``raw`` (the inverse of :meth:`encode`).

        Parameters
        ----------
        raw : bytes
            An encoded message.

        Returns
        -------
        State

        Raises
        ------
        ValueError
            As :meth:`body`.
        """
        origin, seq, version = cls.peek(raw)
        cells, announce, support = cls.body(raw)
        return cls(origin, seq, version, tuple(map(tuple, cells.tolist())), announce, support)
