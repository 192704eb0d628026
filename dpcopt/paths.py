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

from dataclasses import dataclass

import numpy as np

from dpcopt.deadline import Deadline
from dpcopt.graph import TimeExpandedGraph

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
    deadline: Deadline | None = None,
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
    step = graph.move_cost(cost_rule)
    timed = cost_rule == "time"
    # Index n is a sentinel "no node" with infinite value, so -1 predecessors need no masks.
    pred = np.where(graph.predecessors >= 0, graph.predecessors, n)
    val = np.full(n + 1, np.inf)
    val[teg.start] = 0.0 if node_penalty is None else node_penalty[0, teg.start]
    choice = np.empty((tau, n), dtype=np.int8)
    rows = np.arange(n)
    goal = teg.goal
    done = val[goal] if (timed and teg.start == goal) else np.inf
    stayed_done = np.zeros(tau, dtype=bool)
    for t in range(tau):
        if deadline is not None:
            deadline.check("the path search")
        cand = val[pred] + step
        if edge_penalty is not None:
            cand += edge_penalty[t]
        m = np.argmin(cand, axis=1)
        best = cand[rows, m]
        best[~teg.mask(t + 1)] = np.inf
        if node_penalty is not None:
            best += node_penalty[t + 1]
        choice[t] = m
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
        val[:n] = best
    total = done if timed else val[goal]
    if not np.isfinite(total):
        return PathSearch(np.empty(0, dtype=np.int64), float("inf"))
    nodes = np.empty(tau + 1, dtype=np.int64)
    v, in_done = goal, timed
    nodes[tau] = v
    for t in range(tau - 1, -1, -1):
        if in_done and stayed_done[t]:
            nodes[t] = goal
            continue
        in_done = False
        v = int(graph.predecessors[v, choice[t, v]])
        nodes[t] = v
    return PathSearch(nodes, float(total))
