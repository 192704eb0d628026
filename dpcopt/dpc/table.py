"""A space-time table of the team's separation hinges: a reservation table with prices.

``node[t, v]`` sums, over the agents in the table, the separation hinge an agent
at node ``v`` at step ``t`` would have against each of them; ``edge[t, v, m]``
the same for the move ``m`` arriving at ``v`` at step ``t + 1`` (the layout of
:func:`dpcopt.paths.cheapest_path`). Adding or removing one agent scatters only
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

__all__ = ["SeparationTable"]


class SeparationTable:
    """The summed unit separation hinges of the agents added (module docstring).

    Parameters
    ----------
    model : PenaltyModel

    Attributes
    ----------
    node : ((T + 1) * N,) float array
    edge : (T * N * M,) float array or None
        ``None`` when the scenario has no edge hinges (no separation).
    """

    def __init__(self, model: PenaltyModel) -> None:
        g = model.graph
        self.model = model
        self.shape_node = (model.horizon + 1, g.num_nodes)
        self.shape_edge = (model.horizon, g.num_nodes, g.num_moves)
        self.active = model.separation > 0
        self.node = np.zeros(int(np.prod(self.shape_node)))
        has_edges = self.active and bool((model.edge_hinge > 0).any())
        self.edge = np.zeros(int(np.prod(self.shape_edge))) if has_edges else None
        hinges = np.concatenate([model.node_hinge, model.edge_hinge.ravel()])
        # Integer hinges (r = 1 under MAPF rules) cancel exactly; others leave rounding residue.
        self.exact = bool(np.all(hinges == np.round(hinges)))

    def entries(self, cells: np.ndarray):
        """Flat indices and hinges of one path ``(T + 1, 2)``: ``(node_idx, node_val, edge_idx, edge_val)``."""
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
        edge_idx = ((t * n + nodes) * g.num_moves + m.edge_moves[ml])[ok]
        return node_idx, node_val, edge_idx, hinge[ok]

    def add(self, cells: np.ndarray, sign: float = 1.0) -> None:
        """Add (``sign=1``) or remove (``sign=-1``) one agent's path ``(T + 1, 2)``."""
        if not self.active:
            return
        ni, nv, ei, ev = self.entries(cells)
        np.add.at(self.node, ni, sign * nv)
        if ei is not None:
            np.add.at(self.edge, ei, sign * ev)

    def priced(
        self, scale: float, without: np.ndarray | None = None
    ) -> tuple[np.ndarray, np.ndarray | None]:
        """``scale`` times the table, less the path ``without`` (an agent's own), as penalty arrays.

        Returns
        -------
        node : (T + 1, N) array
        edge : (T, N, M) array or None
        """
        node = scale * self.node
        edge = None if self.edge is None else scale * self.edge
        if without is not None and self.active:
            ni, nv, ei, ev = self.entries(without)
            np.add.at(node, ni, -scale * nv)
            if ei is not None:
                np.add.at(edge, ei, -scale * ev)
        # Removing a path leaves rounding residue where irrational hinges cancel: clear it.
        if without is not None and self.active and not self.exact:
            node[np.abs(node) < 1e-9 * max(1.0, abs(scale))] = 0.0
            if edge is not None:
                edge[np.abs(edge) < 1e-9 * max(1.0, abs(scale))] = 0.0
        node = node.reshape(self.shape_node)
        return node, None if edge is None else edge.reshape(self.shape_edge)
