"""Which total costs a plan can have: the levels of the ``budget`` search.

An agent's path cost is ``A + B sqrt(2)`` under ``distance`` (``A``
orthogonal and ``B`` diagonal moves) and an integer under ``time``. Every
path from ``s`` to ``g`` in ``tau`` steps obeys, on any map,

- ``A + B >= max(|dx|, |dy|)`` and ``A + 2B >= |dx| + |dy|`` (each move
  changes a coordinate by at most 1; a diagonal changes both),
- ``A = |dx| + |dy|`` modulo 2 (a diagonal keeps the parity of ``x + y``),
- ``A + B <= tau``,

so an agent's *extra* cost over its bound ``L_k`` lies in a small discrete
set ``E_k`` (a superset of what it can really achieve). Total extras are
sums over agents, and the search visits them in increasing order: a
*level* ``lam`` and its *allocations* ``e`` (one extra per agent, summing
to ``lam``). Every plan of total ``L + lam`` has its exact extras among the
allocations of level ``lam``.

Examples
--------
>>> e = agent_extras("distance", 8, (3, 3), bound=3 * 2 ** 0.5, horizon=6, limit=1.2)
>>> np.round(e, 3).tolist()
[0.0, 0.586, 1.172]
>>> agent_extras("time", 4, (2, 1), bound=3.0, horizon=6, limit=10.0).tolist()
[0.0, 1.0, 2.0, 3.0]
>>> levels = Levels([np.array([0.0, 1.0]), np.array([0.0, 1.0, 2.0])])
>>> levels.after(-1.0), levels.after(0.0), levels.allocations(1.0)
(0.0, 1.0, [(0.0, 1.0), (1.0, 0.0)])
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["agent_extras", "Levels", "KEY_DIGITS"]

KEY_DIGITS = 7  # extras closer than 1e-7 are the same level (costs are exact to ~1e-12)
_ROOT2 = math.sqrt(2.0)


def agent_extras(
    rule: str, moves: int, delta: tuple[int, int], *, bound: float, horizon: int, limit: float
) -> np.ndarray:
    """Sorted possible extra costs ``<= limit`` of one agent over its bound ``bound``.

    The set is the superset ``E_k`` of the module docstring: every ``A + B sqrt(2) - bound``
    (``distance``) or every integer ``c - bound`` (``time``) that the move-count
    conditions allow, rounded to :data:`KEY_DIGITS` digits. It always contains ``0.0``.

    Parameters
    ----------
    rule : str
        The cost rule, ``"distance"`` or ``"time"`` (any other value is read as
        ``"distance"``).
    moves : int
        The grid connectivity, 4 or 8; diagonal moves (``B > 0``) are counted only
        when it is 8. Ignored under ``time``.
    delta : tuple of int
        ``(dx, dy)``, the goal minus the start in grid coordinates (signs are
        ignored). Ignored under ``time``.
    bound : float
        The agent's lower bound ``L_k`` (its cheapest cost alone at this horizon).
    horizon : int
        The horizon ``tau`` in steps: at most ``tau`` moves, and under ``time`` a cost
        of at most ``tau``.
    limit : float
        The largest extra of interest; larger extras are left out.

    Returns
    -------
    numpy.ndarray
        1-D float array, sorted and distinct, starting with ``0.0``.

    Examples
    --------
    A 3-by-3 diagonal under ``distance`` with 8 moves: bound ``3 sqrt(2)``, and the next
    paths swap a diagonal for two orthogonal moves (``+2 - sqrt(2)`` each):

    >>> e = agent_extras("distance", 8, (3, 3), bound=3 * 2 ** 0.5, horizon=6, limit=1.2)
    >>> np.round(e, 3).tolist()
    [0.0, 0.586, 1.172]

    Under ``time`` the extras are the integers up to ``horizon - bound``:

    >>> agent_extras("time", 4, (2, 1), bound=3.0, horizon=6, limit=10.0).tolist()
    [0.0, 1.0, 2.0, 3.0]
    """
    if rule == "time":
        top = min(limit, horizon - bound)
        return np.arange(0.0, math.floor(top + 1e-9) + 1.0) if top >= 0 else np.zeros(1)
    dx, dy = abs(int(delta[0])), abs(int(delta[1]))
    cheb, taxi = max(dx, dy), dx + dy
    values = []
    b_range = range(horizon + 1) if moves == 8 else range(1)
    for b in b_range:
        base = b * _ROOT2 - bound
        if base > limit + 1e-9:
            break
        a_min = max(cheb - b, taxi - 2 * b, 0)
        a_min += (a_min - taxi) % 2
        for a in range(a_min, horizon - b + 1, 2):
            v = a + base
            if v > limit + 1e-9:
                break
            if v >= -1e-9:
                values.append(max(v, 0.0))
    out = np.unique(np.round(values, KEY_DIGITS)) if values else np.zeros(0)
    return out if len(out) and out[0] == 0.0 else np.concatenate([[0.0], out])


class Levels:
    """Sorted distinct sums of one extra per agent, found lazily above a given level.

    Parameters
    ----------
    extras : list of numpy.ndarray
        One 1-D array per agent: its possible extras (as :func:`agent_extras` gives
        them), sorted ascending. They are stored as float arrays in ``self.extras``.

    Examples
    --------
    >>> levels = Levels([np.array([0.0, 1.0]), np.array([0.0, 1.0, 2.0])])
    >>> levels.after(0.0), levels.count(1.0), levels.allocations(1.0)
    (1.0, 2, [(0.0, 1.0), (1.0, 0.0)])
    """

    def __init__(self, extras: list[np.ndarray]) -> None:
        self.extras = [np.asarray(e, dtype=float) for e in extras]

    def _sums(self, limit: float) -> np.ndarray:
        sums = np.zeros(1)
        for e in self.extras:
            s = (sums[:, None] + e[None, e <= limit + 1e-9]).ravel()
            sums = np.unique(np.round(s[s <= limit + 1e-9], KEY_DIGITS))
        return sums

    def after(self, level: float) -> float | None:
        """The smallest total extra above ``level`` (``None`` if there is none).

        Parameters
        ----------
        level : float
            The current level; totals within ``10**-KEY_DIGITS`` of it do not count as
            above it. A negative level gives the smallest total, ``0.0``.

        Returns
        -------
        float or None
            The next level, or ``None`` when ``level`` is at or above the largest total.

        Examples
        --------
        >>> levels = Levels([np.array([0.0, 1.0]), np.array([0.0, 1.0, 2.0])])
        >>> levels.after(-1.0), levels.after(0.0), levels.after(2.5), levels.after(3.0)
        (0.0, 1.0, 3.0, None)
        """
        top = max(max(float(e.max()) for e in self.extras) * len(self.extras), 0.0)
        window = 1.0
        while True:
            limit = max(level, 0.0) + window
            sums = self._sums(limit)
            above = sums[sums > level + 10**-KEY_DIGITS]
            if len(above):
                return float(above[0])
            if limit >= top:
                return None
            window *= 2.0

    def count(self, level: float) -> int:
        """How many allocations sum to ``level``.

        Parameters
        ----------
        level : float
            A total extra, compared after rounding to :data:`KEY_DIGITS` digits.

        Returns
        -------
        int
            The number of tuples (one extra per agent) summing to ``level``; 0 when it is
            not a level.

        Examples
        --------
        >>> levels = Levels([np.array([0.0, 1.0]), np.array([0.0, 1.0, 2.0])])
        >>> levels.count(0.0), levels.count(2.0), levels.count(0.5)
        (1, 2, 0)
        """
        key = round(level, KEY_DIGITS)
        counts = {0.0: 1}
        for e in self.extras:
            nxt: dict[float, int] = {}
            for s, c in counts.items():
                for v in e:
                    t = round(s + v, KEY_DIGITS)
                    if t <= key + 1e-9:
                        nxt[t] = nxt.get(t, 0) + c
            counts = nxt
        return counts.get(key, 0)

    def allocations(self, level: float) -> list[tuple[float, ...]]:
        """Every allocation summing to ``level`` (call :meth:`count` first: there may be many).

        Parameters
        ----------
        level : float
            A total extra, compared after rounding to :data:`KEY_DIGITS` digits.

        Returns
        -------
        list of tuple of float
            Each allocation as one extra per agent (in agent order), in lexicographic
            order; empty when ``level`` is not a level.

        Examples
        --------
        >>> levels = Levels([np.array([0.0, 1.0]), np.array([0.0, 1.0, 2.0])])
        >>> levels.allocations(2.0)
        [(0.0, 2.0), (1.0, 1.0)]
        """
        key = round(level, KEY_DIGITS)
        out: list[tuple[float, ...]] = []

        def walk(k: int, used: float, prefix: tuple[float, ...]) -> None:
            if k == len(self.extras):
                if abs(used - key) <= 1e-9:
                    out.append(prefix)
                return
            for v in self.extras[k]:
                t = round(used + v, KEY_DIGITS)
                if t > key + 1e-9:
                    break
                walk(k + 1, t, prefix + (float(v),))

        walk(0, 0.0, ())
        return out
