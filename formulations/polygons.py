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
    """The polygon ``{d : normals @ d <= offsets}``; ``normals`` is ``(m, 2)``."""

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
        """Whether each ``(n, 2)`` point satisfies every half-plane."""
        pts = np.atleast_2d(np.asarray(points, dtype=float))
        return np.all(pts @ self.normals.T <= self.offsets + tolerance, axis=1)


def _check(radius: float, sides: int) -> None:
    if isinstance(sides, bool) or not isinstance(sides, (int, np.integer)) or sides < 3:
        raise ValueError(f"expected an integer number of sides >= 3, got {sides!r}")
    if not (radius >= 0 and math.isfinite(radius)):
        raise ValueError(f"expected a finite radius >= 0, got {radius!r}")


def polygon_normals(angles: np.ndarray, sides: int) -> np.ndarray:
    """``(n, sides, 2)`` unit normals at ``angles[i] + 2 pi j / sides``.

    Examples
    --------
    >>> polygon_normals(np.array([0.0]), 4).round(12).tolist()
    [[[1.0, 0.0], [0.0, 1.0], [-1.0, 0.0], [-0.0, -1.0]]]
    """
    theta = np.asarray(angles, dtype=float)[:, None] + 2 * np.pi * np.arange(sides) / sides
    return np.stack([np.cos(theta), np.sin(theta)], axis=-1)


def inner_offset(radius: float | np.ndarray, sides: int) -> float | np.ndarray:
    """Distance from the centre to each edge of the inscribed polygon (its apothem)."""
    return radius * math.cos(math.pi / sides)


def outer_polygon(radius: float, sides: int = 16, *, angle: float = 0.0) -> HalfPlanes:
    """The circumscribed ``sides``-gon of the disc of ``radius``: contains the disc."""
    _check(radius, sides)
    normals = polygon_normals(np.array([angle]), sides)[0]
    return HalfPlanes(normals, np.full(sides, float(radius)))


def inner_polygon(radius: float, sides: int = 16, *, vertex_angle: float = 0.0) -> HalfPlanes:
    """The inscribed ``sides``-gon, with a vertex at ``vertex_angle``: inside the disc."""
    _check(radius, sides)
    # Edge normals sit halfway between consecutive vertices.
    normals = polygon_normals(np.array([vertex_angle + math.pi / sides]), sides)[0]
    return HalfPlanes(normals, np.full(sides, inner_offset(float(radius), sides)))
