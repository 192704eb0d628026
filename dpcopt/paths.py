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

import weakref
from dataclasses import dataclass

import numpy as np

from dpcopt.graph import GridGraph, TimeExpandedGraph

__all__ = ["PathSearch", "cheapest_path"]


@dataclass(frozen=True)
class PathSearch:
    """A cheapest path: ``nodes[t]`` for ``t = 0..tau`` and its priced cost."""

    nodes: np.ndarray
    cost: float

    @property
    def found(self) -> bool:
        return bool(np.isfinite(self.cost))


def cheapest_path(
    teg: TimeExpandedGraph,
    cost_rule: str,
    *,
    node_penalty: np.ndarray | None = None,
    edge_penalty: np.ndarray | None = None,
) -> PathSearch:
    """The exact minimum-price path from start to goal in ``teg``.

    Parameters
    ----------
    teg : TimeExpandedGraph
    cost_rule : {"distance", "time"}
    node_penalty : (tau + 1, N) array, optional
        Added when the path is at node ``v`` at step ``t``.
    edge_penalty : (tau, N, M) array, optional
        Added for the move ``m`` arriving at ``v`` at step ``t + 1``.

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
    if edge_penalty is not None:
        # (T, M, N): each layer's moves as contiguous rows, so the minimum over moves
        # is a reduction over a few long rows (several times faster than over short ones).
        edge_t = np.ascontiguousarray(np.transpose(edge_penalty, (0, 2, 1)))
    # vals[t, v]: the cheapest price of reaching v at step t; column n is a sentinel
    # "no node" with infinite value, so -1 predecessors need no masks.
    vals = np.full((tau + 1, n + 1), np.inf)
    vals[0, teg.start] = 0.0 if node_penalty is None else node_penalty[0, teg.start]
    unreachable = ~teg.reach
    goal = teg.goal
    done = vals[0, goal] if (timed and teg.start == goal) else np.inf
    stayed_done = np.zeros(tau, dtype=bool)
    for t in range(tau):
        cand = vals[t][pred_t]
        cand += step
        if edge_t is not None:
            cand += edge_t[t]
        best = vals[t + 1, :n]
        np.minimum.reduce(cand, axis=0, out=best)
        np.copyto(best, np.inf, where=unreachable[t + 1])
        if node_penalty is not None:
            best += node_penalty[t + 1]
        if timed:
            stay = done
            if edge_penalty is not None:
                stay += edge_penalty[t, goal, 0]
            if node_penalty is not None:
                stay += node_penalty[t + 1, goal]
            if stay <= best[goal]:
                done, stayed_done[t] = stay, True
            else:
                done = best[goal]
    total = done if timed else vals[tau, goal]
    if not np.isfinite(total):
        return PathSearch(np.empty(0, dtype=np.int64), float("inf"))
    # Backtrack: recompute the few candidates of the path's own nodes (the first
    # cheapest move, as an argmin over every layer would pick).
    nodes = np.empty(tau + 1, dtype=np.int64)
    v, in_done = goal, timed
    nodes[tau] = v
    for t in range(tau - 1, -1, -1):
        if in_done and stayed_done[t]:
            nodes[t] = goal
            continue
        in_done = False
        c = vals[t][pred_t[:, v]] + step[:, 0]
        if edge_t is not None:
            c += edge_t[t, :, v]
        v = int(graph.predecessors[v, int(np.argmin(c))])
        nodes[t] = v
    return PathSearch(nodes, float(total))


_PREDECESSORS: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def _sentinel_predecessors(graph: GridGraph) -> np.ndarray:
    """``(M, N)`` predecessors with ``-1`` replaced by the sentinel ``N`` (cached per graph)."""
    hit = _PREDECESSORS.get(graph)
    if hit is None:
        pred = graph.predecessors
        hit = np.ascontiguousarray(np.where(pred >= 0, pred, graph.num_nodes).T)
        _PREDECESSORS[graph] = hit
    return hit
