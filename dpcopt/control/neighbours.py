"""Verlet neighbour lists: which agent pairs and agent-obstacle pairs can interact.

The potential is zero beyond ``R``, so only pairs closer than ``R`` matter.
A list built with radius ``R + skin`` stays complete until some agent has
moved ``skin / 2`` from where it was at the build (two agents closing in
cover at most ``skin`` together); the simulator then rebuilds it. This is
the molecular-dynamics trick that makes the potential ``O(pairs)`` per
evaluation instead of ``O(K^2)``. For the agent pairs only motion relative
to the team counts (a common translation changes no distance), so a
formation cruising along its path keeps its list; the obstacle list uses
absolute motion. Pairs are kept when they are close in either the estimated
or the true positions: the potential acts on the estimates, the separation
monitor on the truth.

Each list is held as an incidence matrix ``D`` (``+1``/``-1`` per pair, or a
selection of agents for obstacles): ``D @ eta_hat`` gives every separation
and ``D.T @ f`` adds every pair's force to both members, one product each
(``pairs_t`` is ``pair_scale * D.T``, so the potential's constant factor costs
nothing).

Examples
--------
>>> import numpy as np
>>> from dpcopt.control.potential import Obstacles
>>> p = np.array([[0.0, 0.0], [1.0, 0.0], [9.0, 0.0]])
>>> nb = NeighbourLists(3, pair_radius=2.0, obstacle_radius=1.0, skin=0.5,
...                     obstacles=Obstacles.build(2))
>>> nb.rebuild(p, p); nb.i.tolist(), nb.j.tolist(), (nb.pairs @ p).tolist()
([0], [1], [[-1.0, 0.0]])
"""

from __future__ import annotations

import numpy as np
import scipy.sparse
from scipy.spatial.distance import pdist

from dpcopt.control.potential import Obstacles

__all__ = ["NeighbourLists", "obstacle_clearance_pairs"]

_DENSE_LIMIT = 400_000  # entries of an incidence matrix kept dense (else CSR)


def _incidence(rows: int, k: int, cols: list[np.ndarray], signs: list[float]):
    """``(rows, k)`` matrix with ``signs[c]`` at ``(p, cols[c][p])``, and its transpose."""
    if rows * k <= _DENSE_LIMIT:
        m = np.zeros((rows, k))
        for c, s in zip(cols, signs):
            m[np.arange(rows), c] = s
        return m, np.ascontiguousarray(m.T)
    data = np.concatenate([np.full(rows, s) for s in signs])
    r = np.concatenate([np.arange(rows)] * len(cols))
    m = scipy.sparse.csr_matrix((data, (r, np.concatenate(cols))), shape=(rows, k))
    return m, m.T.tocsr()


class NeighbourLists:
    """Candidate pairs within ``radius + skin``; internal to the simulator (mutable).

    Built empty-handed at construction (every agent at the origin; that build
    is not counted in ``rebuilds``): call :meth:`rebuild` with the real
    positions before use.

    Parameters
    ----------
    num_agents : int
        ``K``.
    pair_radius : float
        ``R`` (m): agent pairs farther apart never interact.
    obstacle_radius : float
        ``obstacle_R`` (m), the same for agent-obstacle pairs.
    skin : float
        The margin (m) added to both radii; larger means fewer rebuilds and
        longer lists.
    obstacles : Obstacles
        The static obstacles (its dimension is the lists' ``d``).
    pair_scale : float, default 1.0
        A factor carried by ``pairs_t`` (the simulator passes the
        potential's ``4 (R^2 - r^2)``).

    Examples
    --------
    >>> import numpy as np
    >>> from dpcopt.control.potential import Obstacles
    >>> nb = NeighbourLists(3, pair_radius=2.0, obstacle_radius=1.0, skin=0.5,
    ...                     obstacles=Obstacles.build(2, circles=[((5.0, 0.0), 1.0)]))
    >>> p = np.array([[0.0, 0.0], [1.0, 0.0], [6.0, 1.5]])
    >>> nb.rebuild(p, p)
    >>> nb.i.tolist(), nb.j.tolist(), nb.round_agent.tolist(), nb.has_boxes, nb.rebuilds
    ([0], [1], [2], False, 1)
    """

    def __init__(
        self,
        num_agents: int,
        *,
        pair_radius: float,
        obstacle_radius: float,
        skin: float,
        obstacles: Obstacles,
        pair_scale: float = 1.0,
    ) -> None:
        self.k = int(num_agents)
        self.pair_scale = float(pair_scale)
        self.pair_cut2 = (pair_radius + skin) ** 2
        self.obstacle_cut = obstacle_radius + skin
        self.half_skin = 0.5 * skin
        self.obstacles = obstacles
        self.d = obstacles.dimension
        self._iu = np.triu_indices(self.k, 1)
        self.rebuilds = 0
        start = np.zeros((self.k, self.d))
        self.rebuild(start, start)
        self.rebuilds = 0

    def rebuild(self, position: np.ndarray, estimate: np.ndarray) -> None:
        """Recompute both candidate lists around the given true and estimated positions.

        A pair (or agent-obstacle pair) is listed when it is within the cut-off
        in either the true or the estimated positions.

        Parameters
        ----------
        position : numpy.ndarray
            True positions (m), ``(K, d)``.
        estimate : numpy.ndarray
            Estimated positions (m), ``(K, d)``.

        Examples
        --------
        >>> import numpy as np
        >>> from dpcopt.control.potential import Obstacles
        >>> nb = NeighbourLists(3, pair_radius=2.0, obstacle_radius=1.0, skin=0.5,
        ...                     obstacles=Obstacles.build(2, circles=[((5.0, 0.0), 1.0)]))
        >>> p = np.array([[0.0, 0.0], [1.0, 0.0], [6.0, 1.5]])
        >>> far = p + [[0.0, 0.0], [9.0, 0.0], [0.0, 9.0]]
        >>> nb.rebuild(far, p)  # still close in the estimates
        >>> nb.i.tolist(), nb.round_agent.tolist()
        ([0], [2])
        """
        self.rebuild_pairs(position, estimate)
        self.rebuild_obstacles(position, estimate)

    def rebuild_pairs(self, position: np.ndarray, estimate: np.ndarray) -> None:
        """Recompute the agent-pair list (``i``, ``j``, ``pairs``, ``pairs_t``); counts a rebuild.

        Parameters
        ----------
        position : numpy.ndarray
            True positions (m), ``(K, d)``.
        estimate : numpy.ndarray
            Estimated positions (m), ``(K, d)``.

        Examples
        --------
        >>> import numpy as np
        >>> from dpcopt.control.potential import Obstacles
        >>> nb = NeighbourLists(3, pair_radius=2.0, obstacle_radius=1.0, skin=0.5,
        ...                     obstacles=Obstacles.build(2, circles=[((5.0, 0.0), 1.0)]))
        >>> p = np.array([[0.0, 0.0], [1.0, 0.0], [6.0, 1.5]])
        >>> nb.rebuild_pairs(p, p)
        >>> (nb.pairs @ p).tolist(), nb.rebuilds
        ([[-1.0, 0.0]], 1)
        """
        k = self.k
        self.reference = np.stack([position, estimate]).astype(float)
        self.rebuilds += 1
        if k > 1:
            near = (pdist(estimate, "sqeuclidean") < self.pair_cut2) | (
                pdist(position, "sqeuclidean") < self.pair_cut2
            )
            i, j = self._iu[0][near], self._iu[1][near]
        else:
            i = j = np.zeros(0, dtype=np.intp)
        self.i, self.j = i, j
        self.pairs, _ = _incidence(len(i), k, [i, j], [1.0, -1.0])
        # the transpose accumulates forces; it carries the potential's constant factor
        _, self.pairs_t = _incidence(len(i), k, [i, j], [self.pair_scale, -self.pair_scale])

    def rebuild_obstacles(self, position: np.ndarray, estimate: np.ndarray) -> None:
        """Recompute the agent-obstacle lists (round and box); not counted in ``rebuilds``.

        Parameters
        ----------
        position : numpy.ndarray
            True positions (m), ``(K, d)``.
        estimate : numpy.ndarray
            Estimated positions (m), ``(K, d)``.

        Examples
        --------
        >>> import numpy as np
        >>> from dpcopt.control.potential import Obstacles
        >>> nb = NeighbourLists(3, pair_radius=2.0, obstacle_radius=1.0, skin=0.5,
        ...                     obstacles=Obstacles.build(2, circles=[((5.0, 0.0), 1.0)]))
        >>> p = np.array([[0.0, 0.0], [1.0, 0.0], [6.0, 1.5]])
        >>> nb.rebuild_obstacles(p, p)
        >>> nb.round_agent.tolist(), nb.round_index.tolist(), nb.rebuilds
        ([2], [0], 0)
        """
        k = self.k
        self.obstacle_reference = np.stack([position, estimate]).astype(float)
        obs = self.obstacles
        if len(obs):
            close = np.minimum(obs.clearance(estimate), obs.clearance(position)) < self.obstacle_cut
        else:
            close = np.zeros((k, 0), dtype=bool)
        nr = obs.num_round
        ra, rm = np.nonzero(close[:, :nr])
        ba, bm = np.nonzero(close[:, nr:])
        self.round_agent, self.box_agent = ra, ba
        self.round_centre = obs.centres[rm]
        self.round_axes = obs.axes[rm]
        self.round_radius = obs.radii[rm]
        self.box_lo, self.box_hi = obs.box_lo[bm], obs.box_hi[bm]
        self.round_index = rm
        self.box_index = bm + nr
        self.round_select, self.round_select_t = _incidence(len(ra), k, [ra], [1.0])
        self.box_select, self.box_select_t = _incidence(len(ba), k, [ba], [1.0])
        self.has_round, self.has_boxes = len(ra) > 0, len(ba) > 0

    def ensure(self, state: np.ndarray, speed: float, accel: float, h: float) -> None:
        """Rebuild a list when the next step of length ``h`` could leave it incomplete.

        ``2 (h |v| + h^2 |a|)``, doubled for the pairs, bounds how far an RK4
        stage of the step can move.

        Parameters
        ----------
        state : numpy.ndarray
            ``(2, K, d)``: true and estimated positions (m) at the start of the step.
        speed : float
            A bound on the largest component of their rates (m/s).
        accel : float
            A bound on the largest component of the thrust (m/s^2).
        h : float
            The step length (s).

        Examples
        --------
        >>> import numpy as np
        >>> from dpcopt.control.potential import Obstacles
        >>> nb = NeighbourLists(3, pair_radius=2.0, obstacle_radius=1.0, skin=0.5,
        ...                     obstacles=Obstacles.build(2, circles=[((5.0, 0.0), 1.0)]))
        >>> p = np.array([[0.0, 0.0], [1.0, 0.0], [6.0, 1.5]])
        >>> nb.rebuild(p, p)
        >>> nb.ensure(np.stack([p, p]), 0.0, 0.0, 0.01)  # nothing moved: no rebuild
        >>> nb.ensure(np.stack([p, p]) + [[[0, 0], [0, 0], [0, 0.6]]], 0.0, 0.0, 0.01)
        >>> nb.rebuilds
        2
        """
        d = self.d
        n = 2 * self.k
        grow = 2.0 * np.sqrt(d) * (h * speed + h * h * accel)
        if self.k > 1:
            # |d(x_i - x_j)| <= |dx_i - c| + |dx_j - c| for any common c: subtract the mean
            moved = (state - self.reference).reshape(n, d)
            moved -= np.add.reduce(moved, 0) / n
            limit = max(0.0, self.half_skin - 2.0 * grow)
            if np.einsum("kd,kd->k", moved, moved).max() >= limit * limit:
                self.rebuild_pairs(state[0], state[1])
        if len(self.obstacles):
            # a clearance changes by at most the agent's own displacement: the whole skin
            moved = (state - self.obstacle_reference).reshape(n, d)
            limit = max(0.0, 2.0 * self.half_skin - grow)
            if np.einsum("kd,kd->k", moved, moved).max() >= limit * limit:
                self.rebuild_obstacles(state[0], state[1])


def obstacle_clearance_pairs(lists: NeighbourLists, position: np.ndarray) -> np.ndarray:
    """True clearance of the candidate agent-obstacle pairs (for the monitors).

    Parameters
    ----------
    lists : NeighbourLists
        The current lists.
    position : numpy.ndarray
        True positions (m), ``(K, d)``.

    Returns
    -------
    numpy.ndarray
        Signed clearance (m, < 0 inside) of each listed pair, round ones
        first (``lists.round_agent``, then ``lists.box_agent``), ``(P,)``.

    Examples
    --------
    >>> import numpy as np
    >>> from dpcopt.control.potential import Obstacles
    >>> nb = NeighbourLists(3, pair_radius=2.0, obstacle_radius=1.0, skin=0.5,
    ...                     obstacles=Obstacles.build(2, circles=[((5.0, 0.0), 1.0)]))
    >>> p = np.array([[0.0, 0.0], [1.0, 0.0], [6.0, 1.5]])
    >>> nb.rebuild(p, p)
    >>> obstacle_clearance_pairs(nb, p).round(3).tolist()
    [0.803]
    """
    out = []
    if lists.has_round:
        dv = (position[lists.round_agent] - lists.round_centre) * lists.round_axes
        out.append(np.sqrt(np.einsum("pd,pd->p", dv, dv)) - lists.round_radius)
    if lists.has_boxes:
        p = position[lists.box_agent]
        x = p - np.clip(p, lists.box_lo, lists.box_hi)
        s = np.einsum("pd,pd->p", x, x)
        depth = np.min(np.minimum(p - lists.box_lo, lists.box_hi - p), axis=1)
        out.append(np.where(s > 0, np.sqrt(s), -depth))
    return np.concatenate(out) if out else np.zeros(0)
