"""Violations of the pairwise constraints, and the penalty arrays of a best response.

Every hard pairwise constraint of a scenario becomes a hinge (eqs. 21-22):

- communication, for a pair active at step ``t``: ``max(0, d - pi_kl(t))`` at
  the nodes;
- separation ``r`` at the nodes: ``max(0, r - d)``;
- separation on the edges ``t -> t+1``: under ``motion`` the hinge of the
  minimum distance of the two agents moving in straight lines at constant
  speed, ``max(0, r - min_s |D(s)|)``; under ``steps`` a swap of cells costs
  ``r`` (the hinge of a head-on pass, whose minimum distance is 0).

``V[k, l, t]`` (:func:`pair_violations`) sums the hinges of pair ``(k, l)``
at node ``t`` and on edge ``t -> t+1``; a plan satisfies every pairwise
constraint exactly when ``V`` is zero (to 1e-9, the contract's tolerance).
A best response of agent ``k`` pays ``2 * sum_l W[k, l, t] * V[k, l, t]``
(eq. 24), which :func:`penalty_arrays` turns into the ``node_penalty`` and
``edge_penalty`` arrays of :func:`dpcopt.paths.cheapest_path`.

Locality makes this cheap: a separation hinge is nonzero only for the few
cells within ``r`` (nodes) or ``r + 2 * longest move`` (edges) of the other
agent, so the hinges are precomputed once per scenario as small tables of
relative offsets (:class:`PenaltyModel`) and scattered with ``np.bincount``;
communication hinges are dense but only for the constrained partners.
"""

from __future__ import annotations

import math
import weakref
from dataclasses import dataclass

import numpy as np

from dpcopt.geometry import closest_approach
from dpcopt.graph import GridGraph, grid_graph
from dpcopt.scenario import Scenario

__all__ = [
    "PenaltyModel",
    "penalty_model",
    "path_moves",
    "pair_violations",
    "penalty_arrays",
    "add_communication",
    "segment_min_distance",
    "TOLERANCE",
]

TOLERANCE = 1e-9
"""Hinges at or below this are zero: the validator's tolerance (SCENARIO.md)."""


# The closest approach along motion has one kernel, in the model layer (the validators use it too).
segment_min_distance = closest_approach


@dataclass(frozen=True, eq=False)
class PenaltyModel:
    """What the hinges of one scenario at one horizon need, precomputed.

    Attributes
    ----------
    graph : GridGraph
    horizon : int
    separation : float
        ``r`` (0: no separation).
    check : {"motion", "steps"}
    num_agents : int
        ``K``.
    partners : tuple of int arrays
        For each agent, the agents it is ever constrained to stay near.
    comm_agents, comm_partners, comm_limits : (P,) int, (P,) int, (P, horizon + 1) float
        The constrained pairs as ordered pairs ``(k, l)``, both orders, sorted,
        with their ``pi_kl(t)`` (``inf`` at steps no window constrains them):
        memory for the links only, not for every pair (:meth:`limit`).
    node_offsets, node_hinge : (S, 2) int, (S,) float
        Cells ``e`` relative to the other agent with ``|e| < r``, and ``r - |e|``.
    edge_offsets, edge_moves, edge_hinge : (M, L, 2) int, (M, L) int, (M, L) float
        For the other agent's move ``m_l`` (ending at cell ``b``): the arrival
        cells ``b + e``, own moves ``m_k`` and hinges of every edge whose
        motion comes closer than ``r``; rows are padded with zero hinges.
    move_index : (3, 3) int array
        Move of a displacement ``(dx, dy)`` at ``[dx + 1, dy + 1]`` (-1: none).

    Examples
    --------
    Built by :func:`penalty_model`; two agents constrained to stay within 2
    cells of each other are each other's partners:

    >>> from dpcopt.scenario import Agent, CommunicationWindow, GridMap, Scenario
    >>> s = Scenario(grid=GridMap.empty(3, 1), agents=(Agent("a", (0, 0), (2, 0)),
    ...     Agent("b", (1, 0), (1, 0))),
    ...     communication=(CommunicationWindow(0, None, ((0, 1),), 2.0),))
    >>> m = penalty_model(s, 2)
    >>> m.num_agents, [p.tolist() for p in m.partners], m.limit(0, 1).tolist()
    (2, [[1], [0]], [2.0, 2.0, 2.0])
    """

    graph: GridGraph
    horizon: int
    separation: float
    check: str
    num_agents: int
    partners: tuple[np.ndarray, ...]
    comm_agents: np.ndarray
    comm_partners: np.ndarray
    comm_limits: np.ndarray
    node_offsets: np.ndarray
    node_hinge: np.ndarray
    edge_offsets: np.ndarray
    edge_moves: np.ndarray
    edge_hinge: np.ndarray
    move_index: np.ndarray

    def __post_init__(self) -> None:
        rows = {
            (int(k), int(l)): i
            for i, (k, l) in enumerate(zip(self.comm_agents, self.comm_partners))
        }
        object.__setattr__(self, "_comm_rows", rows)

    def limit(self, k: int, l: int) -> np.ndarray:
        """``pi_kl(t)`` for ``t = 0..horizon`` (``inf`` where the pair is unconstrained).

        Parameters
        ----------
        k, l : int
            Two agents.

        Returns
        -------
        (horizon + 1,) float array
            A row of :attr:`comm_limits` (not a copy), or a new row of ``inf``.
        """
        i = self._comm_rows.get((int(k), int(l)))
        return np.full(self.horizon + 1, np.inf) if i is None else self.comm_limits[i]


def penalty_model(scenario: Scenario, horizon: int) -> PenaltyModel:
    """Precompute the hinge tables of ``scenario`` at ``horizon``.

    Parameters
    ----------
    scenario : Scenario
        The map, moves, separation ``r``, its check and the communication windows.
    horizon : int
        The number of steps ``T`` (the tables cover steps ``0..T``).

    Returns
    -------
    PenaltyModel
        The grid graph and the node, edge and communication hinge tables.

    Examples
    --------
    >>> from dpcopt.scenario import Agent, GridMap, Scenario
    >>> s = Scenario(grid=GridMap.empty(3, 3), agents=(Agent("a", (0, 0), (2, 2)),
    ...     Agent("b", (2, 0), (0, 2))), separation=1.0, moves=4, separation_check="steps")
    >>> m = penalty_model(s, 4)
    >>> m.node_offsets.tolist(), m.node_hinge.tolist()  # r = 1: only the other's own cell
    ([[0, 0]], [1.0])
    """
    graph = grid_graph(scenario.grid, scenario.moves)
    r = float(scenario.separation)
    offsets = graph.offsets
    # Sparse: a dense (K, K, T + 1) table of limits is most of the memory at hundreds of agents.
    pairs, rows = scenario.communication_rows(horizon)
    k = scenario.num_agents
    used = np.isfinite(rows).any(axis=1)
    pairs, rows = pairs[used], rows[used]
    comm_k = np.concatenate([pairs[:, 0], pairs[:, 1]])
    comm_l = np.concatenate([pairs[:, 1], pairs[:, 0]])
    both = np.concatenate([rows, rows])
    order = np.lexsort((comm_l, comm_k))  # sorted by (k, l), as np.nonzero of a (K, K) table
    comm_k, comm_l, both = comm_k[order], comm_l[order], both[order]
    split = np.searchsorted(comm_k, np.arange(k + 1))
    partners = tuple(comm_l[split[i] : split[i + 1]] for i in range(k))
    node_offsets, node_hinge = _node_table(r)
    edge_offsets, edge_moves, edge_hinge = _edge_table(r, scenario.separation_check, offsets)
    move_index = np.full((3, 3), -1, dtype=np.int64)
    move_index[offsets[:, 0] + 1, offsets[:, 1] + 1] = np.arange(len(offsets))
    return PenaltyModel(
        graph=graph,
        horizon=int(horizon),
        separation=r,
        check=scenario.separation_check,
        num_agents=k,
        partners=partners,
        comm_agents=comm_k,
        comm_partners=comm_l,
        comm_limits=both,
        node_offsets=node_offsets,
        node_hinge=node_hinge,
        edge_offsets=edge_offsets,
        edge_moves=edge_moves,
        edge_hinge=edge_hinge,
        move_index=move_index,
    )


def _stencil(radius: float) -> np.ndarray:
    n = int(math.ceil(radius))
    g = np.arange(-n, n + 1)
    e = np.stack(np.meshgrid(g, g, indexing="ij"), axis=-1).reshape(-1, 2)
    return e[np.hypot(e[:, 0], e[:, 1]) < radius]


def _node_table(r: float) -> tuple[np.ndarray, np.ndarray]:
    if r <= 0:
        return np.zeros((0, 2), dtype=np.int64), np.zeros(0)
    e = _stencil(r)
    hinge = r - np.hypot(e[:, 0], e[:, 1])
    keep = hinge > TOLERANCE
    return e[keep].astype(np.int64), hinge[keep]


def _edge_table(
    r: float, check: str, offsets: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    m = len(offsets)
    rows: list[list[tuple[int, int, int, float]]] = [[] for _ in range(m)]
    if r > 0 and check == "steps":
        # A swap: k arrives at l's old cell a = b - o_l, by the opposite move.
        for ml in range(1, m):
            opp = int(np.flatnonzero((offsets == -offsets[ml]).all(axis=1))[0])
            rows[ml].append((-int(offsets[ml, 0]), -int(offsets[ml, 1]), opp, r))
    elif r > 0:
        longest = float(np.hypot(offsets[:, 0], offsets[:, 1]).max())
        e = _stencil(r + 2 * longest + 1)
        for ml in range(m):
            for mk in range(m):
                # Relative position at t is e - o_k + o_l, at t + 1 it is e.
                d0 = e - offsets[mk] + offsets[ml]
                hinge = r - segment_min_distance(d0.astype(float), e.astype(float))
                for (dx, dy), h in zip(e[hinge > TOLERANCE].tolist(), hinge[hinge > TOLERANCE]):
                    rows[ml].append((dx, dy, mk, float(h)))
    width = max(1, max(len(row) for row in rows))
    edge_offsets = np.zeros((m, width, 2), dtype=np.int64)
    edge_moves = np.zeros((m, width), dtype=np.int64)
    edge_hinge = np.zeros((m, width))
    for ml, row in enumerate(rows):
        for j, (dx, dy, mk, h) in enumerate(row):
            edge_offsets[ml, j] = (dx, dy)
            edge_moves[ml, j] = mk
            edge_hinge[ml, j] = h
    return edge_offsets, edge_moves, edge_hinge


def path_moves(model: PenaltyModel, cells: np.ndarray) -> np.ndarray:
    """``(K, T)`` move index of each agent from ``t`` to ``t + 1`` (0 = wait).

    Parameters
    ----------
    model : PenaltyModel
        Gives the move numbering (:attr:`PenaltyModel.move_index`).
    cells : (K, T + 1, 2) int array
        Every agent's path, cells ``(x, y)``; consecutive cells at most one
        move apart (larger jumps are not checked).

    Returns
    -------
    (K, T) int array
        The index of the move into ``model.graph.offsets``, -1 for a
        displacement that is not a move of the graph (a diagonal under 4 moves).

    Examples
    --------
    >>> from dpcopt.scenario import Agent, GridMap, Scenario
    >>> s = Scenario(grid=GridMap.empty(2, 1), agents=(Agent("a", (0, 0), (1, 0)),), moves=4)
    >>> m = penalty_model(s, 2)
    >>> moves = path_moves(m, np.array([[[0, 0], [1, 0], [1, 0]]]))
    >>> moves[0, 1], m.graph.offsets[moves[0, 0]].tolist()
    (np.int64(0), [1, 0])
    """
    d = np.diff(cells, axis=1)
    return model.move_index[d[..., 0] + 1, d[..., 1] + 1]


def pair_violations(
    model: PenaltyModel, cells: np.ndarray, rows: np.ndarray | None = None
) -> np.ndarray:
    """``V[i, l, t]``: the hinges of agent ``rows[i]`` against agent ``l`` at step ``t``.

    Parameters
    ----------
    model : PenaltyModel
    cells : (K, T + 1, 2) int array
        Every agent's path.
    rows : int array, optional
        The agents to measure (default: all); ``V`` is ``(len(rows), K, T + 1)``.

    Returns
    -------
    (R, K, T + 1) float array
        ``V``, ``R = len(rows)`` (``K`` by default): at step ``t < T`` the
        separation hinges of the node at ``t`` plus those of the edge
        ``t -> t + 1``, at every step the communication hinge of an active
        window; 0 against itself and wherever at most :data:`TOLERANCE`.
        Symmetric in its first two axes when ``rows`` is all agents.

    Notes
    -----
    Only squared integer distances are computed for every pair and step; the
    hinges themselves are evaluated where they can be nonzero (pairs closer
    than ``r``, or than ``r + 2 * longest move`` for motion and swaps, and the
    constrained pairs for communication).

    Examples
    --------
    >>> from dpcopt.scenario import Agent, GridMap, Scenario
    >>> s = Scenario(grid=GridMap.empty(2, 1), agents=(Agent("a", (0, 0), (1, 0)),
    ...     Agent("b", (1, 0), (0, 0))), separation=1.0, moves=4, separation_check="steps")
    >>> swap = np.array([[[0, 0], [1, 0]], [[1, 0], [0, 0]]])
    >>> pair_violations(penalty_model(s, 1), swap)[0, 1].tolist()  # edge 0 -> 1 is a swap
    [1.0, 0.0]
    """
    cells = np.asarray(cells, dtype=np.int64)
    agents = np.arange(len(cells)) if rows is None else np.asarray(rows, dtype=np.int64)
    mine = cells[agents]
    dx = mine[:, None, :, 0] - cells[None, :, :, 0]
    dy = mine[:, None, :, 1] - cells[None, :, :, 1]
    d2 = dx * dx + dy * dy  # (R, K, T+1)
    v = np.zeros(d2.shape)
    r = model.separation
    if r > 0:
        i, l, t = np.nonzero(d2 < r * r)
        v[i, l, t] += r - np.sqrt(d2[i, l, t])
        if model.check == "motion":
            reach = r + 2.0 * float(model.graph.step_length.max())
            i, l, t = np.nonzero(d2[..., :-1] < reach * reach)
            d0 = np.stack([dx[i, l, t], dy[i, l, t]], axis=-1).astype(float)
            d1 = np.stack([dx[i, l, t + 1], dy[i, l, t + 1]], axis=-1).astype(float)
            v[i, l, t] += np.maximum(0.0, r - segment_min_distance(d0, d1))
        else:
            i, l, t = np.nonzero((d2[..., :-1] > 0) & (d2[..., :-1] <= 2))  # neighbours at t
            swap = (mine[i, t + 1] == cells[l, t]).all(-1) & (mine[i, t] == cells[l, t + 1]).all(-1)
            v[i[swap], l[swap], t[swap]] += r
    if model.comm_agents.size:
        pos = np.full(len(cells), -1)
        pos[agents] = np.arange(len(agents))
        sel = pos[model.comm_agents] >= 0
        i, l, lim = pos[model.comm_agents[sel]], model.comm_partners[sel], model.comm_limits[sel]
        with np.errstate(invalid="ignore"):
            hinge = np.where(np.isfinite(lim), np.maximum(0.0, np.sqrt(d2[i, l]) - lim), 0.0)
        v[i, l] += hinge
    v[np.arange(len(agents)), agents, :] = 0.0
    v[v <= TOLERANCE] = 0.0
    return v


def penalty_arrays(
    model: PenaltyModel,
    cells: np.ndarray,
    moves: np.ndarray,
    k: int,
    weights: np.ndarray,
    *,
    partner_floor: float = 0.0,
) -> tuple[np.ndarray, np.ndarray | None]:
    """Agent ``k``'s ``node_penalty`` and ``edge_penalty`` against the others' paths.

    Parameters
    ----------
    model : PenaltyModel
    cells : (K, T + 1, 2) int array
        Every agent's current path; row ``k`` is ignored.
    moves : (K, T) int array
        :func:`path_moves` of ``cells``.
    k : int
    weights : (K, T + 1) float array
        ``W[k, l, t]``; only entries ``> 0`` (and ``l != k``) are priced.
    partner_floor : float
        Added to the weights of the communication partners only (DPC's ``avoid``
        price, whose separation part comes from a :class:`~dpcopt.dpc.table.SeparationTable`).

    Returns
    -------
    node_penalty : (T + 1, N) array
        ``2 * sum_l W[k, l, t] * hinge`` at each node.
    edge_penalty : (T, N, M) array or None
        The same for the edge hinges, indexed as :func:`dpcopt.paths.cheapest_path`
        expects (by arrival node and move); ``None`` when there are none.

    Examples
    --------
    ``b`` stands still at ``(1, 0)``; a weight at step 1 prices ``a`` being
    there at that step (hinge ``r = 1``, twice the weight):

    >>> from dpcopt.scenario import Agent, GridMap, Scenario
    >>> s = Scenario(grid=GridMap.empty(3, 1), agents=(Agent("a", (0, 0), (2, 0)),
    ...     Agent("b", (1, 0), (1, 0))), separation=1.0, moves=4, separation_check="steps")
    >>> m = penalty_model(s, 2)
    >>> cells = np.array([[[0, 0], [1, 0], [2, 0]], [[1, 0], [1, 0], [1, 0]]])
    >>> w = np.zeros((2, 3)); w[1, 1] = 0.5
    >>> node, edge = penalty_arrays(m, cells, path_moves(m, cells), 0, w)
    >>> node.tolist(), edge is None
    ([[0.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 0.0]], True)
    """
    graph = model.graph
    tau, n = model.horizon, graph.num_nodes
    w = np.array(weights, dtype=float)
    w[k] = 0.0
    node = np.zeros((tau + 1) * n)
    edge = None
    if model.separation > 0:
        ls, ts = np.nonzero(w > 0)
        if len(ls):
            _scatter_nodes(node, graph, model, cells[ls, ts], ts, 2.0 * w[ls, ts])
        sel = ts < tau
        if sel.any():
            edge = _edge_scatter(
                graph, model, cells, moves, ls[sel], ts[sel], 2.0 * w[ls[sel], ts[sel]]
            )
    node = node.reshape(tau + 1, n)
    add_communication(node, model, cells, k, w + partner_floor if partner_floor else w)
    return node, edge


def add_communication(
    node: np.ndarray, model: PenaltyModel, cells: np.ndarray, k: int, weights: np.ndarray
) -> None:
    """Add agent ``k``'s communication prices ``2 * W[k, l, t] * hinge`` to ``node`` (in place).

    Only ``k``'s constrained partners ``l`` with ``weights[l, t] > 0`` at
    steps where their window is active are priced (separation is not: see
    :func:`penalty_arrays`).

    Parameters
    ----------
    node : (T + 1, N) float array
        Node prices, changed in place.
    model : PenaltyModel
    cells : (K, T + 1, 2) int array
        Every agent's path; row ``k`` is not read.
    k : int
        The agent whose prices these are.
    weights : (K, T + 1) float array
        ``W[k, l, t]`` for every ``l``.

    Examples
    --------
    ``b`` stays at ``(0, 0)`` and must be within 1 of ``a``; only the far
    cell ``(2, 0)``, 2 away, has a hinge (1), priced at twice the weight:

    >>> from dpcopt.scenario import Agent, CommunicationWindow, GridMap, Scenario
    >>> s = Scenario(grid=GridMap.empty(3, 1), agents=(Agent("a", (1, 0), (1, 0)),
    ...     Agent("b", (0, 0), (0, 0))),
    ...     communication=(CommunicationWindow(0, None, ((0, 1),), 1.0),))
    >>> m = penalty_model(s, 1)
    >>> node = np.zeros((2, 3))
    >>> add_communication(node, m, np.array([[[1, 0]] * 2, [[0, 0]] * 2]), 0, np.full((2, 2), 0.5))
    >>> node.tolist()
    [[0.0, 0.0, 1.0], [0.0, 0.0, 1.0]]
    """
    if not len(model.partners[k]):
        return
    graph = model.graph
    dist, at_node, span = _distance_lookup(graph)
    for l in model.partners[k]:
        lim = model.limit(k, l)
        ts = np.flatnonzero(np.isfinite(lim) & (weights[l] > 0))
        if len(ts) == 0:
            continue
        c = cells[l, ts]
        # Distances by lookup of the offset (one gather) instead of a hypot per node and step.
        d = dist[at_node[None, :] - (c[:, 0] * span + c[:, 1])[:, None]]
        d -= lim[ts, None]
        hinge = np.where(d > TOLERANCE, d, 0.0)
        hinge *= 2.0 * weights[l, ts, None]
        node[ts] += hinge


_LOOKUPS: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def _distance_lookup(graph: GridGraph) -> tuple[np.ndarray, np.ndarray, int]:
    """Euclidean length of every offset between two cells, and each node's index into it.

    ``dist[at_node[v] - (x * span + y)]`` is the distance from node ``v`` to cell ``(x, y)``.
    """
    hit = _LOOKUPS.get(graph)
    if hit is None:
        w, h = graph.width, graph.height
        span = 2 * h - 1
        dx = np.arange(-(w - 1), w)[:, None]
        dy = np.arange(-(h - 1), h)[None, :]
        dist = np.hypot(dx, dy).ravel()
        x, y = graph.cells[:, 0], graph.cells[:, 1]
        at_node = x * span + y + (w - 1) * span + (h - 1)
        hit = (dist, at_node, span)
        _LOOKUPS[graph] = hit
    return hit


def _in_map(graph: GridGraph, xy: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Node of each cell of ``xy`` (``(..., 2)``) and a mask of those that are free cells."""
    x, y = xy[..., 0], xy[..., 1]
    inside = (x >= 0) & (x < graph.width) & (y >= 0) & (y < graph.height)
    nodes = np.full(x.shape, -1, dtype=np.int64)
    nodes[inside] = graph.index[y[inside], x[inside]]
    return nodes, nodes >= 0


def _scatter_nodes(
    out: np.ndarray,
    graph: GridGraph,
    model: PenaltyModel,
    at: np.ndarray,
    ts: np.ndarray,
    scale: np.ndarray,
) -> None:
    nodes, ok = _in_map(graph, at[:, None, :] + model.node_offsets[None, :, :])
    flat = ts[:, None] * graph.num_nodes + nodes
    values = scale[:, None] * model.node_hinge[None, :]
    out += np.bincount(flat[ok], weights=values[ok], minlength=out.size)


def _edge_scatter(
    graph: GridGraph,
    model: PenaltyModel,
    cells: np.ndarray,
    moves: np.ndarray,
    ls: np.ndarray,
    ts: np.ndarray,
    scale: np.ndarray,
) -> np.ndarray | None:
    ml = moves[ls, ts]
    hinge = model.edge_hinge[ml]  # (P, L)
    nodes, ok = _in_map(graph, cells[ls, ts + 1][:, None, :] + model.edge_offsets[ml])
    ok &= hinge > 0
    if not ok.any():
        return None
    n, m = graph.num_nodes, graph.num_moves
    flat = (ts[:, None] * n + nodes) * m + model.edge_moves[ml]
    values = scale[:, None] * hinge
    size = model.horizon * n * m
    return np.bincount(flat[ok], weights=values[ok], minlength=size).reshape(model.horizon, n, m)
