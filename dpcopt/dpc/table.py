"""A space-time table of the team's separation hinges: a reservation table with prices.

``node[t, v]`` sums, over the agents in the table, the separation hinge an agent
at node ``v`` at step ``t`` would have against each of them; ``edge[t, m, v]``
the same for the move ``m`` arriving at ``v`` at step ``t + 1`` (the
``moves_first`` layout of :func:`dpcopt.paths.cheapest_path`). Adding or removing one agent scatters only
its own path (``T`` steps times a small stencil), so a best response against
*every* other agent costs one table copy instead of a scatter over ``K x T``
positions, and the table is the reservation table of prioritized planning when
priced prohibitively (:data:`dpcopt.dpc.improve.HARD_WEIGHT`).

Communication hinges depend on the pair's own distance ``pi_kl(t)`` and are
not in the table: they are priced per partner (:func:`~dpcopt.dpc.penalties.penalty_arrays`).

Examples
--------
>>> from dpcopt.dpc.penalties import penalty_model
>>> from dpcopt.scenario import Agent, GridMap, Scenario
>>> s = Scenario(grid=GridMap.empty(3, 1), agents=(Agent("a", (0, 0), (2, 0)),
...     Agent("b", (2, 0), (0, 0))), separation=1.0, moves=4, separation_check="steps")
>>> m = penalty_model(s, 2)
>>> table = SeparationTable(m)
>>> table.add(np.array([[0, 0], [1, 0], [2, 0]]))
>>> table.node.reshape(3, 3)[:, :].tolist()  # a's cells at t = 0, 1, 2
[[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]
"""

from __future__ import annotations

import numpy as np

from dpcopt.dpc.penalties import PenaltyModel, _in_map, path_moves
from dpcopt.paths import ScaledEdges

__all__ = ["SeparationTable"]


class SeparationTable:
    """The summed unit separation hinges of the agents added (module docstring).

    Parameters
    ----------
    model : PenaltyModel
        The scenario's hinge tables at its horizon ``T``.

    Attributes
    ----------
    model : PenaltyModel
    node : ((T + 1) * N,) float array
        Flat ``(T + 1, N)`` (:attr:`shape_node`): the summed node hinges.
    edge : (T * M * N,) float array or None
        Flat ``(T, M, N)`` (:attr:`shape_edge`): the summed edge hinges;
        ``None`` when the scenario has no edge hinges (no separation).
    shape_node, shape_edge : tuple of int
        ``(T + 1, N)`` and ``(T, M, N)``.
    active : bool
        The scenario has a separation ``r > 0``; otherwise the table stays empty.
    exact : bool
        Every hinge is an integer, so adding and removing a path cancels exactly.

    Examples
    --------
    >>> from dpcopt.dpc.penalties import penalty_model
    >>> from dpcopt.scenario import Agent, GridMap, Scenario
    >>> s = Scenario(grid=GridMap.empty(3, 1), agents=(Agent("a", (0, 0), (2, 0)),
    ...     Agent("b", (2, 0), (0, 0))), separation=1.0, moves=4, separation_check="steps")
    >>> table = SeparationTable(penalty_model(s, 2))
    >>> table.shape_node, table.shape_edge, table.active, table.exact
    ((3, 3), (2, 5, 3), True, True)
    """

    def __init__(self, model: PenaltyModel) -> None:
        g = model.graph
        self.model = model
        self.shape_node = (model.horizon + 1, g.num_nodes)
        self.shape_edge = (model.horizon, g.num_moves, g.num_nodes)
        self.active = model.separation > 0
        self.node = np.zeros(int(np.prod(self.shape_node)))
        has_edges = self.active and bool((model.edge_hinge > 0).any())
        self.edge = np.zeros(int(np.prod(self.shape_edge))) if has_edges else None
        hinges = np.concatenate([model.node_hinge, model.edge_hinge.ravel()])
        # Integer hinges (r = 1 under MAPF rules) cancel exactly; others leave rounding residue.
        self.exact = bool(np.all(hinges == np.round(hinges)))

    def entries(self, cells: np.ndarray):
        """Flat indices and hinges of one path ``(T + 1, 2)``: ``(node_idx, node_val, edge_idx, edge_val)``.

        Parameters
        ----------
        cells : (T + 1, 2) int array
            One agent's path, cells ``(x, y)``.

        Returns
        -------
        node_idx, node_val : int array, float array
            Positions in the flat :attr:`node` and the unit hinges there
            (stencil cells off the map or on obstacles left out).
        edge_idx, edge_val : int array, float array, or None
            The same for :attr:`edge`; ``None`` when the table has no edges
            or ``T = 0``.

        Examples
        --------
        >>> from dpcopt.dpc.penalties import penalty_model
        >>> from dpcopt.scenario import Agent, GridMap, Scenario
        >>> s = Scenario(grid=GridMap.empty(3, 1), agents=(Agent("a", (0, 0), (2, 0)),
        ...     Agent("b", (2, 0), (0, 0))), separation=1.0, moves=4, separation_check="steps")
        >>> table = SeparationTable(penalty_model(s, 2))
        >>> ni, nv, ei, ev = table.entries(np.array([[0, 0], [1, 0], [2, 0]]))
        >>> ni.tolist(), nv.tolist(), ev.tolist()
        ([0, 4, 8], [1.0, 1.0, 1.0], [1.0, 1.0])
        """
        m, g = self.model, self.model.graph
        n, tau = g.num_nodes, m.horizon
        cells = np.asarray(cells, dtype=np.int64)
        at = cells[:, None, :] + m.node_offsets[None, :, :]
        nodes, ok = _in_map(g, at)
        t = np.arange(tau + 1)[:, None]
        node_idx = (t * n + nodes)[ok]
        node_val = np.broadcast_to(m.node_hinge[None, :], ok.shape)[ok]
        if self.edge is None or tau == 0:
            return node_idx, node_val, None, None
        ml = path_moves(m, cells[None])[0]
        hinge = m.edge_hinge[ml]  # (T, L)
        nodes, ok = _in_map(g, cells[1:, None, :] + m.edge_offsets[ml])
        ok &= hinge > 0
        t = np.arange(tau)[:, None]
        edge_idx = ((t * g.num_moves + m.edge_moves[ml]) * n + nodes)[ok]
        return node_idx, node_val, edge_idx, hinge[ok]

    def add_weighted(
        self,
        node: np.ndarray,
        extra: list,
        cells: np.ndarray,
        moves: np.ndarray,
        ls: np.ndarray,
        ts: np.ndarray,
        scale: np.ndarray,
    ) -> None:
        """Add ``scale[i]`` times the hinges against agent ``ls[i]`` at step ``ts[i]``.

        This is the per-pair, per-step part of a best response's prices
        (eq. 24). Nothing happens without separation or when ``ls`` is empty.

        Parameters
        ----------
        node : ((T + 1) * N,) float array
            Flat node prices (from :meth:`priced`), changed in place.
        extra : list of (index, value) arrays
            Sparse edge prices (from :meth:`priced`); one entry is appended
            when some step ``ts[i] < T`` prices an edge.
        cells : (K, T + 1, 2) int array
            The team's paths.
        moves : (K, T) int array
            Their moves (:func:`~dpcopt.dpc.penalties.path_moves`).
        ls, ts : (P,) int arrays
            The other agent and the step of each price.
        scale : (P,) float array
            The price per unit of hinge (a best response passes ``2 * W``).

        Examples
        --------
        >>> from dpcopt.dpc.penalties import penalty_model
        >>> from dpcopt.scenario import Agent, GridMap, Scenario
        >>> s = Scenario(grid=GridMap.empty(3, 1), agents=(Agent("a", (0, 0), (2, 0)),
        ...     Agent("b", (2, 0), (0, 0))), separation=1.0, moves=4, separation_check="steps")
        >>> table = SeparationTable(penalty_model(s, 2))
        >>> node, _, extra = table.priced(1.0)
        >>> cells = np.array([[[0, 0]] * 3, [[2, 0]] * 3])
        >>> table.add_weighted(node, extra, cells, np.zeros((2, 2), int),
        ...     np.array([1]), np.array([2]), np.array([3.0]))
        >>> node.reshape(3, 3)[2].tolist(), extra
        ([0.0, 0.0, 3.0], [])
        """
        if not self.active or len(ls) == 0:
            return
        m, g = self.model, self.model.graph
        n = g.num_nodes
        nodes, ok = _in_map(g, cells[ls, ts][:, None, :] + m.node_offsets[None, :, :])
        vals = scale[:, None] * m.node_hinge[None, :]
        np.add.at(node, (ts[:, None] * n + nodes)[ok], vals[ok])
        sel = ts < m.horizon
        if self.edge is None or not sel.any():
            return
        ls, ts, scale = ls[sel], ts[sel], scale[sel]
        ml = moves[ls, ts]
        hinge = m.edge_hinge[ml]
        nodes, ok = _in_map(g, cells[ls, ts + 1][:, None, :] + m.edge_offsets[ml])
        ok &= hinge > 0
        idx = (ts[:, None] * g.num_moves + m.edge_moves[ml]) * n + nodes
        extra.append((idx[ok], (scale[:, None] * hinge)[ok]))

    def add(self, cells: np.ndarray, sign: float = 1.0) -> None:
        """Add (``sign=1``) or remove (``sign=-1``) one agent's path ``(T + 1, 2)``.

        Parameters
        ----------
        cells : (T + 1, 2) int array
            The agent's path; a no-op without separation.
        sign : float
            Multiplies the path's hinges: 1 to add it, -1 to remove it.

        Examples
        --------
        >>> from dpcopt.dpc.penalties import penalty_model
        >>> from dpcopt.scenario import Agent, GridMap, Scenario
        >>> s = Scenario(grid=GridMap.empty(3, 1), agents=(Agent("a", (0, 0), (2, 0)),
        ...     Agent("b", (2, 0), (0, 0))), separation=1.0, moves=4, separation_check="steps")
        >>> table = SeparationTable(penalty_model(s, 2))
        >>> path = np.array([[0, 0], [1, 0], [2, 0]])
        >>> table.add(path); table.add(path, -1.0)
        >>> bool(table.node.any()), bool(table.edge.any())
        (False, False)
        """
        if not self.active:
            return
        ni, nv, ei, ev = self.entries(cells)
        np.add.at(self.node, ni, sign * nv)
        if ei is not None:
            np.add.at(self.edge, ei, sign * ev)

    def priced(
        self, scale: float, without: np.ndarray | None = None
    ) -> tuple[np.ndarray, ScaledEdges | None, list]:
        """``scale`` times the table, less the path ``without`` (an agent's own).

        Parameters
        ----------
        scale : float
            The price per unit of hinge.
        without : (T + 1, 2) int array, optional
            A path in the table whose hinges are left out (scaled, subtracted
            from ``node``, and as negative entries of ``extra``).

        Returns
        -------
        node : ((T + 1) * N,) array
            A new flat array (reshape to :attr:`shape_node`).
        edge : (T * M * N,) float array or None
            The table's own :attr:`edge`, unscaled and not copied (callers
            ignore it and build the kernel's prices with :meth:`edges`).
        extra : list of (index, value) arrays
            Sparse edge prices, already scaled: the removal of ``without``'s
            edges, if any. Append more before calling :meth:`edges`.

        Examples
        --------
        >>> from dpcopt.dpc.penalties import penalty_model
        >>> from dpcopt.scenario import Agent, GridMap, Scenario
        >>> s = Scenario(grid=GridMap.empty(3, 1), agents=(Agent("a", (0, 0), (2, 0)),
        ...     Agent("b", (2, 0), (0, 0))), separation=1.0, moves=4, separation_check="steps")
        >>> table = SeparationTable(penalty_model(s, 2))
        >>> a, b = np.array([[0, 0], [1, 0], [2, 0]]), np.array([[2, 0], [1, 0], [0, 0]])
        >>> table.add(a); table.add(b)
        >>> node, _, extra = table.priced(2.0, without=a)
        >>> node.reshape(3, 3).tolist(), len(extra)
        ([[0.0, 0.0, 2.0], [0.0, 2.0, 0.0], [2.0, 0.0, 0.0]], 1)
        """
        node = np.multiply(self.node, scale)
        extra: list = []
        if without is not None and self.active:
            ni, nv, ei, ev = self.entries(without)
            np.add.at(node, ni, -scale * nv)
            if not self.exact:
                # Removing a path leaves rounding residue where irrational hinges cancel.
                near = np.abs(node[ni]) < 1e-9 * max(1.0, abs(scale))
                node[ni[near]] = 0.0
            if ei is not None:
                extra.append((ei, -scale * ev))
        return node, self.edge, extra

    def edges(self, scale: float, extra: list) -> ScaledEdges | None:
        """The kernel's edge prices: ``scale`` times the table plus ``extra``.

        Parameters
        ----------
        scale : float
            The price per unit of the table's edge hinges.
        extra : list of (index, value) arrays
            Sparse prices added on top (flat positions into ``(T, M, N)``).

        Returns
        -------
        ScaledEdges or None
            The ``edge_penalty`` of :func:`dpcopt.paths.cheapest_path`, never
            materialised; ``None`` when the table has no edges.

        Examples
        --------
        >>> from dpcopt.dpc.penalties import penalty_model
        >>> from dpcopt.scenario import Agent, GridMap, Scenario
        >>> s = Scenario(grid=GridMap.empty(3, 1), agents=(Agent("a", (0, 0), (2, 0)),
        ...     Agent("b", (2, 0), (0, 0))), separation=1.0, moves=4, separation_check="steps")
        >>> table = SeparationTable(penalty_model(s, 2))
        >>> table.add(np.array([[0, 0], [1, 0], [2, 0]]))
        >>> edges = table.edges(2.0, [(np.array([0]), np.array([5.0]))])
        >>> edges.layer(0)[:, 0].tolist()  # step 0 -> 1, into node 0, by each move
        [5.0, 0.0, 0.0, 2.0, 0.0]
        >>> table.model.graph.offsets[3].tolist()  # the swap with a's first move, r = 1
        [-1, 0]
        """
        if self.edge is None:
            return None
        index = np.concatenate([e[0] for e in extra]) if extra else np.zeros(0, dtype=np.int64)
        value = np.concatenate([e[1] for e in extra]) if extra else np.zeros(0)
        return ScaledEdges(self.edge.reshape(self.shape_edge), scale, index, value)

    def copy(self) -> SeparationTable:
        """A copy with its own :attr:`node` and :attr:`edge` arrays (the model is shared).

        Returns
        -------
        SeparationTable

        Examples
        --------
        >>> from dpcopt.dpc.penalties import penalty_model
        >>> from dpcopt.scenario import Agent, GridMap, Scenario
        >>> s = Scenario(grid=GridMap.empty(3, 1), agents=(Agent("a", (0, 0), (2, 0)),
        ...     Agent("b", (2, 0), (0, 0))), separation=1.0, moves=4, separation_check="steps")
        >>> table = SeparationTable(penalty_model(s, 2))
        >>> twin = table.copy(); twin.add(np.array([[0, 0], [1, 0], [2, 0]]))
        >>> bool(twin.node.any()), bool(table.node.any())
        (True, False)
        """
        out = SeparationTable.__new__(SeparationTable)
        out.__dict__.update(self.__dict__)
        out.node = self.node.copy()
        out.edge = None if self.edge is None else self.edge.copy()
        return out
