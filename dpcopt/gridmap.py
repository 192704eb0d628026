"""The occupancy grid of a scenario: which cells a vehicle may occupy.

Cells are ``(x, y)`` = (column, row), ``(0, 0)`` top-left (SCENARIO.md); the
map is stored as ``free[y, x]``, read-only.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from dpcopt.errors import ScenarioError

__all__ = ["GridMap", "FREE_CHARS", "BLOCKED_CHARS", "Cell"]

Cell = tuple[int, int]
"""A grid cell ``(x, y)``: column, row."""

FREE_CHARS = frozenset(".G")
BLOCKED_CHARS = frozenset("@OTW")


def _readonly(a: np.ndarray) -> np.ndarray:
    a = np.array(a, copy=True)
    a.setflags(write=False)
    return a


@dataclass(frozen=True)
class GridMap:
    """An occupancy grid: ``free[y, x]`` is True where a vehicle may be.

    Parameters
    ----------
    free : (H, W) array_like of bool
        Occupancy, indexed ``free[y, x]`` (row ``y``, column ``x``); stored as a
        read-only boolean copy.
    name : str, default ""
        A label (the map's file name, say); compared by ``==``.

    Raises
    ------
    ScenarioError
        If ``free`` is not a non-empty 2-D array (key ``map``).

    Examples
    --------
    >>> g = GridMap.from_rows(["..@", "..."])
    >>> g.width, g.height, g.is_free((2, 0)), g.is_free((2, 1))
    (3, 2, False, True)
    """

    free: np.ndarray
    name: str = ""

    def __post_init__(self) -> None:
        free = np.asarray(self.free)
        if free.ndim != 2 or free.shape[0] < 1 or free.shape[1] < 1:
            raise ScenarioError("expected a non-empty 2-D grid", key="map", value=list(free.shape))
        object.__setattr__(self, "free", _readonly(free.astype(bool)))

    @property
    def width(self) -> int:
        return int(self.free.shape[1])

    @property
    def height(self) -> int:
        return int(self.free.shape[0])

    def __repr__(self) -> str:
        name = f"{self.name!r}, " if self.name else ""
        return f"GridMap({name}{self.width}x{self.height}, {int((~self.free).sum())} blocked)"

    def __eq__(self, other: object) -> bool:
        # the generated __eq__ would compare arrays elementwise (an ambiguous truth value)
        if not isinstance(other, GridMap):
            return NotImplemented
        return self.name == other.name and np.array_equal(self.free, other.free)

    def __hash__(self) -> int:
        return hash((self.name, self.free.shape, self.free.tobytes()))

    def contains(self, cell: Cell) -> bool:
        """Whether a cell lies on the map, blocked or not.

        Parameters
        ----------
        cell : (int, int)
            ``(x, y)``: column, row.

        Returns
        -------
        bool
            ``0 <= x < width`` and ``0 <= y < height``.

        Examples
        --------
        >>> g = GridMap.empty(3, 2)
        >>> g.contains((2, 1)), g.contains((3, 0)), g.contains((0, -1))
        (True, False, False)
        """
        x, y = cell
        return 0 <= x < self.width and 0 <= y < self.height

    def is_free(self, cell: Cell) -> bool:
        """Whether a cell lies on the map and is not blocked.

        Parameters
        ----------
        cell : (int, int)
            ``(x, y)``: column, row.

        Returns
        -------
        bool
            False for a cell off the map (never an ``IndexError``).

        Examples
        --------
        >>> g = GridMap.from_rows([".@"])
        >>> g.is_free((0, 0)), g.is_free((1, 0)), g.is_free((5, 5))
        (True, False, False)
        """
        return self.contains(cell) and bool(self.free[cell[1], cell[0]])

    @property
    def blocked_cells(self) -> np.ndarray:
        """``(n, 2)`` array of the blocked cells' ``(x, y)``."""
        ys, xs = np.nonzero(~self.free)
        return np.stack([xs, ys], axis=1)

    @classmethod
    def empty(cls, width: int, height: int, name: str = "") -> GridMap:
        """A map with every cell free.

        Parameters
        ----------
        width, height : int
            Columns and rows.
        name : str, default ""
            The map's label.

        Returns
        -------
        GridMap

        Raises
        ------
        ScenarioError
            If ``width`` or ``height`` is below 1.

        Examples
        --------
        >>> GridMap.empty(4, 2)
        GridMap(4x2, 0 blocked)
        """
        return cls(np.ones((height, width), dtype=bool), name=name)

    @classmethod
    def from_rows(cls, rows: Sequence[str], name: str = "") -> GridMap:
        """Parse rows of ``.``/``G`` (free) and ``@``/``O``/``T``/``W`` (blocked).

        Parameters
        ----------
        rows : sequence of str
            Row ``y`` of the map is ``rows[y]``; all rows have the same length.
        name : str, default ""
            The map's label.

        Returns
        -------
        GridMap

        Raises
        ------
        ScenarioError
            For no rows, rows of different lengths or an unknown character
            (key ``map.rows``).

        Examples
        --------
        >>> GridMap.from_rows([".G", "@T"], name="m")
        GridMap('m', 2x2, 2 blocked)
        """
        if not rows:
            raise ScenarioError("expected at least one row", key="map.rows", value=[])
        width = len(rows[0])
        for y, row in enumerate(rows):
            if len(row) != width:
                raise ScenarioError(
                    f"row {y} has {len(row)} characters, expected {width}",
                    key="map.rows",
                    value=row,
                )
            bad = set(row) - FREE_CHARS - BLOCKED_CHARS
            if bad:
                raise ScenarioError(
                    f"row {y} has unknown characters {''.join(sorted(bad))!r}"
                    " (expected . G @ O T W)",
                    key="map.rows",
                    value=row,
                )
        free = np.array([[c in FREE_CHARS for c in row] for row in rows], dtype=bool)
        return cls(free, name=name)

    def to_rows(self) -> list[str]:
        """The map as rows of ``.`` (free) and ``@`` (blocked).

        Returns
        -------
        list of str
            One string per row, ``y = 0`` first; the inverse of :meth:`from_rows`
            up to the choice of characters (``G`` reads back as ``.``, ``O``/``T``/``W``
            as ``@``).

        Examples
        --------
        >>> GridMap.from_rows(["G.", "@T"]).to_rows()
        ['..', '@@']
        """
        return ["".join("." if f else "@" for f in row) for row in self.free]
