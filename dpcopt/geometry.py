"""Closest approach of two agents moving in straight lines: the one kernel.

The grid validator, the continuous validator and DPC's separation penalty
all ask the same question (SCENARIO.md, separation ``motion``): two agents
move at constant speed from ``p(t)`` to ``p(t + 1)``; how close do they come?
Their separation is ``d0 + s (d1 - d0)`` for ``s`` in ``[0, 1]``, whose squared
norm is a quadratic in ``s``, minimised in closed form at ``-d0.e / e.e``
clipped to ``[0, 1]`` (``e = d1 - d0``). The test oracle (``tests/oracle.py``)
keeps its own copy on purpose.
"""

from __future__ import annotations

import numpy as np

__all__ = ["closest_approach", "closest_approach_sq"]


def closest_approach_sq(
    dx0: np.ndarray, dy0: np.ndarray, dx1: np.ndarray, dy1: np.ndarray
) -> np.ndarray:
    """Squared closest approach, on separate x and y planes (cheaper than a trailing axis).

    Parameters
    ----------
    dx0, dy0 : ndarray
        Relative position (x and y) of the two agents at the start of the step.
    dx1, dy1 : ndarray
        The same at the end of the step (broadcast together).

    Returns
    -------
    ndarray
        ``min over s in [0, 1] of ||d0 + s (d1 - d0)||^2``, elementwise.

    Examples
    --------
    >>> import numpy as np
    >>> float(closest_approach_sq(np.array(-1.0), np.array(1.0), np.array(1.0), np.array(1.0)))
    1.0
    """
    dx0, dy0 = np.asarray(dx0, dtype=float), np.asarray(dy0, dtype=float)
    ex, ey = np.asarray(dx1, dtype=float) - dx0, np.asarray(dy1, dtype=float) - dy0
    ee = ex * ex + ey * ey
    s = np.zeros_like(ee)
    np.divide(-(dx0 * ex + dy0 * ey), ee, out=s, where=ee > 0)  # not moving apart: s = 0
    np.clip(s, 0.0, 1.0, out=s)
    cx, cy = dx0 + s * ex, dy0 + s * ey
    return cx * cx + cy * cy


def closest_approach(d0: np.ndarray, d1: np.ndarray) -> np.ndarray:
    """Minimum of ``||d0 + s (d1 - d0)||`` over ``s in [0, 1]``, elementwise.

    Parameters
    ----------
    d0, d1 : (..., 2) ndarray
        Relative positions of two agents at the two ends of a step.

    Returns
    -------
    ndarray
        The closest approach, shape ``d0.shape[:-1]``.

    Examples
    --------
    >>> import numpy as np
    >>> float(closest_approach(np.array([-1.0, 1.0]), np.array([1.0, 1.0])))  # passing by
    1.0
    >>> float(closest_approach(np.array([1.0, 0.0]), np.array([-1.0, 0.0])))  # a swap
    0.0
    >>> float(closest_approach(np.array([1.0, 0.0]), np.array([1.0, 0.0])))  # following
    1.0
    """
    d0 = np.asarray(d0, dtype=float)
    d1 = np.asarray(d1, dtype=float)
    return np.sqrt(closest_approach_sq(d0[..., 0], d0[..., 1], d1[..., 0], d1[..., 1]))
