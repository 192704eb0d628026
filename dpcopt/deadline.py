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
    """A stage ran out of the method's time limit (not bad input: the result is ``unknown``).

    Raised by :meth:`Deadline.check`; the message names the limit and the stage.

    Examples
    --------
    >>> Deadline(0.0).check("graph building")
    Traceback (most recent call last):
    ...
    dpcopt.deadline.TimeLimitReached: time limit of 0 s reached during graph building
    """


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
        """Seconds since the deadline was set.

        Returns
        -------
        float
            Wall-clock seconds (``time.perf_counter``) since construction.

        Examples
        --------
        >>> Deadline(None).elapsed() >= 0
        True
        """
        return time.perf_counter() - self.start

    def remaining(self) -> float | None:
        """Seconds left (never below 0), or ``None`` without a limit.

        Returns
        -------
        float or None
            ``max(0, limit - elapsed)``; ``None`` when ``time_limit`` was ``None``.

        Examples
        --------
        >>> Deadline(0.0).remaining(), Deadline(None).remaining()
        (0.0, None)
        """
        if self._end is None:
            return None
        return max(0.0, self._end - time.perf_counter())

    def expired(self) -> bool:
        """True once the limit has run out (never without a limit).

        Returns
        -------
        bool
            Whether at least ``time_limit`` seconds have elapsed; always ``False``
            without a limit.

        Examples
        --------
        >>> Deadline(0.0).expired(), Deadline(None).expired()
        (True, False)
        """
        return self._end is not None and time.perf_counter() >= self._end

    def check(self, stage: str = "") -> None:
        """Raise :class:`TimeLimitReached` when the limit has run out.

        Parameters
        ----------
        stage : str, optional
            What is running (e.g. ``"model building"``), put in the message as
            ``"... during <stage>"``; the default ``""`` names no stage.

        Raises
        ------
        TimeLimitReached
            Naming ``stage`` so that the method's message says where the time went.

        Examples
        --------
        >>> Deadline(None).check("anything")  # no limit: never raises
        >>> Deadline(0.5).check()  # time left: returns None
        >>> Deadline(0.0).check()
        Traceback (most recent call last):
        ...
        dpcopt.deadline.TimeLimitReached: time limit of 0 s reached
        """
        if self.expired():
            where = f" during {stage}" if stage else ""
            raise TimeLimitReached(f"time limit of {self.limit:g} s reached{where}")
