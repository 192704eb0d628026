"""The coupling rows of the path master LP (:mod:`dpcopt.bounds.colgen`), and their separation.

Coordinates are those of one agent's path at horizon ``tau`` on a graph of
``N`` nodes and ``M`` move slots (the wait is move 0):

- a *cell* coordinate ``t N + v``: the path is at node ``v`` at step ``t``;
- a *move* coordinate ``(t N + u) M + m``: it makes move ``m`` from ``u`` at step ``t``
  (under the ``time`` rule the free waits of the "done" state are waits at the goal,
  move 0, exactly as :func:`dpcopt.paths.cheapest_path` prices them).

A *clique* is a set of nodes (or of ``node * M + move``) that pairwise
conflict under the separation rule; at each step at most one agent may use
one of its members, so ``sum over agents and members <= 1`` holds for every
plan. These are the rows of :mod:`formulations.rows` (same coordinates, same
right-hand side), so with the same cliques the path master's LP is the arc
LP's relaxation restricted to its rows. :func:`builtin_cliques` gives cliques
for callers that cannot reach :mod:`formulations.conflicts` (the model layer):
exact for ``r <= 1`` cells, both swap cliques of each edge under ``steps``
and ``motion`` (a swap is a conflict under both), and pairs for ``r > 1``; a
valid subset, or superset, of the LP's rows.

A *communication* row, for an active pair ``(a, b)`` with range ``pi`` at
step ``t`` and a node ``u``, is ``occ_a(u, t) + sum_{v: d(u, v) > pi} occ_b(v, t) <= 1``
(the far form of :mod:`formulations.rows`; with ``sum_v occ_b(v, t) = 1`` it is
``occ_a(u, t) <= occ_b(near u, t)``).
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from dpcopt.graph import GridGraph
from dpcopt.scenario import Scenario

__all__ = ["builtin_cliques", "clique_matrix", "arrival_nodes", "path_moves"]

TOLERANCE = 1e-9  # the contract's distance tolerance


def clique_matrix(cliques: list[np.ndarray], width: int) -> sp.csr_matrix:
    """``(len(cliques), width)`` 0/1 incidence of the cliques' members.

    Parameters
    ----------
    cliques : list of numpy.ndarray
        Int arrays of member indices in ``0..width - 1``.
    width : int
        The number of items (``N`` for cells, ``N M`` for moves).

    Returns
    -------
    scipy.sparse.csr_matrix
        Row ``i`` has ones at the members of ``cliques[i]``.

    Examples
    --------
    >>> clique_matrix([np.array([0, 2]), np.array([1])], 3).toarray().tolist()
    [[1.0, 0.0, 1.0], [0.0, 1.0, 0.0]]
    """
    lengths = np.array([len(c) for c in cliques], dtype=np.int64)
    indptr = np.concatenate([[0], np.cumsum(lengths)])
    indices = np.concatenate(cliques).astype(np.int64) if cliques else np.zeros(0, np.int64)
    return sp.csr_matrix((np.ones(len(indices)), indices, indptr), shape=(len(cliques), width))


def builtin_cliques(scenario: Scenario, graph: GridGraph) -> tuple[list, list]:
    """Cell and move cliques valid for ``scenario``'s separation, from the model layer alone.

    Parameters
    ----------
    scenario : Scenario
        Its ``separation`` ``r`` and ``separation_check`` are read.
    graph : GridGraph
        The map's graph (nodes, moves, neighbours).

    Returns
    -------
    tuple
        ``(cells, moves)``: lists of int arrays. ``cells``: every node alone for
        ``r <= 1``, every pair of nodes closer than ``r`` otherwise. ``moves``: for
        every edge ``u - v``, ``{u -> v, v -> u}`` with the wait at ``u`` and, as a
        second row, with the wait at ``v`` (as ``node * M + move``). Both empty when
        ``r = 0``.

    Examples
    --------
    >>> from dpcopt.graph import grid_graph
    >>> from dpcopt.scenario import Agent, GridMap
    >>> s = Scenario(grid=GridMap.empty(2, 1), agents=(Agent("a", (0, 0), (1, 0)),),
    ...     moves=4, separation=1.0, separation_check="steps")
    >>> cells, moves = builtin_cliques(s, grid_graph(s.grid, 4))
    >>> [c.tolist() for c in cells], sorted(m.tolist() for m in moves)
    ([[0], [1]], [[0, 1, 8], [1, 5, 8]])
    """
    r = scenario.separation
    if r <= 0:
        return [], []
    n, m_count = graph.num_nodes, graph.num_moves
    if r <= 1:
        cells = [np.array([v]) for v in range(n)]
    else:
        xy = np.asarray(graph.cells, dtype=float)
        d = np.linalg.norm(xy[:, None] - xy[None], axis=-1)
        i, j = np.nonzero(np.triu(d < r - TOLERANCE, 1))
        cells = [np.array([a, b]) for a, b in zip(i.tolist(), j.tolist())]
    offsets = np.asarray(graph.offsets)
    moves = []
    for m in range(1, m_count):
        back = int(np.flatnonzero((offsets == -offsets[m]).all(axis=1))[0])
        if back < m:
            continue  # each edge once
        for u in range(n):
            v = int(graph.neighbors[u, m])
            if v < 0:
                continue
            swap = [u * m_count + m, v * m_count + back]
            moves.append(np.array(sorted([*swap, u * m_count])))
            moves.append(np.array(sorted([*swap, v * m_count])))
    return cells, moves


def arrival_nodes(graph: GridGraph) -> np.ndarray:
    """``(N, M)`` node reached by move ``m`` from ``u`` (``-1``: illegal).

    Parameters
    ----------
    graph : GridGraph
        The map's graph.

    Returns
    -------
    numpy.ndarray
        ``graph.neighbors`` as an int64 array (the edge penalty of a move is
        indexed by its arrival node in :func:`dpcopt.paths.cheapest_path`).

    Examples
    --------
    >>> from dpcopt.graph import grid_graph
    >>> from dpcopt.scenario import GridMap
    >>> arrival_nodes(grid_graph(GridMap.empty(2, 1), 4)).tolist()
    [[0, 1, -1, -1, -1], [1, -1, -1, 0, -1]]
    """
    return np.asarray(graph.neighbors, dtype=np.int64)


def path_moves(graph: GridGraph, nodes: np.ndarray) -> np.ndarray:
    """The move coordinates ``(t N + u) M + m`` of a node path ``nodes[0..tau]``.

    Parameters
    ----------
    graph : GridGraph
        The map's graph.
    nodes : numpy.ndarray
        Shape ``(tau + 1,)``: the path's node per step.

    Returns
    -------
    numpy.ndarray
        Shape ``(tau,)``, int64.

    Examples
    --------
    >>> from dpcopt.graph import grid_graph
    >>> from dpcopt.scenario import GridMap
    >>> path_moves(grid_graph(GridMap.empty(2, 1), 4), np.array([0, 1, 1])).tolist()
    [1, 15]
    """
    n, m_count = graph.num_nodes, graph.num_moves
    nb = graph.neighbors[nodes[:-1]]  # (tau, M)
    mv = np.argmax(nb == nodes[1:, None], axis=1)
    t = np.arange(len(nodes) - 1)
    return ((t * n + nodes[:-1]) * m_count + mv).astype(np.int64)
