"""Convex free regions around grid cells: rectangles of free cells.

A waypoint kept in a convex set of free space keeps every segment between
two waypoints of that set in free space too. The refinement therefore gives
each step ``t -> t + 1`` of a grid path one box that contains both cells
(for a diagonal move the 2x2 block, free because corners are never cut) and
keeps both ends of that step inside it. A box is grown greedily from those
cells, one free row or column at a time in turn on each side, up to
``radius`` cells beyond them; it is then shrunk by ``clearance`` so that
waypoints stay that far from blocked squares and the map's edge.

Examples
--------
>>> from dpcopt.scenario import GridMap
>>> g = GridMap.from_rows(["....", ".@..", "...."])
>>> free_box(g, [(0, 0)], radius=1)
CellBox(x0=0, x1=1, y0=0, y1=0)
>>> free_box(g, [(2, 1), (3, 2)], radius=3)
CellBox(x0=2, x1=3, y0=0, y1=2)
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from dpcopt.scenario import GridMap

__all__ = [
    "CellBox",
    "free_box",
    "segment_regions",
    "waypoint_regions",
    "check_clearance",
    "CLEARANCE_RANGE",
]

CLEARANCE_RANGE = (0.0, 0.5)
"""Open interval of the clearance: above 0 because blocked squares are closed (a box
touching one lets a waypoint touch it, which :mod:`dpcopt.continuous` rejects),
below 0.5 so that a one-cell box keeps a point."""


def check_clearance(clearance: float) -> float:
    """``clearance`` as a float when it lies in :data:`CLEARANCE_RANGE`.

    Parameters
    ----------
    clearance : float
        Distance (cell units) a box keeps from blocked squares and the map's edge.

    Returns
    -------
    float
        The same value.

    Raises
    ------
    ValueError
        Not a number in ``(0, 0.5)``, naming the field first (``"clearance: ..."``).

    Examples
    --------
    >>> check_clearance(0.05)
    0.05
    >>> check_clearance(0.0)
    Traceback (most recent call last):
    ...
    ValueError: clearance: expected a number in (0, 0.5), got 0.0
    """
    low, high = CLEARANCE_RANGE
    c = clearance
    if isinstance(c, bool) or not isinstance(c, (int, float)) or not low < c < high:
        raise ValueError(f"clearance: expected a number in ({low:g}, {high:g}), got {c!r}")
    return float(c)


@dataclass(frozen=True)
class CellBox:
    """The cells ``x0..x1`` by ``y0..y1`` (inclusive).

    Attributes
    ----------
    x0, x1 : int
        First and last column, ``x0 <= x1``.
    y0, y1 : int
        First and last row, ``y0 <= y1``.

    Raises
    ------
    ValueError
        When ``x0 > x1`` or ``y0 > y1``.

    Examples
    --------
    >>> CellBox(0, 2, 1, 1)
    CellBox(x0=0, x1=2, y0=1, y1=1)
    >>> CellBox(2, 0, 1, 1)
    Traceback (most recent call last):
    ...
    ValueError: expected x0 <= x1 and y0 <= y1, got CellBox(x0=2, x1=0, y0=1, y1=1)
    """

    x0: int
    x1: int
    y0: int
    y1: int

    def __post_init__(self) -> None:
        if self.x0 > self.x1 or self.y0 > self.y1:
            raise ValueError(f"expected x0 <= x1 and y0 <= y1, got {self}")

    def bounds(self, clearance: float = 0.0) -> np.ndarray:
        """``[[x_lo, y_lo], [x_hi, y_hi]]`` in the plane, shrunk by ``clearance``.

        Cell ``(x, y)`` is the unit square centred on ``(x, y)``.

        Parameters
        ----------
        clearance : float, default 0.0
            Distance (cell units) to keep from every side of the box.

        Returns
        -------
        (2, 2) float ndarray
            Lower-left and upper-right corners.

        Examples
        --------
        >>> CellBox(0, 2, 1, 1).bounds().tolist()
        [[-0.5, 0.5], [2.5, 1.5]]
        >>> CellBox(0, 2, 1, 1).bounds(0.25).tolist()
        [[-0.25, 0.75], [2.25, 1.25]]
        """
        return np.array(
            [
                [self.x0 - 0.5 + clearance, self.y0 - 0.5 + clearance],
                [self.x1 + 0.5 - clearance, self.y1 + 0.5 - clearance],
            ]
        )


class _BlockedCounts:
    """Blocked cells in any rectangle in O(1), from a summed-area table."""

    def __init__(self, grid: GridMap) -> None:
        self.width, self.height = grid.width, grid.height
        s = np.zeros((grid.height + 1, grid.width + 1), dtype=np.int64)
        s[1:, 1:] = np.cumsum(np.cumsum(~grid.free, axis=0), axis=1)
        self.table = s

    def all_free(self, x0: int, x1: int, y0: int, y1: int) -> bool:
        if x0 < 0 or y0 < 0 or x1 >= self.width or y1 >= self.height:
            return False
        s = self.table
        return int(s[y1 + 1, x1 + 1] - s[y0, x1 + 1] - s[y1 + 1, x0] + s[y0, x0]) == 0


def free_box(
    grid: GridMap,
    cells: Sequence[tuple[int, int]],
    *,
    radius: int = 2,
    _counts: _BlockedCounts | None = None,
) -> CellBox:
    """The free rectangle grown around ``cells`` (see the module docstring).

    Parameters
    ----------
    grid : GridMap
        The map; a box never leaves it.
    cells : sequence of (x, y)
        The cells the box must contain (one cell, or the two ends of a step).
    radius : int, default 2
        How many cells the box may grow beyond the bounding box of ``cells``
        on each side (an integer >= 0).
    _counts : optional
        Internal: a precomputed blocked-cell table of ``grid``, shared between
        calls by :func:`segment_regions`; leave it ``None``.

    Returns
    -------
    CellBox
        A rectangle of free cells containing ``cells``.

    Raises
    ------
    ValueError
        When ``radius`` is not an integer >= 0, or the bounding box of ``cells``
        itself is not free (for instance a diagonal that cuts a corner).

    Examples
    --------
    >>> from dpcopt.scenario import GridMap
    >>> g = GridMap.from_rows(["...", ".@."])
    >>> free_box(g, [(0, 0)], radius=0)
    CellBox(x0=0, x1=0, y0=0, y1=0)
    >>> free_box(g, [(0, 0), (1, 1)])
    Traceback (most recent call last):
    ...
    ValueError: expected free cells, got [(0, 0), (1, 1)] (bounding box not free)
    """
    if isinstance(radius, bool) or not isinstance(radius, (int, np.integer)) or radius < 0:
        raise ValueError(f"expected an integer radius >= 0, got {radius!r}")
    counts = _counts if _counts is not None else _BlockedCounts(grid)
    xs = [int(c[0]) for c in cells]
    ys = [int(c[1]) for c in cells]
    box = [min(xs), max(xs), min(ys), max(ys)]
    if not counts.all_free(*box):
        raise ValueError(
            f"expected free cells, got {list(zip(xs, ys, strict=True))} (bounding box not free)"
        )
    limit = [box[0] - radius, box[1] + radius, box[2] - radius, box[3] + radius]
    # Round robin over the sides so that the box grows evenly; stop after a
    # full turn without growth.
    side, failures = 0, 0
    while failures < 4:
        x0, x1, y0, y1 = box
        strip = (
            (x0 - 1, x0 - 1, y0, y1),
            (x1 + 1, x1 + 1, y0, y1),
            (x0, x1, y0 - 1, y0 - 1),
            (x0, x1, y1 + 1, y1 + 1),
        )[side]
        step = -1 if side in (0, 2) else 1
        new = box[side] + step
        within = new >= limit[side] if step < 0 else new <= limit[side]
        if within and counts.all_free(*strip):
            box[side] = new
            failures = 0
        else:
            failures += 1
        side = (side + 1) % 4
    return CellBox(*box)


def segment_regions(
    grid: GridMap, path: np.ndarray, *, radius: int = 2, clearance: float = 0.05
) -> np.ndarray:
    """``(T, 2, 2)`` box bounds (``[[x_lo, y_lo], [x_hi, y_hi]]``) for each step of ``path``.

    Boxes of identical steps are computed once.

    Parameters
    ----------
    grid : GridMap
        The map.
    path : (T + 1, 2) int array-like
        One agent's cells; step ``t`` goes from ``path[t]`` to ``path[t + 1]``.
    radius : int, default 2
        As in :func:`free_box`.
    clearance : float, default 0.05
        Shrinks every box by this much (cell units), in ``(0, 0.5)``
        (:func:`check_clearance`).

    Returns
    -------
    (T, 2, 2) float ndarray
        ``[[x_lo, y_lo], [x_hi, y_hi]]`` of the box of each step.

    Raises
    ------
    ValueError
        When ``clearance`` is outside ``(0, 0.5)``, or from :func:`free_box` (a
        step whose two cells' bounding box is not free).

    Examples
    --------
    >>> from dpcopt.scenario import GridMap
    >>> g = GridMap.from_rows(["...", ".@."])
    >>> segment_regions(g, [(0, 1), (0, 0), (1, 0)], radius=1, clearance=0.25).tolist()
    [[[-0.25, -0.25], [0.25, 1.25]], [[-0.25, -0.25], [2.25, 0.25]]]
    """
    clearance = check_clearance(clearance)
    counts = _BlockedCounts(grid)
    cache: dict[tuple[int, int, int, int], np.ndarray] = {}
    path = np.asarray(path, dtype=int)
    out = np.empty((max(len(path) - 1, 0), 2, 2))
    for t in range(len(path) - 1):
        a, b = path[t], path[t + 1]
        key = (int(a[0]), int(a[1]), int(b[0]), int(b[1]))
        if key not in cache:
            box = free_box(grid, [tuple(a), tuple(b)], radius=radius, _counts=counts)
            cache[key] = box.bounds(clearance)
        out[t] = cache[key]
    return out


def waypoint_regions(regions: np.ndarray) -> np.ndarray:
    """``(T + 1, 2, 2)`` bounds for each waypoint: the boxes of the steps it ends and starts.

    Parameters
    ----------
    regions : (T, 2, 2) array-like
        Box bounds per step, as from :func:`segment_regions`, ``T >= 1``.

    Returns
    -------
    (T + 1, 2, 2) float ndarray
        Waypoint 0 gets the first box, waypoint ``T`` the last, and each inner
        waypoint ``t`` the intersection of the boxes of steps ``t - 1`` and ``t``.

    Examples
    --------
    >>> r = np.array([[[0, 0], [2, 2]], [[1, -1], [3, 1]]], dtype=float)
    >>> waypoint_regions(r)[1].tolist()
    [[1.0, 0.0], [2.0, 1.0]]
    """
    regions = np.asarray(regions, dtype=float)
    t = len(regions)
    out = np.empty((t + 1, 2, 2))
    out[:t] = regions
    out[t] = regions[-1]
    out[1:t, 0] = np.maximum(regions[:-1, 0], regions[1:, 0])
    out[1:t, 1] = np.minimum(regions[:-1, 1], regions[1:, 1])
    return out
