"""Pairwise constraints of the exact model, as sparse inequality blocks ``A x <= b``.

Rows are written in occupancy / move coordinates
(:class:`formulations.model.Coordinates`) and mapped to the arcs by one
sparse product.

- **Separation, cells**: one row per cell clique (:mod:`formulations.conflicts`)
  and step, summed over *all* agents: ``sum_k sum_{v in C} occ_k(v, t) <= 1``.
  For ``r <= 1`` the cliques are single cells (the MAPF vertex constraint).
- **Separation, moves**: one row per move clique and step, over all agents:
  swaps under ``steps``; swaps, crossing diagonals and cutting behind a
  turning agent (and every other pure motion conflict) under ``motion``.
- **Communication**: for an active pair ``(k, l)`` with range ``pi`` at step
  ``t`` and each cell ``u`` agent ``k`` may occupy,
  ``occ_k(u, t) <= sum_{v: d(u, v) <= pi} occ_l(v, t)``, in both directions.
  Since ``sum_v occ_l(v, t) = 1`` (flow conservation, also in the LP), the
  same row reads ``occ_k(u, t) + sum_{v: d(u, v) > pi} occ_l(v, t) <= 1``;
  each row is written in whichever form has fewer terms, and rows whose far
  set is empty (trivially satisfied) are dropped.

Rows whose terms belong to fewer than two agents are dropped: one agent is at
one cell and makes one move per step, so they can never bind.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from dpcopt.graph import TimeExpandedGraph
from dpcopt.scenario import Scenario
from formulations.conflicts import TOLERANCE, cell_clique_rows, move_clique_rows

__all__ = ["separation_rows", "communication_rows"]


def _sets_matrix(sets: list[np.ndarray], width: int) -> sp.csr_matrix:
    lengths = np.array([len(s) for s in sets], dtype=np.int64)
    indptr = np.concatenate([[0], np.cumsum(lengths)])
    indices = np.concatenate(sets) if sets else np.zeros(0, dtype=np.int64)
    return sp.csr_matrix((np.ones(len(indices)), indices, indptr), shape=(len(sets), width))


def _shared(block: sp.csr_matrix, period: int) -> sp.csr_matrix:
    """Sum the agent blocks of a coordinate map: row ``k * period + i`` -> row ``i``."""
    coo = block.tocoo()
    return sp.csr_matrix((coo.data, (coo.row % period, coo.col)), shape=(period, block.shape[1]))


def _clique_block(
    sets: sp.csr_matrix, available: list[np.ndarray], shared: sp.csr_matrix, layer: int
) -> tuple[sp.csr_matrix, np.ndarray]:
    """Rows ``sum over agents of a clique <= 1`` at every step where two agents can meet.

    ``available[k]`` is agent ``k``'s ``(steps, layer)`` 0/1 usage of coordinates.
    """
    n = shared.shape[1]
    if sets.shape[0] == 0 or not available:
        return sp.csr_matrix((0, n)), np.zeros(0)
    count = sum((sp.csr_matrix(a) @ sets.T).toarray() > 0 for a in available).astype(int)
    t_keep, c_keep = np.nonzero(count >= 2)
    if len(t_keep) == 0:
        return sp.csr_matrix((0, n)), np.zeros(0)
    picked = sets[c_keep]
    picked.indices = picked.indices + np.repeat(t_keep * layer, np.diff(picked.indptr))
    picked = sp.csr_matrix(
        (picked.data, picked.indices, picked.indptr), shape=(len(t_keep), shared.shape[0])
    )
    return (picked @ shared).tocsr(), np.ones(len(t_keep))


def separation_rows(
    scenario: Scenario, tegs: tuple[TimeExpandedGraph, ...], coords
) -> dict[str, tuple[sp.csr_matrix, np.ndarray]]:
    """The ``cells`` and ``moves`` separation blocks (empty when ``r = 0``).

    Both are also empty with fewer than two agents, and ``moves`` is empty at horizon 0.
    Only cliques two agents can reach at a step get a row.

    Parameters
    ----------
    scenario : Scenario
        The scenario (its separation ``r`` and ``separation_check`` are read).
    tegs : tuple of TimeExpandedGraph
        One (possibly capped) time-expanded graph per agent, on one base graph.
    coords : Coordinates
        The model's occupancy and move maps (:class:`formulations.model.Coordinates`).

    Returns
    -------
    dict
        ``{"cells": (A, b), "moves": (A, b)}``: for each block a CSR matrix with one
        column per model variable and its right-hand side (all ones), rows ``A x <= b``.

    Examples
    --------
    >>> from dpcopt.scenario import Agent, CommunicationWindow, GridMap, Scenario
    >>> from dpcopt.graph import time_expanded_graphs
    >>> from formulations.model import _agent_arcs, _coordinates, build_model
    >>> s = Scenario(grid=GridMap.empty(3, 2), agents=(Agent("a", (0, 0), (2, 0)),
    ...     Agent("b", (2, 0), (0, 0))), moves=4, cost="time", horizon=4, separation=1.0,
    ...     communication=(CommunicationWindow(0, None, ((0, 1),), 1.5),))
    >>> tegs = time_expanded_graphs(s, 4)
    >>> arcs = [_agent_arcs(teg, s.cost) for teg in tegs]
    >>> offsets = np.cumsum([0] + [len(a.kind) for a in arcs])
    >>> coords = _coordinates(arcs, offsets, tegs)[0]  # as build_model makes them
    >>> rows = separation_rows(s, tegs, coords)
    >>> rows["cells"][0].shape, rows["moves"][0].shape
    ((6, 80), (18, 80))
    >>> build_model(s).blocks["cells"], build_model(s).blocks["moves"]
    (6, 18)
    """
    r = scenario.separation
    graph = tegs[0].graph
    n = coords.occupancy.shape[1]
    empty = (sp.csr_matrix((0, n)), np.zeros(0))
    if r <= 0 or len(tegs) < 2:
        return {"cells": empty, "moves": empty}
    tau, n_cells, m_count = coords.horizon, coords.num_nodes, coords.num_moves
    cell_sets = _sets_matrix(cell_clique_rows(graph, r), n_cells)
    occ_shared = _shared(coords.occupancy, (tau + 1) * n_cells)
    present = [p.astype(float) for p in coords.present]
    cells = _clique_block(cell_sets, present, occ_shared, n_cells)
    if tau == 0:
        return {"cells": cells, "moves": empty}
    move_sets = _sets_matrix(
        move_clique_rows(graph, r, scenario.separation_check), n_cells * m_count
    )
    period = tau * n_cells * m_count
    used = np.asarray(coords.moves.getnnz(axis=1) > 0).reshape(len(tegs), tau, n_cells * m_count)
    mv_shared = _shared(coords.moves, period)
    moves = _clique_block(move_sets, [u.astype(float) for u in used], mv_shared, n_cells * m_count)
    return {"cells": cells, "moves": moves}


def communication_rows(
    scenario: Scenario, tegs: tuple[TimeExpandedGraph, ...], coords
) -> tuple[sp.csr_matrix, np.ndarray]:
    """The communication block: both directions of every active pair and step.

    Rows in the near or far form of the module docstring (``<= 0`` or ``<= 1``),
    whichever has fewer terms; rows that cannot bind are left out.

    Parameters
    ----------
    scenario : Scenario
        The scenario (its communication windows are read).
    tegs : tuple of TimeExpandedGraph
        One (possibly capped) time-expanded graph per agent, on one base graph.
    coords : Coordinates
        The model's occupancy and move maps (:class:`formulations.model.Coordinates`).

    Returns
    -------
    tuple
        ``(A, b)``: a CSR matrix with one column per model variable and its right-hand
        side (0 or 1 per row), rows ``A x <= b``; ``(0, n)`` and empty when no row binds.

    Examples
    --------
    >>> from dpcopt.scenario import Agent, CommunicationWindow, GridMap, Scenario
    >>> from dpcopt.graph import time_expanded_graphs
    >>> from formulations.model import _agent_arcs, _coordinates, build_model
    >>> s = Scenario(grid=GridMap.empty(3, 2), agents=(Agent("a", (0, 0), (2, 0)),
    ...     Agent("b", (2, 0), (0, 0))), moves=4, cost="time", horizon=4, separation=1.0,
    ...     communication=(CommunicationWindow(0, None, ((0, 1),), 1.5),))
    >>> tegs = time_expanded_graphs(s, 4)
    >>> arcs = [_agent_arcs(teg, s.cost) for teg in tegs]
    >>> offsets = np.cumsum([0] + [len(a.kind) for a in arcs])
    >>> coords = _coordinates(arcs, offsets, tegs)[0]  # as build_model makes them
    >>> a, b = communication_rows(s, tegs, coords)
    >>> a.shape[0] == build_model(s).blocks["communication"] == len(b)
    True
    >>> sorted(set(b.tolist()))
    [0.0, 1.0]
    """
    n = coords.occupancy.shape[1]
    tau, n_cells = coords.horizon, coords.num_nodes
    cells = np.asarray(tegs[0].graph.cells, dtype=float)
    present = coords.present
    rows, cols, vals, rhs = [], [], [], []
    count = 0
    for t, k, l, pi in scenario.communication_pairs(tau):
        for a, b in ((k, l), (l, k)):
            mine, theirs = np.flatnonzero(present[a, t]), np.flatnonzero(present[b, t])
            d = np.linalg.norm(cells[mine][:, None] - cells[theirs][None], axis=-1)
            near = d <= pi + TOLERANCE
            n_near = near.sum(axis=1)
            n_far = len(theirs) - n_near
            active = np.flatnonzero(n_far > 0)
            if len(active) == 0:
                continue
            far_form = n_far[active] < n_near[active]
            base_a = (a * (tau + 1) + t) * n_cells
            base_b = (b * (tau + 1) + t) * n_cells
            row_ids = count + np.arange(len(active))
            # occ_a(u, t): coefficient 1 in both forms
            rows.append(row_ids)
            cols.append(base_a + mine[active])
            vals.append(np.ones(len(active)))
            # the other agent's terms: -near (form <= 0) or +far (form <= 1)
            pick = np.where(far_form[:, None], ~near[active], near[active])
            i, j = np.nonzero(pick)
            rows.append(row_ids[i])
            cols.append(base_b + theirs[j])
            vals.append(np.where(far_form[i], 1.0, -1.0))
            rhs.append(far_form.astype(float))
            count += len(active)
    if count == 0:
        return sp.csr_matrix((0, n)), np.zeros(0)
    r = sp.csr_matrix(
        (np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
        shape=(count, coords.occupancy.shape[0]),
    )
    return (r @ coords.occupancy).tocsr(), np.concatenate(rhs)
