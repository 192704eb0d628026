"""One clock for every method: wall time since the start and what is left of a time limit.

``--time-limit`` is a promise for every method and every stage of it (graph
building, model building, each solver call), so they all read the same
:class:`Deadline` and stop with their best result so far when it runs out.
Stages that cannot return a partial result raise :class:`TimeLimitReached`,
which the method turns into an ``unknown`` outcome.
"""

from __future__ import annotations

import time

__all__ = ["Deadline", "TimeLimitReached"]


class TimeLimitReached(Exception):
    """A stage ran out of the method's time limit (not bad input: the result is ``unknown``)."""


class Deadline:
    """Wall time since construction, and whether ``time_limit`` seconds have run out.

    Parameters
    ----------
    time_limit : float or None
        Seconds from now; ``None`` means no limit.

    Examples
    --------
    >>> d = Deadline(None)
    >>> d.expired(), d.remaining()
    (False, None)
    >>> Deadline(0.0).expired()
    True
    >>> Deadline(3600).remaining() > 3599
    True
    """

    __slots__ = ("start", "limit", "_end")

    def __init__(self, time_limit: float | None) -> None:
        self.start = time.perf_counter()
        self.limit = None if time_limit is None else float(time_limit)
        self._end = None if time_limit is None else self.start + float(time_limit)

    def elapsed(self) -> float:
        """Seconds since the deadline was set."""
        return time.perf_counter() - self.start

    def remaining(self) -> float | None:
        """Seconds left (never below 0), or ``None`` without a limit."""
        if self._end is None:
            return None
        return max(0.0, self._end - time.perf_counter())

    def expired(self) -> bool:
        """True once the limit has run out (never without a limit)."""
        return self._end is not None and time.perf_counter() >= self._end

    def check(self, stage: str = "") -> None:
        """Raise :class:`TimeLimitReached` when the limit has run out.

        Raises
        ------
        TimeLimitReached
            Naming ``stage`` so that the method's message says where the time went.
        """
        if self.expired():
            where = f" during {stage}" if stage else ""
            raise TimeLimitReached(f"time limit of {self.limit:g} s reached{where}")
