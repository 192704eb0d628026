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

import numpy as np

from dpcopt.deadline import Deadline
from dpcopt.gridgraph import (
    _GRAPH_CACHE,  # noqa: F401 - benchmarks/bench_foundation.py clears it
    MOVE_OFFSETS,
    SCIPY_NODES,
    GridGraph,
    _readonly,
    breadth_first_hops,
    grid_graph,
)
from dpcopt.scenario import Cell, Scenario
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
    "SCIPY_NODES",
]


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
    """The pruned time-expanded graph of one agent (``deadline`` checked while building).

    Parameters
    ----------
    graph : GridGraph
        The map's graph (:func:`grid_graph`).
    start, goal : (int, int)
        The agent's cells ``(x, y)``; both must be free.
    horizon : int
        ``tau``: the graph spans steps ``0..horizon``.
    deadline : Deadline or None
        Checked between the levels of the fewest-moves searches (see
        :meth:`GridGraph.hops_from`).

    Returns
    -------
    TimeExpandedGraph
        Node ``(v, t)`` kept where ``hops(start, v) <= t`` and
        ``hops(v, goal) <= horizon - t``; empty (``is_empty``) when the goal is
        not reachable within ``horizon`` moves.

    Raises
    ------
    ValueError
        If ``start`` or ``goal`` is not a free cell.
    TimeLimitReached
        If ``deadline`` expires.

    Examples
    --------
    >>> from dpcopt.scenario import GridMap
    >>> g = grid_graph(GridMap.empty(3, 1), moves=4)
    >>> teg = time_expanded_graph(g, (0, 0), (2, 0), horizon=3)
    >>> [teg.layer(t).tolist() for t in range(4)]
    [[0], [0, 1], [1, 2], [2]]
    >>> time_expanded_graph(g, (0, 0), (2, 0), horizon=1).is_empty
    True
    """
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

    Parameters
    ----------
    scenario : Scenario
        The problem; its horizon is ignored.
    deadline : Deadline or None
        Checked during the fewest-moves searches on large maps.

    Returns
    -------
    (K,) float array, read-only
        Entry ``k`` for agent ``k``, in scenario order.

    Raises
    ------
    TimeLimitReached
        If ``deadline`` expires.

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
    """The fewest steps in which every agent alone can reach its goal (``inf`` if one cannot).

    Parameters
    ----------
    scenario : Scenario
        The problem; its horizon is ignored.

    Returns
    -------
    float
        The largest entry of :func:`agent_moves`: no horizon below it admits a
        plan.

    Examples
    --------
    >>> from dpcopt.scenario import Agent, GridMap, Scenario
    >>> s = Scenario(grid=GridMap.empty(5, 2), agents=(Agent("a", (0, 0), (4, 0)),
    ...     Agent("b", (0, 1), (1, 1))))
    >>> minimum_horizon(s)
    4.0
    """
    _, _, goals, hs, _ = _agent_hops(scenario)
    return float(hs[np.arange(len(goals)), goals].max())


def default_horizon(scenario: Scenario, *, deadline: Deadline | None = None) -> int:
    """The scenario's horizon, or ``H0 + max(2, ceil(H0 / 4))`` (see the module docstring).

    Parameters
    ----------
    scenario : Scenario
        The problem; a set ``horizon`` is returned as is.
    deadline : Deadline or None
        Checked during the fewest-moves searches on large maps.

    Returns
    -------
    int
        ``H0`` is the largest finite :func:`agent_moves` (0 if no agent can
        reach its goal): agents that cannot are left out, not ``inf``.

    Raises
    ------
    TimeLimitReached
        If ``deadline`` expires.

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

    Parameters
    ----------
    scenario : Scenario
        The problem.
    horizon : int or None
        ``tau``; ``None`` uses :func:`default_horizon` (the scenario's own
        horizon when it sets one).
    deadline : Deadline or None
        Checked between agents and during the searches.

    Returns
    -------
    tuple of TimeExpandedGraph
        One per agent, in scenario order, all sharing one :class:`GridGraph`.

    Raises
    ------
    TimeLimitReached
        ``deadline`` ran out while the graphs were being built.

    Examples
    --------
    >>> from dpcopt.scenario import Agent, GridMap, Scenario
    >>> s = Scenario(grid=GridMap.empty(3, 2), agents=(Agent("a", (0, 0), (2, 0)),
    ...     Agent("b", (0, 1), (0, 1))), moves=4)
    >>> [teg.horizon for teg in time_expanded_graphs(s)], time_expanded_graphs(s, 2)[0].num_nodes
    ([4, 4], 3)
    """
    tau = default_horizon(scenario, deadline=deadline) if horizon is None else int(horizon)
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

    Parameters
    ----------
    scenario : Scenario
        The problem; its ``cost`` rule picks the metric, its horizon is ignored.

    Returns
    -------
    (K,) float array
        Entry ``k`` for agent ``k``, in scenario order.

    Examples
    --------
    >>> from dpcopt.scenario import Agent, GridMap, Scenario
    >>> s = Scenario(grid=GridMap.empty(3, 3), agents=(Agent("a", (0, 0), (2, 2)),))
    >>> shortest_path_costs(s).round(3).tolist()
    [2.828]
    >>> shortest_path_costs(Scenario(grid=s.grid, agents=s.agents, cost="time")).tolist()
    [2.0]
    """
    graph = grid_graph(scenario.grid, scenario.moves)
    starts = graph.nodes(scenario.starts)
    goals = graph.nodes(scenario.goals)
    if scenario.cost == "distance":
        d = graph.lengths_from(starts)
    else:
        d = graph.hops_from(starts)
    return d[np.arange(len(starts)), goals]
