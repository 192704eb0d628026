"""Avoidance potential of eqs. (17)-(18) and the static obstacles it acts on.

For a separation vector ``x`` (``eta_hat_k - eta_hat_l`` between agents, or
from the nearest point of an obstacle to ``eta_hat_k``), ``s = ||x||^2`` and
``r < R``::

    V(x)     = ( min{0, (s - R^2) / (s - r^2)} )^2                (17, corrected)
    dV/dx    = 4 (R^2 - r^2) (s - R^2) / (s - r^2)^3 * x  for r < ||x|| < R   (18)
    dV/dx    = 0                                           for ||x|| >= R

(PAPER_NOTES section 2: the paper prints ``R^2`` in both numerator and
denominator.) ``V`` grows without bound as ``||x|| -> r``. Inside ``r`` the
paper's expression is meaningless (it would read 0); these functions return
``inf`` (potential) and ``nan`` (gradient) there so that nothing silently
treats a breach as safe.

For a convex obstacle, ``grad ||p - proj(p)||^2 = 2 (p - proj(p))``, so the
same formula with ``x = p - proj(p)`` is the exact gradient of the obstacle
potential with respect to the agent's position.

Examples
--------
>>> import numpy as np
>>> float(potential(np.array([2.0, 0.0]), R=3.0, r=1.0))  # ((4 - 9) / (4 - 1))^2 = 25/9
2.777777777777778
>>> potential_gradient(np.array([4.0, 0.0]), R=3.0, r=1.0).tolist()
[0.0, 0.0]
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["potential", "potential_gradient", "gradient_factor", "Obstacles"]


def _check_radii(R: float, r: float) -> None:
    if not (0 < r < R):
        raise ValueError(f"expected 0 < r < R, got r={r!r}, R={R!r}")


def potential(x: np.ndarray, *, R: float, r: float) -> np.ndarray:
    """``V_kl`` of eq. (17) for separation vectors ``x`` (last axis: coordinates).

    Parameters
    ----------
    x : numpy.ndarray
        Separation vectors (m), shape ``(..., d)``.
    R : float
        Detection radius (m): the potential is 0 for ``||x|| >= R``.
    r : float
        Safe distance (m), ``0 < r < R``: the potential is infinite at and
        inside it.

    Returns
    -------
    numpy.ndarray
        ``V`` (dimensionless), shape ``x.shape[:-1]``; ``inf`` where ``||x|| <= r``.

    Raises
    ------
    ValueError
        Unless ``0 < r < R``.

    Examples
    --------
    >>> import numpy as np
    >>> potential(np.array([[0.5, 0.0], [3.0, 0.0], [10.0, 0.0]]), R=3.0, r=1.0).tolist()
    [inf, 0.0, 0.0]
    """
    _check_radii(R, r)
    s = np.sum(np.square(x), axis=-1)
    ratio = np.minimum(0.0, (s - R * R) / np.where(s > r * r, s - r * r, 1.0))
    return np.where(s > r * r, ratio * ratio, np.inf)


def gradient_factor(s: np.ndarray, R2: float, r2: float) -> np.ndarray:
    """The scalar ``g(s)`` with ``dV/dx = g(s) x``; the hot kernel (no checks).

    Valid for ``s > r2``; ``min(s - R2, 0)`` makes it exactly 0 for ``s >= R2``
    without a mask. ``g <= 0``: the force ``-g x`` pushes the two apart.

    Parameters
    ----------
    s : numpy.ndarray
        Squared separations ``||x||^2`` (m^2), any shape.
    R2 : float
        ``R^2``, the squared detection radius (m^2).
    r2 : float
        ``r^2``, the squared safe distance (m^2), ``< R2``.

    Returns
    -------
    numpy.ndarray
        ``g(s) = 4 (R2 - r2) min(s - R2, 0) / (s - r2)^3``, same shape as ``s``
        (meaningless for ``s <= r2``).

    Examples
    --------
    >>> import numpy as np
    >>> gradient_factor(np.array([4.0, 9.0, 16.0]), 9.0, 1.0).tolist()  # 4 * 8 * (-5) / 27
    [-5.925925925925926, 0.0, 0.0]
    """
    den = s - r2
    return (4.0 * (R2 - r2)) * np.minimum(s - R2, 0.0) / (den * den * den)


def potential_gradient(x: np.ndarray, *, R: float, r: float) -> np.ndarray:
    """``dV_kl / d eta_hat_k`` of eq. (18) for separation vectors ``x``.

    Parameters
    ----------
    x : numpy.ndarray
        Separation vectors (m), shape ``(..., d)``.
    R : float
        Detection radius (m).
    r : float
        Safe distance (m), ``0 < r < R``.

    Returns
    -------
    numpy.ndarray
        ``g(||x||^2) x``, same shape as ``x``; 0 where ``||x|| >= R``, ``nan``
        where ``||x|| <= r`` (inside the barrier).

    Raises
    ------
    ValueError
        Unless ``0 < r < R``.

    Examples
    --------
    >>> import numpy as np
    >>> potential_gradient(np.array([2.0, 1e-9]), R=3.0, r=1.0).round(6).tolist()
    [-11.851852, -0.0]
    """
    _check_radii(R, r)
    x = np.asarray(x, dtype=float)
    s = np.sum(np.square(x), axis=-1)
    g = np.where(s > r * r, gradient_factor(np.where(s > r * r, s, R * R), R * R, r * r), np.nan)
    return g[..., None] * x


@dataclass(frozen=True)
class Obstacles:
    """Static obstacles: round ones (discs, balls, vertical cylinders) and boxes.

    Parameters
    ----------
    centres : (Mb, d) array
        Centres of the round obstacles.
    radii : (Mb,) array
        Their radii (> 0).
    axes : (Mb, d) array of 0/1
        Which coordinates count in the distance: all ones for a disc (2-D) or
        a ball (3-D); ``[1, 1, 0]`` for a vertical cylinder in 3-D.
    box_lo, box_hi : (Mx, d) arrays
        Opposite corners of axis-aligned boxes (``-inf``/``inf`` allowed: a
        map cell in 3-D is a vertical column).

    Examples
    --------
    >>> import numpy as np
    >>> o = Obstacles.build(2, circles=[((0.0, 0.0), 1.0)], boxes=[((3.0, -1.0), (4.0, 1.0))])
    >>> o.clearance(np.array([[2.0, 0.0], [3.5, 0.0]])).round(3).tolist()
    [[1.0, 1.0], [2.5, -0.5]]
    """

    centres: np.ndarray
    radii: np.ndarray
    axes: np.ndarray
    box_lo: np.ndarray
    box_hi: np.ndarray

    def __post_init__(self) -> None:
        c = np.array(self.centres, dtype=float)
        d = c.shape[1] if c.ndim == 2 else None
        lo = np.array(self.box_lo, dtype=float)
        hi = np.array(self.box_hi, dtype=float)
        radii = np.array(self.radii, dtype=float)
        axes = np.array(self.axes, dtype=float)
        if c.ndim != 2 or lo.ndim != 2 or lo.shape[1] != d or hi.shape != lo.shape:
            raise ValueError(
                f"expected (M, d) centres and boxes of one dimension, got {c.shape}, {lo.shape},"
                f" {hi.shape}"
            )
        if radii.shape != (len(c),) or axes.shape != c.shape:
            raise ValueError(f"expected {len(c)} radii and axes of shape {c.shape}")
        if np.any(radii <= 0) or not np.all(np.isfinite(c)) or not np.all(np.isfinite(radii)):
            raise ValueError("expected finite centres and radii > 0")
        if np.any(hi < lo):
            raise ValueError("expected box_lo <= box_hi")
        for name, a in (("centres", c), ("radii", radii), ("axes", axes), ("box_lo", lo)):
            a.setflags(write=False)
            object.__setattr__(self, name, a)
        hi.setflags(write=False)
        object.__setattr__(self, "box_hi", hi)

    @classmethod
    def build(
        cls,
        dimension: int,
        *,
        circles: list[tuple[tuple[float, ...], float]] = (),  # type: ignore[assignment]
        boxes: list[tuple[tuple[float, ...], tuple[float, ...]]] = (),  # type: ignore[assignment]
    ) -> Obstacles:
        """From ``(centre, radius)`` and ``(lo, hi)`` with 2 or ``dimension`` coordinates.

        A 2-coordinate obstacle in 3-D extends through every depth.

        Parameters
        ----------
        dimension : int
            ``d``, 2 or 3.
        circles : sequence of (centre, radius), default ()
            Round obstacles: a centre of 2 or ``d`` coordinates (m) and a radius (m).
        boxes : sequence of (lo, hi), default ()
            Axis-aligned boxes: opposite corners of 2 or ``d`` coordinates (m).

        Returns
        -------
        Obstacles
            The obstacles, round ones first.

        Raises
        ------
        ValueError
            From construction: a non-positive radius, a box with ``hi < lo``,
            or coordinates that are not finite.

        Examples
        --------
        >>> o = Obstacles.build(3, circles=[((0.0, 0.0), 1.0)])
        >>> o.axes.tolist(), len(o), o.dimension
        ([[1.0, 1.0, 0.0]], 1, 3)
        """
        d = int(dimension)
        centres, radii, axes, lo, hi = [], [], [], [], []
        for centre, radius in circles:
            n = len(centre)
            centres.append(list(centre) + [0.0] * (d - n))
            axes.append([1.0] * n + [0.0] * (d - n))
            radii.append(float(radius))
        for a, b in boxes:
            n = len(a)
            lo.append(list(a) + [-np.inf] * (d - n))
            hi.append(list(b) + [np.inf] * (d - n))
        return cls(
            np.reshape(np.array(centres, dtype=float), (-1, d)),
            np.array(radii, dtype=float),
            np.reshape(np.array(axes, dtype=float), (-1, d)),
            np.reshape(np.array(lo, dtype=float), (-1, d)),
            np.reshape(np.array(hi, dtype=float), (-1, d)),
        )

    @property
    def dimension(self) -> int:
        return int(self.centres.shape[1])

    @property
    def num_round(self) -> int:
        return int(self.centres.shape[0])

    @property
    def num_boxes(self) -> int:
        return int(self.box_lo.shape[0])

    def __len__(self) -> int:
        return self.num_round + self.num_boxes

    def vectors(self, points: np.ndarray) -> np.ndarray:
        """``(K, M, d)``: from each obstacle's nearest point to each point (0 inside a box).

        Parameters
        ----------
        points : numpy.ndarray
            Positions (m), shape ``(K, d)``.

        Returns
        -------
        numpy.ndarray
            Shape ``(K, M, d)`` with ``M = len(self)``, round obstacles first:
            ``p - proj(p)``, the ``x`` of the obstacle potential (only the
            ``axes`` coordinates of a round obstacle count).

        Examples
        --------
        >>> import numpy as np
        >>> o = Obstacles.build(2, circles=[((0.0, 0.0), 1.0)], boxes=[((3.0, -1.0), (4.0, 1.0))])
        >>> o.vectors(np.array([[2.0, 0.0]])).tolist()
        [[[1.0, 0.0], [-1.0, 0.0]]]
        """
        p = np.asarray(points, dtype=float)[:, None, :]
        dv = (p - self.centres[None]) * self.axes[None]
        dist = np.sqrt(np.sum(dv * dv, axis=-1, keepdims=True))
        round_x = dv * (1.0 - self.radii[None, :, None] / np.maximum(dist, 1e-300))
        box_x = p - np.clip(p, self.box_lo[None], self.box_hi[None])
        return np.concatenate([round_x, box_x], axis=1)

    def clearance(self, points: np.ndarray) -> np.ndarray:
        """``(K, M)`` signed distance from each point to each obstacle (< 0 inside).

        Parameters
        ----------
        points : numpy.ndarray
            Positions (m), shape ``(K, d)``.

        Returns
        -------
        numpy.ndarray
            Shape ``(K, M)`` (m), round obstacles first: the distance to the
            surface outside, minus the depth inside.

        Examples
        --------
        >>> import numpy as np
        >>> Obstacles.build(2, circles=[((0.0, 0.0), 2.0)]).clearance(np.array([[0.5, 0.0]])).tolist()
        [[-1.5]]
        """
        p = np.asarray(points, dtype=float)[:, None, :]
        dv = (p - self.centres[None]) * self.axes[None]
        round_c = np.sqrt(np.sum(dv * dv, axis=-1)) - self.radii[None]
        outside = p - np.clip(p, self.box_lo[None], self.box_hi[None])
        depth = np.min(np.minimum(p - self.box_lo[None], self.box_hi[None] - p), axis=-1)
        box_c = np.where(
            np.any(outside != 0, axis=-1), np.sqrt(np.sum(outside * outside, axis=-1)), -depth
        )
        return np.concatenate([round_c, box_c], axis=1)
