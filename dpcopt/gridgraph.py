"""The free cells of a map as a graph (:class:`GridGraph`), and the fewest-moves search.

Part of :mod:`dpcopt.graph` (which re-exports everything here): nodes
``0..N-1`` in row-major order, the moves as offsets (index 0 is the wait), the
neighbour table ``neighbors[n, m]`` (``-1`` where move ``m`` is illegal from
``n``: off the map, blocked, or a diagonal that cuts a corner).
"""

from __future__ import annotations

import weakref
from dataclasses import dataclass
from functools import cached_property

import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import shortest_path

from dpcopt.deadline import Deadline
from dpcopt.scenario import Cell, GridMap

__all__ = ["GridGraph", "grid_graph", "breadth_first_hops", "MOVE_OFFSETS", "SCIPY_NODES"]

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

    Built by :func:`grid_graph`; every array is read-only.

    Attributes
    ----------
    width, height : int
        The map's columns and rows.
    moves : {4, 8}
        The neighbourhood it was built for.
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

    Examples
    --------
    >>> from dpcopt.scenario import GridMap
    >>> g = grid_graph(GridMap.from_rows(["..", ".@"]), moves=8)
    >>> g.num_nodes, g.num_moves, g.cells.tolist()
    (3, 9, [[0, 0], [1, 0], [0, 1]])
    >>> int(g.neighbors[g.node((1, 0)), 6])  # move (-1, +1) would cut the blocked (1, 1)
    -1
    >>> int(g.neighbors[g.node((1, 0)), 3])  # move (-1, 0)
    0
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
        """Node of a free cell.

        Parameters
        ----------
        cell : (int, int)
            ``(x, y)``.

        Returns
        -------
        int
            Its node id in ``0..N-1``.

        Raises
        ------
        ValueError
            For a blocked cell or one off the map.

        Examples
        --------
        >>> from dpcopt.scenario import GridMap
        >>> g = grid_graph(GridMap.from_rows([".@."]), moves=4)
        >>> g.node((2, 0))
        1
        >>> g.node((1, 0))
        Traceback (most recent call last):
        ...
        ValueError: cell [1, 0] is not a free cell of the map
        """
        x, y = int(cell[0]), int(cell[1])
        if not (0 <= x < self.width and 0 <= y < self.height) or self.index[y, x] < 0:
            raise ValueError(f"cell {[x, y]} is not a free cell of the map")
        return int(self.index[y, x])

    def nodes(self, cells: np.ndarray) -> np.ndarray:
        """Nodes of an ``(..., 2)`` array of cells (``-1`` for blocked cells).

        Parameters
        ----------
        cells : (..., 2) int array_like
            Cells ``(x, y)`` on the map.

        Returns
        -------
        (...) int array
            Node ids, ``-1`` for blocked cells.

        Raises
        ------
        ValueError
            When the last axis is not ``(x, y)``, or for a cell off the map
            (named; without the check a negative coordinate would wrap around
            to the far side of the map).

        Examples
        --------
        >>> from dpcopt.scenario import GridMap
        >>> g = grid_graph(GridMap.from_rows([".@."]), moves=4)
        >>> g.nodes([[0, 0], [1, 0], [2, 0]]).tolist()
        [0, -1, 1]
        >>> g.nodes([[0, 0], [-1, 0]])
        Traceback (most recent call last):
        ...
        ValueError: cell [-1, 0] is off the 3x1 map (x in 0..2, y in 0..0)
        """
        cells = np.asarray(cells, dtype=int)
        if cells.ndim == 0 or cells.shape[-1] != 2:
            raise ValueError(f"expected cells (x, y) on the last axis, got shape {cells.shape}")
        x, y = cells[..., 0], cells[..., 1]
        off = (x < 0) | (x >= self.width) | (y < 0) | (y >= self.height)
        if off.any():
            bad = cells[off][0].tolist()
            raise ValueError(
                f"cell {bad} is off the {self.width}x{self.height} map"
                f" (x in 0..{self.width - 1}, y in 0..{self.height - 1})"
            )
        return self.index[y, x]

    def move_cost(self, cost_rule: str) -> np.ndarray:
        """Cost of each move under a rule: Euclidean length, or 1 per step.

        Parameters
        ----------
        cost_rule : {"distance", "time"}
            ``distance``: :attr:`step_length` (the wait costs 0); any other value
            (``time``): 1 for every move, the wait included.

        Returns
        -------
        (M,) float array

        Examples
        --------
        >>> from dpcopt.scenario import GridMap
        >>> g = grid_graph(GridMap.empty(2, 2), moves=4)
        >>> g.move_cost("distance").tolist(), g.move_cost("time").tolist()
        ([0.0, 1.0, 1.0, 1.0, 1.0], [1.0, 1.0, 1.0, 1.0, 1.0])
        """
        return self.step_length if cost_rule == "distance" else np.ones(self.num_moves)

    @cached_property
    def _edges(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        src, m = np.nonzero(self.neighbors[:, 1:] >= 0)
        m = m + 1
        return src, self.neighbors[src, m], m

    def adjacency(self, *, weighted: bool) -> csr_matrix:
        """Sparse adjacency without waits: move length, or 1 when unweighted.

        Parameters
        ----------
        weighted : bool
            Entries are Euclidean move lengths when True, 1 when False.

        Returns
        -------
        (N, N) scipy.sparse.csr_matrix
            Entry ``[u, v]`` for each legal non-wait move from ``u`` to ``v``.

        Examples
        --------
        >>> from dpcopt.scenario import GridMap
        >>> g = grid_graph(GridMap.empty(2, 2), moves=8)
        >>> g.adjacency(weighted=True).toarray()[0].round(3).tolist()
        [0.0, 1.0, 1.0, 1.414]
        """
        src, dst, m = self._edges
        w = self.step_length[m] if weighted else np.ones(len(m))
        return csr_matrix((w, (src, dst)), shape=(self.num_nodes, self.num_nodes))

    def hops_from(
        self, sources: np.ndarray, *, limit: int | None = None, deadline: Deadline | None = None
    ) -> np.ndarray:
        """``(len(sources), N)`` fewest moves from each source (``inf`` if unreachable).

        Parameters
        ----------
        sources : int or (S,) int array_like
            Source nodes.
        limit : int or None
            Stop the search at that many moves (farther nodes read ``inf``);
            ``None`` searches the whole map.
        deadline : Deadline or None
            Checked between the search's levels (not on maps of up to
            ``SCIPY_NODES`` nodes searched without a ``limit``, where one scipy
            call is fast).

        Returns
        -------
        (S, N) float array
            ``out[i, v]`` is the fewest moves from ``sources[i]`` to node ``v``.

        Raises
        ------
        TimeLimitReached
            If ``deadline`` expires during the search.

        Examples
        --------
        >>> from dpcopt.scenario import GridMap
        >>> g = grid_graph(GridMap.empty(3, 1), moves=4)
        >>> g.hops_from([0, 2]).tolist()
        [[0.0, 1.0, 2.0], [2.0, 1.0, 0.0]]
        >>> g.hops_from(0, limit=1).tolist()
        [[0.0, 1.0, inf]]
        """
        sources = np.atleast_1d(np.asarray(sources, dtype=int))
        if limit is None and self.num_nodes <= SCIPY_NODES:  # fast enough to need no deadline
            return self._distances(sources, weighted=False)
        out = np.empty((len(sources), self.num_nodes))
        for i, s in enumerate(sources.tolist()):
            out[i] = breadth_first_hops(self.neighbors, s, limit=limit, deadline=deadline)
        return out

    def lengths_from(self, sources: np.ndarray) -> np.ndarray:
        """``(len(sources), N)`` shortest Euclidean path lengths.

        Parameters
        ----------
        sources : int or (S,) int array_like
            Source nodes.

        Returns
        -------
        (S, N) float array
            Length (in cells) of a shortest path over the legal moves from
            ``sources[i]`` to node ``v``, ``inf`` if unreachable.

        Examples
        --------
        >>> from dpcopt.scenario import GridMap
        >>> g = grid_graph(GridMap.empty(2, 2), moves=8)
        >>> g.lengths_from(0).round(3).tolist()
        [[0.0, 1.0, 1.0, 1.414]]
        """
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
        """The grid as an undirected :class:`networkx.Graph` (nodes are cells).

        Returns
        -------
        networkx.Graph
            Nodes are cells ``(x, y)`` with attribute ``node`` (the node id);
            edges are the legal non-wait moves with attribute ``length``.

        Examples
        --------
        >>> from dpcopt.scenario import GridMap
        >>> nxg = grid_graph(GridMap.empty(2, 1), moves=4).to_networkx()
        >>> sorted(nxg.nodes), nxg.edges[(0, 0), (1, 0)]["length"]
        ([(0, 0), (1, 0)], 1.0)
        """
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

    Parameters
    ----------
    neighbors : (N, M) int array
        A :attr:`GridGraph.neighbors` table (column 0, the wait, is ignored).
    source : int
        The source node.
    limit : int or None
        Stop after that many moves; ``None`` searches everything reachable.
    deadline : Deadline or None
        Checked before each level.

    Returns
    -------
    (N,) float array
        Fewest moves to each node; ``inf`` if unreachable or beyond ``limit``.

    Raises
    ------
    TimeLimitReached
        If ``deadline`` expires.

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
    """The :class:`GridGraph` of a map (cached per map object and ``moves``).

    Parameters
    ----------
    grid : GridMap
        The map; node ids follow its free cells in row-major order.
    moves : {4, 8}
        The neighbourhood; a diagonal needs both orthogonal cells free.

    Returns
    -------
    GridGraph
        The same object for repeated calls with the same map object (while it
        lives) and ``moves``.

    Raises
    ------
    ValueError
        If ``moves`` is not 4 or 8.

    Examples
    --------
    >>> from dpcopt.scenario import GridMap
    >>> m = GridMap.from_rows(["...", ".@."])
    >>> g = grid_graph(m, moves=4)
    >>> g.num_nodes, grid_graph(m, moves=4) is g
    (5, True)
    """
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
