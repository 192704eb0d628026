"""Plans from ``dpcopt solve`` as references for the controller.

A plan (SCENARIO.md, "Plan output") maps agent names to ``tau + 1`` cells; it
is read as a :class:`dpcopt.plan.Plan` by :func:`dpcopt.plan_io.read_plan`.
The controller follows it in metres (cell centres times the cell size), one
plan step every ``step_time`` seconds for every agent alike, so the plan's
synchrony, and with it its separation guarantee, carries over.

Examples
--------
>>> cells_to_metres([[0, 0], [1, 0]], 2.0).tolist()
[[1.0, 1.0], [3.0, 1.0]]
"""

from __future__ import annotations

import numpy as np

__all__ = ["cells_to_metres"]


def cells_to_metres(cells: np.ndarray, cell_size: float) -> np.ndarray:
    """Cell ``(x, y)`` -> the centre of the cell in metres: ``((x + 0.5) c, (y + 0.5) c)``.

    Parameters
    ----------
    cells : array_like
        Integer cell coordinates, any shape (typically ``(n, 2)``).
    cell_size : float
        Metres per cell ``c``.

    Returns
    -------
    numpy.ndarray
        Float array of the same shape: the cell centres (m).

    Examples
    --------
    >>> cells_to_metres([3, 4], 1.0).tolist()
    [3.5, 4.5]
    """
    return (np.asarray(cells, dtype=float) + 0.5) * float(cell_size)
