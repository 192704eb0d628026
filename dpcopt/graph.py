"""Grid graphs and the per-agent time-expanded graphs ``G_tk`` of the paper.

Every planner and formulation builds on this one module:

- :class:`GridGraph`: the free cells of a map as nodes ``0..N-1``, the moves
  as offsets (index 0 is the wait), and the neighbour table ``neighbors[n, m]``
  (``-1`` where move ``m`` is illegal from ``n``: off the map, blocked, or a
  diagonal that cuts a corner).
- :class:`TimeExpandedGraph`: ``G_k x {0..tau}`` pruned to the nodes an agent
  can use: ``(v, t)`` is kept only where ``hops(start, v) <= t`` and
  ``hops(v, goal) <= tau - t`` (hops = fewest moves: scipy's sparse graph
  routines on small maps, :func:`breadth_first_hops` on large ones). It is
  stored by its window (the cells with ``hops(start, v) + hops(v, goal) <=
  tau`` and their first and last steps), so its memory grows with the cells an
  agent can reach in time, not with the map; the dense ``(tau + 1, N)`` table
  is built only for the callers that ask for ``reach``.

Builders take an optional :class:`~dpcopt.deadline.Deadline`, checked between
agents and between the levels of each search.

Default horizon (:func:`default_horizon`): ``H0 + max(2, ceil(H0 / 4))``,
where ``H0`` is the largest number of moves any agent needs alone. Waiting is
free under the distance rule and waiting at the goal after the last arrival is
free under the time rule, so a longer horizon never raises the optimum; the
slack lets agents wait for or go around each other, and the 25 % keeps the
graphs small. Planners that find no plan may extend it (see :mod:`dpcopt.dpc`).

Examples
--------
>>> from dpcopt.scenario import GridMap
>>> g = grid_graph(GridMap.from_rows(["...", ".@.", "..."]), moves=8)
>>> g.num_nodes, g.num_moves
(8, 9)
>>> teg = time_expanded_graph(g, (0, 0), (2, 2), horizon=4)
>>> teg.layer(2).tolist() == [g.node((2, 0)), g.node((0, 2))]
True
"""

from __future__ import annotations

import math
import weakref
from dataclasses import dataclass
from functools import cached_property

import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import shortest_path

from dpcopt.deadline import Deadline
from dpcopt.scenario import Cell, GridMap, Scenario
from dpcopt.timegraph import TimeExpandedGraph

__all__ = [
    "GridGraph",
    "TimeExpandedGraph",
    "grid_graph",
    "time_expanded_graph",
    "time_expanded_graphs",
    "default_horizon",
    "shortest_path_costs",
    "minimum_horizon",
    "MOVE_OFFSETS",
    "breadth_first_hops",
    "agent_moves",
]

# Index 0 is always the wait; orthogonal moves next, then diagonals.
MOVE_OFFSETS = {
    4: ((0, 0), (1, 0), (0, 1), (-1, 0), (0, -1)),
    8: ((0, 0), (1, 0), (0, 1), (-1, 0), (0, -1), (1, 1), (-1, 1), (-1, -1), (1, -1)),
}


def _readonly(a: np.ndarray) -> np.ndarray:
    a.setflags(write=False)
    return a


@dataclass(frozen=True, eq=False)
class GridGraph:
    """The free cells of a grid as a graph, stored as arrays.

    Attributes
    ----------
    cells : (N, 2) int array
        ``(x, y)`` of node ``n``.
    index : (H, W) int array
        Node of cell ``(x, y)`` at ``index[y, x]``, ``-1`` for blocked cells.
    offsets : (M, 2) int array
        Move ``m`` goes from ``(x, y)`` to ``(x, y) + offsets[m]``; ``m = 0`` waits.
    step_length : (M,) float array
        Euclidean length of each move (0 for the wait).
    neighbors : (N, M) int array
        Node reached by move ``m`` from node ``n``, or ``-1`` if illegal.
    predecessors : (N, M) int array
        Node from which move ``m`` arrives at node ``n``, or ``-1``.
    """

    width: int
    height: int
    moves: int
    cells: np.ndarray
    index: np.ndarray
    offsets: np.ndarray
    step_length: np.ndarray
    neighbors: np.ndarray
    predecessors: np.ndarray

    def __repr__(self) -> str:
        return f"GridGraph({self.width}x{self.height}, {self.num_nodes} free cells, moves={self.moves})"

    @property
    def num_nodes(self) -> int:
        return int(self.cells.shape[0])

    @property
    def num_moves(self) -> int:
        return int(self.offsets.shape[0])

    def node(self, cell: Cell) -> int:
        """Node of a free cell; ``ValueError`` for a blocked or outside cell."""
        x, y = int(cell[0]), int(cell[1])
        if not (0 <= x < self.width and 0 <= y < self.height) or self.index[y, x] < 0:
            raise ValueError(f"cell {[x, y]} is not a free cell of the map")
        return int(self.index[y, x])

    def nodes(self, cells: np.ndarray) -> np.ndarray:
        """Nodes of an ``(..., 2)`` array of cells (``-1`` for blocked cells)."""
        cells = np.asarray(cells, dtype=int)
        return self.index[cells[..., 1], cells[..., 0]]

    def move_cost(self, cost_rule: str) -> np.ndarray:
        """Cost of each move under a rule: Euclidean length, or 1 per step."""
        return self.step_length if cost_rule == "distance" else np.ones(self.num_moves)

    @cached_property
    def _edges(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        src, m = np.nonzero(self.neighbors[:, 1:] >= 0)
        m = m + 1
        return src, self.neighbors[src, m], m

    def adjacency(self, *, weighted: bool) -> csr_matrix:
        """Sparse adjacency without waits: move length, or 1 when unweighted."""
        src, dst, m = self._edges
        w = self.step_length[m] if weighted else np.ones(len(m))
        return csr_matrix((w, (src, dst)), shape=(self.num_nodes, self.num_nodes))

    def hops_from(
        self, sources: np.ndarray, *, limit: int | None = None, deadline: Deadline | None = None
    ) -> np.ndarray:
        """``(len(sources), N)`` fewest moves from each source (``inf`` if unreachable).

        ``limit`` stops the search at that many moves (farther nodes read ``inf``);
        ``deadline`` is checked between the search's levels.
        """
        sources = np.atleast_1d(np.asarray(sources, dtype=int))
        if limit is None and self.num_nodes <= SCIPY_NODES:  # fast enough to need no deadline
            return self._distances(sources, weighted=False)
        out = np.empty((len(sources), self.num_nodes))
        for i, s in enumerate(sources.tolist()):
            out[i] = breadth_first_hops(self.neighbors, s, limit=limit, deadline=deadline)
        return out

    def lengths_from(self, sources: np.ndarray) -> np.ndarray:
        """``(len(sources), N)`` shortest Euclidean path lengths."""
        return self._distances(sources, weighted=True)

    def _distances(self, sources: np.ndarray, *, weighted: bool) -> np.ndarray:
        sources = np.atleast_1d(np.asarray(sources, dtype=int))
        if self.num_nodes == 0 or len(sources) == 0:
            return np.full((len(sources), self.num_nodes), np.inf)
        # Moves are symmetric, so distances *to* a node equal distances from it.
        method = "D" if weighted else "auto"
        return shortest_path(
            self.adjacency(weighted=weighted),
            method=method,
            directed=True,
            unweighted=not weighted,
            indices=sources,
        )

    def to_networkx(self):
        """The grid as an undirected :class:`networkx.Graph` (nodes are cells)."""
        import networkx as nx

        g = nx.Graph()
        for n, (x, y) in enumerate(self.cells.tolist()):
            g.add_node((x, y), node=n)
        src, dst, m = self._edges
        for a, b, mm in zip(src.tolist(), dst.tolist(), m.tolist()):
            g.add_edge(
                tuple(self.cells[a]), tuple(self.cells[b]), length=float(self.step_length[mm])
            )
        return g


# Up to this many nodes scipy's one call for all sources beats the per-source
# numpy search; beyond, its adjacency matrix costs more memory than the search.
SCIPY_NODES = 65_536


def breadth_first_hops(
    neighbors: np.ndarray,
    source: int,
    *,
    limit: int | None = None,
    deadline: Deadline | None = None,
) -> np.ndarray:
    """Fewest moves from ``source`` to every node (``inf`` beyond ``limit`` or unreachable).

    A level-synchronous search vectorised over each frontier: memory is a few
    arrays of the number of nodes, never an adjacency matrix.

    Examples
    --------
    >>> from dpcopt.scenario import GridMap
    >>> g = grid_graph(GridMap.from_rows(["...", ".@.", "..."]), moves=4)
    >>> breadth_first_hops(g.neighbors, g.node((0, 0))).tolist()
    [0.0, 1.0, 2.0, 1.0, 3.0, 2.0, 3.0, 4.0]
    >>> breadth_first_hops(g.neighbors, g.node((0, 0)), limit=1).tolist()[:3]
    [0.0, 1.0, inf]
    """
    n = neighbors.shape[0]
    hops = np.full(n, np.inf)
    seen = np.zeros(n, dtype=bool)
    hops[source] = 0.0
    seen[source] = True
    frontier = np.array([source], dtype=np.int64)
    level = 0
    while len(frontier) and (limit is None or level < limit):
        if deadline is not None:
            deadline.check("graph building")
        level += 1
        nb = neighbors[frontier, 1:].ravel()
        nb = nb[nb >= 0]
        nb = nb[~seen[nb]]
        if len(nb) == 0:
            break
        frontier = np.unique(nb)
        seen[frontier] = True
        hops[frontier] = level
    return hops


_GRAPH_CACHE: dict[tuple[int, int], tuple[weakref.ref, GridGraph]] = {}


def grid_graph(grid: GridMap, moves: int) -> GridGraph:
    """The :class:`GridGraph` of a map (cached per map object and ``moves``)."""
    key = (id(grid), moves)
    hit = _GRAPH_CACHE.get(key)
    if hit is not None and hit[0]() is grid:
        return hit[1]
    graph = _build_grid_graph(grid, moves)
    _GRAPH_CACHE[key] = (weakref.ref(grid), graph)
    return graph


def _build_grid_graph(grid: GridMap, moves: int) -> GridGraph:
    if moves not in MOVE_OFFSETS:
        raise ValueError(f"moves must be 4 or 8, got {moves!r}")
    free = grid.free
    h, w = free.shape
    ys, xs = np.nonzero(free)  # row-major order: node ids follow the rows
    n = len(xs)
    index = np.full((h, w), -1, dtype=np.int64)
    index[ys, xs] = np.arange(n)
    offsets = np.array(MOVE_OFFSETS[moves], dtype=np.int64)
    padded = np.full((h + 2, w + 2), -1, dtype=np.int64)  # a blocked border: no bounds checks
    padded[1:-1, 1:-1] = index
    neighbors = np.empty((n, len(offsets)), dtype=np.int64)
    for m, (dx, dy) in enumerate(offsets):
        target = padded[ys + 1 + dy, xs + 1 + dx]
        if dx != 0 and dy != 0:  # no corner cutting: both orthogonal cells must be free
            ok = (padded[ys + 1, xs + 1 + dx] >= 0) & (padded[ys + 1 + dy, xs + 1] >= 0)
            target = np.where(ok, target, -1)
        neighbors[:, m] = target
    opposite = np.array([_opposite(offsets, m) for m in range(len(offsets))])
    predecessors = neighbors[:, opposite]  # moves are symmetric: arrive by m = leave by -m
    return GridGraph(
        width=w,
        height=h,
        moves=moves,
        cells=_readonly(np.stack([xs, ys], axis=1)),
        index=_readonly(index),
        offsets=_readonly(offsets),
        step_length=_readonly(np.hypot(offsets[:, 0], offsets[:, 1]).astype(float)),
        neighbors=_readonly(neighbors),
        predecessors=_readonly(np.ascontiguousarray(predecessors)),
    )


def _opposite(offsets: np.ndarray, m: int) -> int:
    return int(np.nonzero((offsets == -offsets[m]).all(axis=1))[0][0])


def _windowed(
    graph: GridGraph, start: int, goal: int, hops_start: np.ndarray, hops_goal: np.ndarray, tau: int
) -> TimeExpandedGraph:
    """``(v, t)`` is kept where ``hops(start, v) <= t`` and ``hops(v, goal) <= tau - t``."""
    window = np.flatnonzero(hops_start + hops_goal <= tau)
    return TimeExpandedGraph(
        graph,
        int(tau),
        int(start),
        int(goal),
        window=_readonly(window),
        earliest=_readonly(hops_start[window].astype(np.int32)),
        latest=_readonly((tau - hops_goal[window]).astype(np.int32)),
    )


def time_expanded_graph(
    graph: GridGraph, start: Cell, goal: Cell, horizon: int, *, deadline: Deadline | None = None
) -> TimeExpandedGraph:
    """The pruned time-expanded graph of one agent (``deadline`` checked while building)."""
    s, g = graph.node(start), graph.node(goal)
    hops = graph.hops_from(np.array([s, g]), deadline=deadline)
    return _windowed(graph, s, g, hops[0], hops[1], int(horizon))


_HOPS_CACHE: list[tuple[tuple, weakref.ref, tuple]] = []


def _agent_hops(
    scenario: Scenario, deadline: Deadline | None = None
) -> tuple[GridGraph, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The graph, start and goal nodes, and hops from every start and goal (last one cached)."""
    graph = grid_graph(scenario.grid, scenario.moves)
    starts = graph.nodes(scenario.starts)
    goals = graph.nodes(scenario.goals)
    key = (id(graph), starts.tobytes(), goals.tobytes())
    if _HOPS_CACHE and _HOPS_CACHE[0][0] == key and _HOPS_CACHE[0][1]() is graph:
        return _HOPS_CACHE[0][2]
    k = len(starts)
    hops = _readonly(graph.hops_from(np.concatenate([starts, goals]), deadline=deadline))
    out = (graph, starts, goals, hops[:k], hops[k:])
    # One entry: the front door, the method and its bounds ask about the same scenario in turn.
    _HOPS_CACHE[:] = [(key, weakref.ref(graph), out)]
    return out


def agent_moves(scenario: Scenario, *, deadline: Deadline | None = None) -> np.ndarray:
    """``(K,)`` the fewest moves each agent needs alone (``inf`` if its goal is unreachable).

    Examples
    --------
    >>> from dpcopt.scenario import Agent, GridMap, Scenario
    >>> s = Scenario(grid=GridMap.from_rows(["...", "@@@", "..."]), agents=(Agent("a", (0, 0), (2, 0)),
    ...     Agent("b", (0, 2), (0, 0))))
    >>> agent_moves(s).tolist()
    [2.0, inf]
    """
    _, _, goals, hs, _ = _agent_hops(scenario, deadline)
    return hs[np.arange(len(goals)), goals]


def minimum_horizon(scenario: Scenario) -> float:
    """The fewest steps in which every agent alone can reach its goal (``inf`` if one cannot)."""
    _, _, goals, hs, _ = _agent_hops(scenario)
    return float(hs[np.arange(len(goals)), goals].max())


def default_horizon(scenario: Scenario, *, deadline: Deadline | None = None) -> int:
    """The scenario's horizon, or ``H0 + max(2, ceil(H0 / 4))`` (see the module docstring).

    Examples
    --------
    >>> from dpcopt.scenario import Agent, GridMap, Scenario
    >>> s = Scenario(grid=GridMap.empty(9, 1), agents=(Agent("a", (0, 0), (8, 0)),))
    >>> default_horizon(s)
    10
    """
    if scenario.horizon is not None:
        return scenario.horizon
    _, _, goals, hs, _ = _agent_hops(scenario, deadline)
    need = hs[np.arange(len(goals)), goals]
    finite = need[np.isfinite(need)]
    h0 = int(finite.max()) if len(finite) else 0
    return h0 + max(2, math.ceil(h0 / 4))


def time_expanded_graphs(
    scenario: Scenario, horizon: int | None = None, *, deadline: Deadline | None = None
) -> tuple[TimeExpandedGraph, ...]:
    """Every agent's pruned time-expanded graph at ``horizon`` (default: :func:`default_horizon`).

    Raises
    ------
    TimeLimitReached
        ``deadline`` ran out while the graphs were being built.
    """
    tau = default_horizon(scenario) if horizon is None else int(horizon)
    graph, starts, goals, hs, hg = _agent_hops(scenario, deadline)
    out = []
    for k in range(len(starts)):
        if deadline is not None:
            deadline.check("graph building")
        out.append(_windowed(graph, starts[k], goals[k], hs[k], hg[k], tau))
    return tuple(out)


def shortest_path_costs(scenario: Scenario) -> np.ndarray:
    """``(K,)`` each agent's cheapest cost alone, ignoring the horizon (``inf`` if unreachable).

    Under ``distance`` it is the Euclidean shortest path length; under ``time``
    the fewest moves. Their sum bounds the optimum below at every horizon.
    """
    graph = grid_graph(scenario.grid, scenario.moves)
    starts = graph.nodes(scenario.starts)
    goals = graph.nodes(scenario.goals)
    if scenario.cost == "distance":
        d = graph.lengths_from(starts)
    else:
        d = graph.hops_from(starts)
    return d[np.arange(len(starts)), goals]
