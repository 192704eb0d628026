"""One agent's pruned time-expanded graph, stored by its time window (see :mod:`dpcopt.graph`)."""

from __future__ import annotations

from dataclasses import InitVar, dataclass

import numpy as np

from dpcopt.gridgraph import GridGraph

__all__ = ["TimeExpandedGraph"]


def _readonly(a: np.ndarray) -> np.ndarray:
    a.setflags(write=False)
    return a


@dataclass(frozen=True, eq=False)
class TimeExpandedGraph:
    """One agent's pruned time-expanded graph ``G_tk``.

    Node ``(v, t)`` exists where ``mask(t)[v]``; an edge joins ``(u, t)`` and
    ``(neighbors[u, m], t + 1)`` when both exist.

    Stored as a *window*: the nodes ``v`` on some start-goal path within the
    horizon, each with the steps ``earliest[i] <= t <= latest[i]`` at which it
    can be used. Its memory grows with the cells within the time window, not
    with the map. A dense ``(tau + 1, N)`` table can be given instead (the 5th
    argument, e.g. a graph trimmed further); :attr:`reach` builds the dense
    table on demand for the callers that index it.

    Usually built by :func:`dpcopt.graph.time_expanded_graph`.

    Parameters
    ----------
    graph : GridGraph
        The map's graph.
    horizon : int
        ``tau``: steps ``0..horizon``.
    start, goal : int
        The agent's start and goal nodes.
    dense : (horizon + 1, N) bool array_like or None
        ``dense[t, v]``: node ``(v, t)`` is kept. When given, ``window``,
        ``earliest`` and ``latest`` are derived from it (and any passed are
        replaced).
    window : (W,) int array or None
        The nodes used at some step.
    earliest, latest : (W,) int arrays or None
        Node ``window[i]`` is kept at steps ``earliest[i] <= t <= latest[i]``.

    Raises
    ------
    ValueError
        If ``dense`` has the wrong shape, or neither ``dense`` nor all three of
        ``window``, ``earliest`` and ``latest`` are given.

    Examples
    --------
    >>> from dpcopt.graph import grid_graph
    >>> from dpcopt.scenario import GridMap
    >>> g = grid_graph(GridMap.empty(3, 1), moves=4)
    >>> teg = TimeExpandedGraph(g, 2, 0, 2, [[1, 0, 0], [0, 1, 0], [0, 0, 1]])
    >>> teg.window.tolist(), teg.earliest.tolist(), teg.latest.tolist(), teg.num_edges
    ([0, 1, 2], [0, 1, 2], [0, 1, 2], 2)
    """

    graph: GridGraph
    horizon: int
    start: int
    goal: int
    dense: InitVar[np.ndarray | None] = None
    window: np.ndarray | None = None
    earliest: np.ndarray | None = None
    latest: np.ndarray | None = None

    def __post_init__(self, dense: np.ndarray | None) -> None:
        object.__setattr__(self, "_dense", None)
        if dense is not None:
            dense = np.asarray(dense, dtype=bool)
            if dense.shape != (self.horizon + 1, self.graph.num_nodes):
                raise ValueError(
                    f"reach: expected shape {(self.horizon + 1, self.graph.num_nodes)},"
                    f" got {dense.shape}"
                )
            used = dense.any(axis=0)
            window = np.flatnonzero(used)
            cols = dense[:, window]
            earliest = np.argmax(cols, axis=0)
            latest = self.horizon - np.argmax(cols[::-1], axis=0)
            object.__setattr__(self, "_dense", _readonly(dense))
            object.__setattr__(self, "window", _readonly(window))
            object.__setattr__(self, "earliest", _readonly(earliest.astype(np.int32)))
            object.__setattr__(self, "latest", _readonly(latest.astype(np.int32)))
        elif self.window is None or self.earliest is None or self.latest is None:
            raise ValueError("expected a dense reach table or window, earliest and latest")

    def __repr__(self) -> str:
        cells = self.graph.cells
        return (
            f"TimeExpandedGraph(horizon={self.horizon}, start={tuple(cells[self.start].tolist())}, "
            f"goal={tuple(cells[self.goal].tolist())}, nodes={self.num_nodes})"
        )

    @property
    def is_empty(self) -> bool:
        """True when no path reaches the goal within the horizon."""
        if self._dense is not None:
            return not bool(self._dense[0, self.start])
        return len(self.window) == 0

    def _active(self, t: int) -> np.ndarray:
        return (self.earliest <= t) & (t <= self.latest)

    def layer(self, t: int) -> np.ndarray:
        """Nodes kept at step ``t``.

        Parameters
        ----------
        t : int
            A step in ``0..horizon``.

        Returns
        -------
        int array
            Node ids, ascending.

        Examples
        --------
        >>> from dpcopt.graph import grid_graph, time_expanded_graph
        >>> from dpcopt.scenario import GridMap
        >>> teg = time_expanded_graph(grid_graph(GridMap.empty(3, 1), 4), (0, 0), (2, 0), 3)
        >>> teg.layer(1).tolist()
        [0, 1]
        """
        if self._dense is not None:
            return np.flatnonzero(self._dense[t])
        return self.window[self._active(t)]

    def mask(self, t: int) -> np.ndarray:
        """``(N,)`` bool: the nodes kept at step ``t``.

        Parameters
        ----------
        t : int
            A step in ``0..horizon``.

        Returns
        -------
        (N,) bool array
            True at the nodes of :meth:`layer`.

        Examples
        --------
        >>> from dpcopt.graph import grid_graph, time_expanded_graph
        >>> from dpcopt.scenario import GridMap
        >>> teg = time_expanded_graph(grid_graph(GridMap.empty(3, 1), 4), (0, 0), (2, 0), 3)
        >>> teg.mask(1).tolist()
        [True, True, False]
        """
        if self._dense is not None:
            return self._dense[t]
        out = np.zeros(self.graph.num_nodes, dtype=bool)
        out[self.layer(t)] = True
        return out

    def masks(self, stop: int):
        """:meth:`mask` of every step ``1..stop``, in order, each from the one before.

        A DP visits the steps in order; updating one mask by the nodes that
        enter and leave the window costs the changes only, where :meth:`mask`
        scans the whole window at every step.

        Parameters
        ----------
        stop : int
            The last step, at most ``horizon``.

        Yields
        ------
        (N,) bool array
            ``mask(t)`` for ``t = 1, ..., stop``; for a windowed graph the same
            buffer each time (read it before taking the next).

        Examples
        --------
        >>> from dpcopt.graph import grid_graph, time_expanded_graph
        >>> from dpcopt.scenario import GridMap
        >>> teg = time_expanded_graph(grid_graph(GridMap.empty(3, 1), 4), (0, 0), (2, 0), 3)
        >>> [m.tolist() for m in teg.masks(3)] == [teg.mask(t).tolist() for t in (1, 2, 3)]
        True
        """
        if self._dense is not None:
            for t in range(1, stop + 1):
                yield self._dense[t]
            return
        enter = np.argsort(self.earliest, kind="stable")
        leave = np.argsort(self.latest, kind="stable")
        steps = np.arange(stop + 1)
        # per step: the window nodes entered (earliest <= t) and left (latest < t) so far
        entered = np.searchsorted(self.earliest[enter], steps, side="right").tolist()
        left = np.searchsorted(self.latest[leave], steps, side="left").tolist()
        enter, leave = self.window[enter], self.window[leave]
        out = np.zeros(self.graph.num_nodes, dtype=bool)
        out[enter[: entered[0]]] = True
        out[leave[: left[0]]] = False
        for t in range(1, stop + 1):
            out[enter[entered[t - 1] : entered[t]]] = True
            out[leave[left[t - 1] : left[t]]] = False
            yield out

    def first_step(self, v: int) -> int | None:
        """The first step at which node ``v`` is kept (``None`` if never), without :attr:`reach`.

        The dense table is ``(tau + 1) x N`` per agent: at hundreds of agents
        on a large map, building it only to read one column costs hundreds of MB.

        Parameters
        ----------
        v : int
            A node.

        Returns
        -------
        int or None
            ``min t`` with ``reach[t, v]``; ``None`` when ``v`` is never kept.

        Examples
        --------
        >>> from dpcopt.graph import grid_graph, time_expanded_graph
        >>> from dpcopt.scenario import GridMap
        >>> teg = time_expanded_graph(grid_graph(GridMap.empty(3, 1), 4), (0, 0), (2, 0), 3)
        >>> teg.first_step(teg.goal), teg.first_step(teg.start)
        (2, 0)
        """
        if self._dense is not None:
            column = self._dense[:, v]
            return int(np.argmax(column)) if column.any() else None
        i = int(np.searchsorted(self.window, v))
        if i == len(self.window) or self.window[i] != v:
            return None
        return int(self.earliest[i])

    @property
    def reach(self) -> np.ndarray:
        """The dense ``(tau + 1, N)`` table ``reach[t, v]`` (built once, on first use)."""
        if self._dense is None:
            t = np.arange(self.horizon + 1)[:, None]
            dense = np.zeros((self.horizon + 1, self.graph.num_nodes), dtype=bool)
            dense[:, self.window] = (self.earliest[None, :] <= t) & (t <= self.latest[None, :])
            object.__setattr__(self, "_dense", _readonly(dense))
        return self._dense

    def edges(self, t: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Edges from step ``t`` to ``t + 1``: arrays ``(src, dst, move)``.

        Parameters
        ----------
        t : int
            A step in ``0..horizon - 1``.

        Returns
        -------
        src, dst, move : int arrays of equal length
            Edge ``i`` goes from node ``src[i]`` at ``t`` to ``dst[i]`` at
            ``t + 1`` by move index ``move[i]`` (0 is the wait).

        Examples
        --------
        >>> from dpcopt.graph import grid_graph, time_expanded_graph
        >>> from dpcopt.scenario import GridMap
        >>> teg = time_expanded_graph(grid_graph(GridMap.empty(3, 1), 4), (0, 0), (2, 0), 3)
        >>> [a.tolist() for a in teg.edges(1)]
        [[0, 1, 1], [1, 1, 2], [1, 0, 1]]
        """
        src = self.layer(t)
        nb = self.graph.neighbors[src]
        ok = nb >= 0
        ok[ok] = self.mask(t + 1)[nb[ok]]
        i, m = np.nonzero(ok)
        return src[i], nb[i, m], m

    @property
    def num_nodes(self) -> int:
        if self._dense is not None:
            return int(self._dense.sum())
        return int(np.maximum(0, self.latest.astype(np.int64) - self.earliest + 1).sum())

    @property
    def num_edges(self) -> int:
        return sum(len(self.edges(t)[0]) for t in range(self.horizon))

    def to_networkx(self):
        """A :class:`networkx.DiGraph` with nodes ``((x, y), t)`` and edge ``length``.

        Returns
        -------
        networkx.DiGraph
            Edges from step ``t`` to ``t + 1``; ``length`` is the move's
            Euclidean length (0 for a wait).

        Examples
        --------
        >>> from dpcopt.graph import grid_graph, time_expanded_graph
        >>> from dpcopt.scenario import GridMap
        >>> teg = time_expanded_graph(grid_graph(GridMap.empty(3, 1), 4), (0, 0), (2, 0), 2)
        >>> sorted(teg.to_networkx().edges(data="length"))
        [(((0, 0), 0), ((1, 0), 1), 1.0), (((1, 0), 1), ((2, 0), 2), 1.0)]
        """
        import networkx as nx

        g = nx.DiGraph()
        cells = [tuple(c) for c in self.graph.cells.tolist()]
        for t in range(self.horizon + 1):
            for v in self.layer(t).tolist():
                g.add_node((cells[v], t))
        for t in range(self.horizon):
            src, dst, m = self.edges(t)
            for a, b, mm in zip(src.tolist(), dst.tolist(), m.tolist()):
                g.add_edge(
                    (cells[a], t), (cells[b], t + 1), length=float(self.graph.step_length[mm])
                )
        return g
