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

__all__ = ["builtin_cliques", "clique_matrix", "arrival_nodes", "path_moves", "CouplingRows"]

TOLERANCE = 1e-9  # the contract's distance tolerance
EPS = 1e-7  # loads above 1 + EPS violate a row
MAX_NEW_ROWS = 4000  # rows added per separation round and kind (the most violated first)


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


class CouplingRows:
    """The coupling rows of one master: cliques per step and communication rows, added lazily.

    Holds, for the rows added so far, ``(coordinates x rows)`` incidence maps, so that a
    new path's coefficients, and the penalties of given duals, are sparse products.
    Row ids are the master's (handed back by its ``add_rows``).

    Parameters
    ----------
    scenario : Scenario
        The scenario (separation, communication windows).
    graphs : tuple of TimeExpandedGraph
        Every agent's graph at one horizon.
    cliques : tuple or None
        ``(cells, moves)`` clique lists; ``None``: :func:`builtin_cliques`.
    communication : bool
        Whether to separate communication rows.

    Examples
    --------
    >>> from dpcopt.scenario import Agent, GridMap
    >>> from dpcopt.graph import time_expanded_graphs
    >>> s = Scenario(grid=GridMap.empty(2, 1), moves=4, separation=1.0, horizon=2,
    ...     agents=(Agent("a", (0, 0), (1, 0)), Agent("b", (1, 0), (0, 0))))
    >>> rows = CouplingRows(s, time_expanded_graphs(s), None, True)
    >>> rows.q["cell"].shape, rows.skipped
    ((2, 2), ())
    """

    def __init__(self, scenario: Scenario, graphs, cliques, communication: bool):
        g = graphs[0].graph
        self.graphs, self.tau = graphs, graphs[0].horizon
        self.n, self.m, self.k_count = g.num_nodes, g.num_moves, len(graphs)
        self.arrive = arrival_nodes(g)
        sep = self.k_count > 1 and scenario.separation > 0
        cells, moves = builtin_cliques(scenario, g) if cliques is None else cliques
        self.width = {"cell": (self.tau + 1) * self.n, "move": self.tau * self.n * self.m}
        self.q = {
            "cell": clique_matrix(list(cells) if sep else [], self.n),
            "move": clique_matrix(list(moves) if sep and self.tau else [], self.n * self.m),
        }
        self.added = {k: np.zeros((self.tau + 1, q.shape[0]), bool) for k, q in self.q.items()}
        self.maps = {k: sp.csr_matrix((w, 0)) for k, w in self.width.items()}
        self.row_ids = {k: np.zeros(0, np.int64) for k in self.width}
        pairs = scenario.communication_pairs(self.tau) if self.k_count > 1 else []
        self.skipped = ("communication",) if pairs and not communication else ()
        self.comm_pairs = pairs if communication else []
        self.xy = np.asarray(g.cells, dtype=float)
        self.comm = np.zeros((0, 6))  # rows (master row, a, b, t, u, pi)
        self.comm_seen: set[tuple[int, int, int, int]] = set()
        self.last_comm = np.zeros(0)

    def path_rows(self, k: int, nodes: np.ndarray, moves: np.ndarray):
        """Agent ``k``'s path: the rows it enters so far and its coefficients there.

        Parameters
        ----------
        k : int
            The agent.
        nodes : numpy.ndarray
            ``(tau + 1,)`` node per step.
        moves : numpy.ndarray
            ``(tau,)`` move coordinates (:func:`path_moves`).

        Returns
        -------
        tuple of numpy.ndarray
            ``(rows, values)``: master row ids and coefficients.
        """
        rows, vals = [np.zeros(0, np.int64)], [np.zeros(0)]
        for kind, coords in (("cell", np.arange(self.tau + 1) * self.n + nodes), ("move", moves)):
            if self.maps[kind].shape[1] and len(coords):
                hit = np.asarray(self.maps[kind][coords].sum(axis=0)).ravel()
                rows.append(self.row_ids[kind][hit > 0])
                vals.append(hit[hit > 0])
        if len(self.comm):
            c = self.comm
            t, u = c[:, 3].astype(np.int64), c[:, 4].astype(np.int64)
            at = nodes[t]
            far = np.linalg.norm(self.xy[u] - self.xy[at], axis=1) > c[:, 5] + TOLERANCE
            hit = ((c[:, 1] == k) & (at == u)) | ((c[:, 2] == k) & far)
            rows.append(c[hit, 0].astype(np.int64))
            vals.append(np.ones(int(hit.sum())))
        return np.concatenate(rows), np.concatenate(vals)

    def separate(self, w, agents, nodes, moves, add_rows) -> int:
        """Add the rows that the paths' weights ``w`` overload; how many.

        Parameters
        ----------
        w : numpy.ndarray
            ``(P,)`` the master's value of each path.
        agents : numpy.ndarray
            ``(P,)`` each path's agent.
        nodes, moves : numpy.ndarray
            ``(P, tau + 1)`` nodes and ``(P, tau)`` move coordinates of the paths.
        add_rows : callable
            Takes the new rows' coefficients ``(rows, P)`` (CSR) and returns their
            master row ids.

        Returns
        -------
        int
            The number of rows added.
        """
        coords = {"cell": np.arange(self.tau + 1) * self.n + nodes, "move": moves}
        added = 0
        for kind, cc in coords.items():
            q = self.q[kind]
            if not q.shape[0] or not cc.shape[1]:
                continue
            use = np.bincount(cc.ravel(), np.repeat(w, cc.shape[1]), self.width[kind])
            load = (q @ use.reshape(-1, q.shape[1]).T).T  # (steps, cliques)
            t, c = np.nonzero((load > 1.0 + EPS) & ~self.added[kind][: len(load)])
            if len(t) == 0:
                continue
            order = np.argsort(-load[t, c], kind="stable")[:MAX_NEW_ROWS]
            t, c = t[order], c[order]
            self.added[kind][t, c] = True
            sub = q[c]
            members = sub.indices + np.repeat(t * q.shape[1], np.diff(sub.indptr))
            new = sp.csr_matrix((sub.data, members, sub.indptr), shape=(len(t), self.width[kind]))
            p_count, per = cc.shape
            paths = sp.csr_matrix(
                (np.ones(cc.size), cc.ravel(), np.arange(0, p_count * per + 1, per)),
                shape=(p_count, self.width[kind]),
            )
            rows = add_rows((new @ paths.T).tocsr())
            self.maps[kind] = sp.hstack([self.maps[kind], new.T.tocsr()]).tocsr()
            self.row_ids[kind] = np.concatenate([self.row_ids[kind], rows])
            added += len(rows)
        if self.comm_pairs:
            added += self._separate_comm(w, agents, nodes, add_rows)
        return added

    def _separate_comm(self, w, agents, nodes, add_rows) -> int:
        """Rows ``occ_a(u, t) + occ_b(far from u, t) <= 1`` that ``w`` violates."""
        new = []
        for t, k, l, pi in self.comm_pairs:
            for a, b in ((k, l), (l, k)):
                ia = np.flatnonzero((agents == a) & (w > EPS))
                ib = np.flatnonzero((agents == b) & (w > EPS))
                ua, vb = nodes[ia, t], nodes[ib, t]
                d = np.linalg.norm(self.xy[ua][:, None] - self.xy[vb][None], axis=-1)
                load = w[ia] + (d > pi + TOLERANCE) @ w[ib]
                for i in np.flatnonzero(load > 1.0 + EPS):
                    key = (a, b, t, int(ua[i]))
                    if key not in self.comm_seen:
                        self.comm_seen.add(key)
                        new.append((a, b, t, int(ua[i]), pi))
        if not new:
            return 0
        cols, indptr = [], [0]
        for a, b, t, u, pi in new:
            ia = np.flatnonzero((agents == a) & (nodes[:, t] == u))
            far = np.linalg.norm(self.xy[nodes[:, t]] - self.xy[u], axis=1) > pi + TOLERANCE
            cols.append(np.concatenate([ia, np.flatnonzero((agents == b) & far)]))
            indptr.append(indptr[-1] + len(cols[-1]))
        idx = np.concatenate(cols)
        coef = sp.csr_matrix(
            (np.ones(len(idx)), idx, np.array(indptr)), shape=(len(new), len(agents))
        )
        rows = add_rows(coef)
        self.comm = np.vstack([self.comm, np.column_stack([rows, np.array(new, dtype=float)])])
        return len(rows)

    def penalties(self, duals: np.ndarray):
        """Shared node ``(tau + 1, N)`` and edge ``(tau, M, N)`` penalties ``-min(duals, 0)``.

        Parameters
        ----------
        duals : numpy.ndarray
            One per master row.

        Returns
        -------
        tuple
            ``(node, edge)``; ``edge`` is ``None`` without move rows (the layout
            ``moves_first`` of :func:`dpcopt.paths.cheapest_path`).
        """
        node = np.zeros(self.width["cell"])
        if len(self.row_ids["cell"]):
            node = self.maps["cell"] @ (-np.minimum(duals[self.row_ids["cell"]], 0.0))
        edge = None
        if len(self.row_ids["move"]):
            per = self.maps["move"] @ (-np.minimum(duals[self.row_ids["move"]], 0.0))
            per = per.reshape(self.tau, self.n, self.m)
            t, u, mv = np.nonzero(per)
            edge = np.zeros((self.tau, self.m, self.n))
            np.add.at(edge, (t, mv, self.arrive[u, mv]), per[t, u, mv])
        return node.reshape(self.tau + 1, self.n), edge

    def agent_node_penalty(self, k: int, node: np.ndarray, duals: np.ndarray) -> np.ndarray:
        """``node`` plus agent ``k``'s share of the communication rows' penalties.

        Parameters
        ----------
        k : int
            The agent.
        node : numpy.ndarray
            The shared node penalties ``(tau + 1, N)`` (not modified).
        duals : numpy.ndarray
            One per master row.

        Returns
        -------
        numpy.ndarray
            ``(tau + 1, N)``: ``node`` itself when no communication row charges ``k``.
        """
        c = self.comm
        if not len(c):
            return node
        p = -np.minimum(duals[c[:, 0].astype(np.int64)], 0.0)
        mine = np.flatnonzero((c[:, 1] == k) & (p > 0))
        theirs = np.flatnonzero((c[:, 2] == k) & (p > 0))
        if not len(mine) and not len(theirs):
            return node
        out = node.copy()
        t, u = c[:, 3].astype(np.int64), c[:, 4].astype(np.int64)
        np.add.at(out, (t[mine], u[mine]), p[mine])
        for i in theirs:
            out[t[i]] += p[i] * (
                np.linalg.norm(self.xy - self.xy[u[i]], axis=1) > c[i, 5] + TOLERANCE
            )
        return out

    def comm_changed(self, duals: np.ndarray) -> np.ndarray:
        """``(K,)`` bool: agents whose communication penalties changed since the last call.

        Parameters
        ----------
        duals : numpy.ndarray
            One per master row.

        Returns
        -------
        numpy.ndarray
            True for both agents of every row whose penalty moved.
        """
        out = np.zeros(self.k_count, dtype=bool)
        if len(self.comm):
            p = -np.minimum(duals[self.comm[:, 0].astype(np.int64)], 0.0)
            old = np.zeros(len(p))
            old[: len(self.last_comm)] = self.last_comm
            moved = p != old
            for col in (1, 2):
                out[self.comm[moved, col].astype(np.int64)] = True
            self.last_comm = p
        return out
