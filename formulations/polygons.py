"""Regular polygons around and inside a disc, as half-planes ``n . d <= b``.

A communication constraint ``||d|| <= pi`` is a disc; a QP needs linear
constraints. Two polygons with ``m`` sides bracket the disc:

- the *outer* (circumscribed) polygon, ``n_j . d <= pi`` for unit normals
  ``n_j``, contains the disc: every point within ``pi`` satisfies it, so a
  problem constrained by it is a relaxation (used for lower bounds);
- the *inner* (inscribed) polygon, vertices on the circle, ``n_j . d <=
  pi cos(pi / m)``, lies inside the disc: whatever satisfies it is truly
  within ``pi`` (used for plans). Rotating it so that a vertex points at a
  given direction keeps every point of that ray up to ``pi`` inside it.

Examples
--------
>>> import numpy as np
>>> outer = outer_polygon(1.0, 4)
>>> outer.contains(np.array([[0.99, 0.99], [1.01, 0.0]])).tolist()
[True, False]
>>> inner = inner_polygon(1.0, 4, vertex_angle=0.0)
>>> inner.contains(np.array([[1.0, 0.0], [0.6, 0.6]])).tolist()
[True, False]
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["HalfPlanes", "outer_polygon", "inner_polygon", "polygon_normals", "inner_offset"]


@dataclass(frozen=True)
class HalfPlanes:
    """The polygon ``{d : normals @ d <= offsets}``; ``normals`` is ``(m, 2)``.

    Attributes
    ----------
    normals : (m, 2) float ndarray
        One normal per half-plane (unit normals for the polygons built here).
    offsets : (m,) float ndarray
        The right-hand sides ``b_j``, in the units of ``d`` (cells).

    Raises
    ------
    ValueError
        When the shapes are not ``(m, 2)`` and ``(m,)``.

    Examples
    --------
    >>> import numpy as np
    >>> square = HalfPlanes(np.array([[1, 0], [-1, 0], [0, 1], [0, -1]]), np.ones(4))
    >>> square.contains(np.array([[0.5, -1.0], [1.5, 0.0]])).tolist()
    [True, False]
    """

    normals: np.ndarray
    offsets: np.ndarray

    def __post_init__(self) -> None:
        n = np.asarray(self.normals, dtype=float)
        b = np.asarray(self.offsets, dtype=float)
        if n.ndim != 2 or n.shape[1] != 2 or b.shape != (n.shape[0],):
            raise ValueError(
                f"expected (m, 2) normals and (m,) offsets, got {n.shape} and {b.shape}"
            )
        object.__setattr__(self, "normals", n)
        object.__setattr__(self, "offsets", b)

    def contains(self, points: np.ndarray, *, tolerance: float = 0.0) -> np.ndarray:
        """Whether each ``(n, 2)`` point satisfies every half-plane.

        Parameters
        ----------
        points : (n, 2) or (2,) array-like
            Points ``d`` in the plane.
        tolerance : float, default 0.0
            Slack added to every offset: ``normals @ d <= offsets + tolerance``.

        Returns
        -------
        (n,) bool ndarray

        Examples
        --------
        >>> outer_polygon(1.0, 4).contains([1.0 + 1e-9, 0.0], tolerance=1e-6).tolist()
        [True]
        """
        pts = np.atleast_2d(np.asarray(points, dtype=float))
        return np.all(pts @ self.normals.T <= self.offsets + tolerance, axis=1)


def _check(radius: float, sides: int) -> None:
    if isinstance(sides, bool) or not isinstance(sides, (int, np.integer)) or sides < 3:
        raise ValueError(f"expected an integer number of sides >= 3, got {sides!r}")
    if not (radius >= 0 and math.isfinite(radius)):
        raise ValueError(f"expected a finite radius >= 0, got {radius!r}")


def polygon_normals(angles: np.ndarray, sides: int) -> np.ndarray:
    """``(n, sides, 2)`` unit normals at ``angles[i] + 2 pi j / sides``.

    Parameters
    ----------
    angles : (n,) array-like
        The first normal's angle of each polygon, in radians from the ``x`` axis.
    sides : int
        Normals per polygon, evenly spaced counter-clockwise.

    Returns
    -------
    (n, sides, 2) float ndarray
        ``[cos, sin]`` of each angle.

    Examples
    --------
    >>> polygon_normals(np.array([0.0]), 4).round(12).tolist()
    [[[1.0, 0.0], [0.0, 1.0], [-1.0, 0.0], [-0.0, -1.0]]]
    """
    theta = np.asarray(angles, dtype=float)[:, None] + 2 * np.pi * np.arange(sides) / sides
    return np.stack([np.cos(theta), np.sin(theta)], axis=-1)


def inner_offset(radius: float | np.ndarray, sides: int) -> float | np.ndarray:
    """Distance from the centre to each edge of the inscribed polygon (its apothem).

    Parameters
    ----------
    radius : float or ndarray
        The disc's radius (the polygon's circumradius); an array gives one apothem each.
    sides : int
        The polygon's number of sides (not checked here; >= 3 is meaningful).

    Returns
    -------
    float or ndarray
        ``radius * cos(pi / sides)``, shaped like ``radius``.

    Examples
    --------
    >>> round(inner_offset(2.0, 4), 12)
    1.414213562373
    """
    return radius * math.cos(math.pi / sides)


def outer_polygon(radius: float, sides: int = 16, *, angle: float = 0.0) -> HalfPlanes:
    """The circumscribed ``sides``-gon of the disc of ``radius``: contains the disc.

    Parameters
    ----------
    radius : float
        The disc's radius (finite, >= 0); every edge is at this distance from the centre.
    sides : int, default 16
        Number of sides, an integer >= 3.
    angle : float, default 0.0
        Angle (radians) of the first edge's normal.

    Returns
    -------
    HalfPlanes
        ``sides`` half-planes ``n_j . d <= radius``.

    Raises
    ------
    ValueError
        When ``sides`` is not an integer >= 3 or ``radius`` is not finite and >= 0.

    Examples
    --------
    >>> import numpy as np
    >>> outer_polygon(1.0, 4).contains(np.array([[1.0, 1.0], [0.0, 1.1]])).tolist()
    [True, False]
    >>> outer_polygon(1.0, 2)
    Traceback (most recent call last):
    ...
    ValueError: expected an integer number of sides >= 3, got 2
    """
    _check(radius, sides)
    normals = polygon_normals(np.array([angle]), sides)[0]
    return HalfPlanes(normals, np.full(sides, float(radius)))


def inner_polygon(radius: float, sides: int = 16, *, vertex_angle: float = 0.0) -> HalfPlanes:
    """The inscribed ``sides``-gon, with a vertex at ``vertex_angle``: inside the disc.

    Parameters
    ----------
    radius : float
        The disc's radius (finite, >= 0): the polygon's vertices lie on its circle.
    sides : int, default 16
        Number of sides, an integer >= 3.
    vertex_angle : float, default 0.0
        Direction (radians from the ``x`` axis) of one vertex: the ray that way
        is inside the polygon up to ``radius``.

    Returns
    -------
    HalfPlanes
        ``sides`` half-planes ``n_j . d <= radius cos(pi / sides)``.

    Raises
    ------
    ValueError
        When ``sides`` is not an integer >= 3 or ``radius`` is not finite and >= 0.

    Examples
    --------
    >>> import math, numpy as np
    >>> p = inner_polygon(1.0, 8, vertex_angle=math.pi / 2)
    >>> p.contains(np.array([[0.0, 1.0], [0.0, 1.01]]), tolerance=1e-12).tolist()
    [True, False]
    """
    _check(radius, sides)
    # Edge normals sit halfway between consecutive vertices.
    normals = polygon_normals(np.array([vertex_angle + math.pi / sides]), sides)[0]
    return HalfPlanes(normals, np.full(sides, inner_offset(float(radius), sides)))
