"""Exact cheapest paths through one agent's time-expanded graph.

The kernel is a forward dynamic programme over the time layers, vectorised
with numpy over the nodes and moves of each layer (one Python iteration per
step, none per node). It prices a path as

    move cost  +  node_penalty[t, v]  +  edge_penalty[t, v, m]

where ``edge_penalty[t, v, m]`` is paid by the move ``m`` that *arrives* at
node ``v`` at step ``t + 1`` (from ``graph.predecessors[v, m]`` at ``t``).
DPC's best response (eq. 24) passes its penalties here; the ``independent``
method passes none.

The time rule is the MAPF sum of costs: every step costs 1 until the agent's
last arrival at its goal. The kernel keeps a second state "done" (at the goal
for good) whose waits are free, so a wait at the goal before a later departure
is charged, as the contract requires.
"""

from __future__ import annotations

import threading
import weakref
from dataclasses import dataclass

import numpy as np

from dpcopt.deadline import Deadline
from dpcopt.graph import GridGraph, TimeExpandedGraph

__all__ = ["PathSearch", "ScaledEdges", "cheapest_path"]


@dataclass(frozen=True)
class PathSearch:
    """A cheapest path: ``nodes[t]`` for ``t = 0..tau`` and its priced cost.

    Attributes
    ----------
    nodes : (tau + 1,) int array
        Node ids of the :class:`GridGraph` per step (empty when none was found).
    cost : float
        The path's price (move costs plus penalties); ``inf`` when none was found.

    Examples
    --------
    >>> PathSearch(np.array([0, 1]), 1.0).found, PathSearch(np.empty(0, int), float("inf")).found
    (True, False)
    """

    nodes: np.ndarray
    cost: float

    @property
    def found(self) -> bool:
        return bool(np.isfinite(self.cost))


class ScaledEdges:
    """Edge prices ``scale * base + sparse`` in the ``(tau, M, N)`` layout, never materialised.

    ``base`` is shared (a team's table of hinges, :class:`dpcopt.dpc.table.SeparationTable`);
    ``index`` and ``value`` are flat positions into ``(tau, M, N)`` and the
    amounts added there (an agent's own hinges removed, its per-pair weights).
    The kernel scales one layer at a time, so a best response reads the table
    once instead of copying it.

    Parameters
    ----------
    base : (tau, M, N) float array
        The shared prices, not copied; entry ``[t, m, v]`` is for the move ``m``
        arriving at node ``v`` at step ``t + 1``.
    scale : float
        The factor on ``base``.
    index : int array
        Flat positions into ``(tau, M, N)`` (``t * M * N + m * N + v``), in any
        order; repeats add up.
    value : float array
        The amounts added at ``index`` (same length).

    Examples
    --------
    >>> base = np.ones((2, 1, 3))
    >>> e = ScaledEdges(base, 2.0, index=np.array([4, 1, 4]), value=np.array([10.0, 5.0, 1.0]))
    >>> e.layer(0).tolist(), e.layer(1).tolist()
    ([[2.0, 7.0, 2.0]], [[2.0, 13.0, 2.0]])
    """

    def __init__(self, base: np.ndarray, scale: float, index: np.ndarray, value: np.ndarray):
        self.base, self.scale = base, float(scale)
        tau, m, n = base.shape
        self.layer_size = m * n
        order = np.argsort(index, kind="stable")
        self.index, self.value = np.asarray(index)[order], np.asarray(value, dtype=float)[order]
        self.bounds = np.searchsorted(self.index, np.arange(tau + 1) * self.layer_size)
        self._buffer = np.empty((m, n))

    def layer(self, t: int) -> np.ndarray:
        """``(M, N)`` prices of layer ``t`` (a reused buffer: consume before the next call).

        Parameters
        ----------
        t : int
            A step in ``0..tau - 1``: the moves from ``t`` to ``t + 1``.

        Returns
        -------
        (M, N) float array
            ``scale * base[t]`` plus the sparse amounts of that layer; the same
            buffer on every call, overwritten by the next.

        Examples
        --------
        >>> e = ScaledEdges(np.ones((1, 2, 2)), 0.5, index=np.array([3]), value=np.array([1.0]))
        >>> e.layer(0).tolist()
        [[0.5, 0.5], [0.5, 1.5]]
        """
        out = np.multiply(self.base[t], self.scale, out=self._buffer)
        a, b = self.bounds[t], self.bounds[t + 1]
        if b > a:
            np.add.at(out.reshape(-1), self.index[a:b] - t * self.layer_size, self.value[a:b])
        return out

    def column(self, t: int, v: int) -> np.ndarray:
        """``(M,)`` prices of the moves arriving at node ``v`` at step ``t + 1``.

        Parameters
        ----------
        t : int
            A step in ``0..tau - 1``.
        v : int
            A node.

        Returns
        -------
        (M,) float array
            Column ``v`` of :meth:`layer` ``(t)``, computed alone (a new array).

        Examples
        --------
        >>> e = ScaledEdges(np.ones((1, 2, 2)), 0.5, index=np.array([3]), value=np.array([1.0]))
        >>> e.column(0, 1).tolist(), e.column(0, 0).tolist()
        ([0.5, 1.5], [0.5, 0.5])
        """
        out = self.scale * self.base[t, :, v]
        a, b = self.bounds[t], self.bounds[t + 1]
        local = self.index[a:b] - t * self.layer_size
        hit = local % self.base.shape[2] == v
        if hit.any():
            np.add.at(out, local[hit] // self.base.shape[2], self.value[a:b][hit])
        return out


def cheapest_path(
    teg: TimeExpandedGraph,
    cost_rule: str,
    *,
    node_penalty: np.ndarray | None = None,
    edge_penalty: np.ndarray | ScaledEdges | None = None,
    moves_first: bool = False,
    arrive_by: int | None = None,
    deadline: Deadline | None = None,
) -> PathSearch:
    """The exact minimum-price path from start to goal in ``teg``.

    Parameters
    ----------
    teg : TimeExpandedGraph
        The agent's pruned graph: start, goal, horizon ``tau`` and kept nodes.
    cost_rule : {"distance", "time"}
        Move costs (:meth:`GridGraph.move_cost`); ``time`` also keeps the
        "done" state whose waits at the goal are free.
    node_penalty : (tau + 1, N) array, optional
        Added when the path is at node ``v`` at step ``t``.
    edge_penalty : (tau, N, M) array, optional
        Added for the move ``m`` arriving at ``v`` at step ``t + 1``.
    moves_first : bool
        ``edge_penalty`` is laid out ``(tau, M, N)`` instead (the kernel's own
        layout: no transposed copy); a :class:`ScaledEdges` always is.
    arrive_by : int, optional
        The agent's own horizon: from this step on the path stays at the goal
        (its penalties still paid). The DP then spans ``arrive_by`` full layers
        and a single node beyond, so a short agent in a long team horizon is
        cheap; ``None`` is the team's horizon.
    deadline : Deadline, optional
        Checked at every step; raises :class:`~dpcopt.deadline.TimeLimitReached`.

    Returns
    -------
    PathSearch
        ``cost`` is ``inf`` (and ``nodes`` empty) when no path exists.

    Examples
    --------
    >>> from dpcopt.graph import grid_graph, time_expanded_graph
    >>> from dpcopt.scenario import GridMap
    >>> g = grid_graph(GridMap.from_rows(["...", "...", "..."]), moves=8)
    >>> teg = time_expanded_graph(g, (0, 0), (2, 2), horizon=3)
    >>> r = cheapest_path(teg, "distance")
    >>> round(r.cost, 6), g.cells[r.nodes].tolist()[-1]
    (2.828427, [2, 2])
    >>> cheapest_path(teg, "time").cost
    2.0
    """
    graph = teg.graph
    tau = teg.horizon
    n = graph.num_nodes
    if teg.is_empty:
        return PathSearch(np.empty(0, dtype=np.int64), float("inf"))
    step = graph.move_cost(cost_rule)[:, None]
    timed = cost_rule == "time"
    pred_t = _sentinel_predecessors(graph)
    edge_t = None
    scaled = edge_penalty if isinstance(edge_penalty, ScaledEdges) else None
    if scaled is not None:
        edge_penalty = None
    elif edge_penalty is not None and moves_first:
        edge_t = edge_penalty
    elif edge_penalty is not None:
        # (T, M, N): each layer's moves as contiguous rows, so the minimum over moves
        # is a reduction over a few long rows (several times faster than over short ones).
        edge_t = np.ascontiguousarray(np.transpose(edge_penalty, (0, 2, 1)))
    # vals[t, v]: the cheapest price of reaching v at step t; column n is a sentinel
    # "no node" with infinite value, so -1 predecessors need no masks.
    a = tau if arrive_by is None else max(0, min(tau, int(arrive_by)))
    # Reused buffers (no page faults on a fresh array per call, measured 10-20 % of a DP at
    # hundreds of agents): every row after the first is fully written by the reduction below.
    vals, cand, dropped = _buffers(a + 1, n + 1, graph.num_moves)
    vals[0] = np.inf
    vals[:, n] = np.inf
    vals[0, teg.start] = 0.0 if node_penalty is None else node_penalty[0, teg.start]
    goal = teg.goal
    done = vals[0, goal] if (timed and teg.start == goal) else np.inf
    stayed_done = np.zeros(tau, dtype=bool)
    masks = teg.masks(a)
    for t in range(a):
        if deadline is not None:
            deadline.check("the path search")
        np.take(vals[t], pred_t, out=cand, mode="clip")  # in range: clip only skips a buffer
        cand += step
        if edge_t is not None:
            cand += edge_t[t]
        elif scaled is not None:
            layer = scaled.layer(t)
            cand += layer
        best = vals[t + 1, :n]
        np.minimum.reduce(cand, axis=0, out=best)
        # one layer's mask at a time: the pruned graph keeps windows, not a dense table
        np.copyto(best, np.inf, where=np.logical_not(next(masks), out=dropped))
        if node_penalty is not None:
            best += node_penalty[t + 1]
        if timed:
            stay = done
            if edge_t is not None:
                stay += edge_t[t, 0, goal]
            elif scaled is not None:
                stay += layer[0, goal]
            if node_penalty is not None:
                stay += node_penalty[t + 1, goal]
            if stay <= best[goal]:
                done, stayed_done[t] = stay, True
            else:
                done = best[goal]
    # Past the agent's own horizon: waits at the goal only (free moves, paid penalties).
    total = done if timed else vals[a, goal]
    for t in range(a, tau):
        total += 0.0 if timed else step[0, 0]
        if edge_t is not None:
            total += edge_t[t, 0, goal]
        elif scaled is not None:
            total += scaled.column(t, goal)[0]
        if node_penalty is not None:
            total += node_penalty[t + 1, goal]
        stayed_done[t] = True
    if not np.isfinite(total):
        return PathSearch(np.empty(0, dtype=np.int64), float("inf"))
    # Backtrack: recompute the few candidates of the path's own nodes (the first
    # cheapest move, as an argmin over every layer would pick).
    nodes = np.empty(tau + 1, dtype=np.int64)
    nodes[a:] = goal
    v, in_done = goal, timed
    for t in range(a - 1, -1, -1):
        if in_done and stayed_done[t]:
            nodes[t] = goal
            continue
        in_done = False
        c = vals[t][pred_t[:, v]] + step[:, 0]
        if edge_t is not None:
            c += edge_t[t, :, v]
        elif scaled is not None:
            c += scaled.column(t, v)
        v = int(graph.predecessors[v, int(np.argmin(c))])
        nodes[t] = v
    return PathSearch(nodes, float(total))


_PREDECESSORS: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()
_LOCAL = threading.local()


def _buffers(rows: int, cols: int, moves: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """This thread's ``(rows, cols)`` values, ``(moves, cols - 1)`` candidates and a mask (uninitialised)."""
    held = getattr(_LOCAL, "held", None)
    if held is None or held[0].size < rows * cols or held[1].shape != (moves, cols - 1):
        size = max(rows * cols, 0 if held is None else held[0].size)
        held = (np.empty(size), np.empty((moves, cols - 1)), np.empty(cols - 1, dtype=bool))
        _LOCAL.held = held
    return held[0][: rows * cols].reshape(rows, cols), held[1], held[2]


def _sentinel_predecessors(graph: GridGraph) -> np.ndarray:
    """``(M, N)`` predecessors with ``-1`` replaced by the sentinel ``N`` (cached per graph)."""
    hit = _PREDECESSORS.get(graph)
    if hit is None:
        pred = graph.predecessors
        hit = np.ascontiguousarray(np.where(pred >= 0, pred, graph.num_nodes).T)
        _PREDECESSORS[graph] = hit
    return hit
