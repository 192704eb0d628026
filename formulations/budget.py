"""Cost-bounded time-expanded graphs: keep only what a plan within a budget can use.

Every agent ``k`` costs at least ``L_k``, its cheapest cost alone at this
horizon. A plan of total cost ``<= B = sum_l L_l + slack`` therefore has
``cost_k <= cap_k = L_k + slack`` for every ``k``, and it can only use nodes
and moves through which agent ``k`` has a path of cost ``<= cap_k``:

- ``distance``: a node ``v`` with ``len(s, v) + len(v, g) <= cap`` and a move
  ``u -> v`` with ``len(s, u) + |u v| + len(v, g) <= cap``;
- ``time``: a node ``(v, t)`` with ``t + hops(v, g) <= cap`` (the agent
  arrives at its goal for good no earlier than that).

The restricted model holds *every* plan of cost ``<= B``, so its optimum
``z`` is the global optimum when ``z <= B``; otherwise (or when it is
infeasible) no plan costs ``<= B``, a proved lower bound. This is the
``budget`` strategy of :func:`formulations.milp.solve_milp`: the graphs are a
small fraction of the horizon-pruned ones whenever the optimum is close to
the independent bound, as it is on MAPF benchmarks.

Examples
--------
>>> from dpcopt.scenario import Agent, GridMap, Scenario
>>> from dpcopt.graph import time_expanded_graphs
>>> s = Scenario(grid=GridMap.empty(5, 5), agents=(Agent("a", (0, 0), (4, 0)),), horizon=6)
>>> tegs = time_expanded_graphs(s)
>>> cut = capped_graphs(s, tegs, np.array([4.0]))
>>> int(tegs[0].reach.sum()), int(cut.graphs[0].reach.sum())
(40, 15)
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from dpcopt.graph import TimeExpandedGraph
from dpcopt.scenario import Scenario

__all__ = ["CappedGraphs", "capped_graphs", "COST_TOLERANCE"]

COST_TOLERANCE = 1e-7


@dataclass(frozen=True)
class CappedGraphs:
    """Restricted graphs, a per-agent move filter, and whether the caps removed anything.

    ``move_ok[k]`` is ``None`` (keep every move) or an ``(N, M)`` bool array:
    move ``m`` from node ``u`` is allowed for agent ``k``.

    Attributes
    ----------
    graphs : tuple of TimeExpandedGraph
        One restricted graph per agent, same base graph and horizon as the input:
        its ``reach`` keeps only nodes on a start-to-end path of cost ``<= caps[k]``.
    move_ok : tuple of (numpy.ndarray or None)
        One entry per agent: ``None`` under the ``time`` rule, else an ``(N, M)`` bool
        array over base nodes and move slots (``graph.neighbors``).
    caps : numpy.ndarray
        The per-agent cost caps used, float array of shape ``(K,)``.
    binding : bool
        Whether the caps removed any node or move from the input graphs.

    Examples
    --------
    >>> from dpcopt.scenario import Agent, GridMap, Scenario
    >>> from dpcopt.graph import time_expanded_graphs
    >>> s = Scenario(grid=GridMap.empty(5, 5), agents=(Agent("a", (0, 0), (4, 0)),), horizon=6)
    >>> cut = capped_graphs(s, time_expanded_graphs(s), np.array([4.0]))
    >>> cut.binding, cut.move_ok[0].shape, cut.caps.tolist()
    (True, (25, 9), [4.0])
    """

    graphs: tuple[TimeExpandedGraph, ...]
    move_ok: tuple[np.ndarray | None, ...]
    caps: np.ndarray
    binding: bool


def _trim(reach: np.ndarray, teg: TimeExpandedGraph, sink_at_goal: bool) -> np.ndarray:
    """Drop nodes not on a start-to-end path inside ``reach`` (forward, then backward)."""
    graph = teg.graph
    n = graph.num_nodes
    pred = np.where(graph.predecessors >= 0, graph.predecessors, n)
    succ = np.where(graph.neighbors >= 0, graph.neighbors, n)
    tau = teg.horizon
    fwd = np.zeros_like(reach)
    fwd[0, teg.start] = reach[0, teg.start]
    for t in range(tau):
        prev = np.append(fwd[t], False)
        fwd[t + 1] = reach[t + 1] & prev[pred].any(axis=1)
    out = np.zeros_like(reach)
    out[tau] = fwd[tau]
    for t in range(tau - 1, -1, -1):
        nxt = np.append(out[t + 1], False)
        out[t] = fwd[t] & nxt[succ].any(axis=1)
        if sink_at_goal:  # under the time rule the flow may end at the goal at any step
            out[t, teg.goal] |= fwd[t, teg.goal]
    return out


def capped_graphs(
    scenario: Scenario, tegs: tuple[TimeExpandedGraph, ...], caps: np.ndarray
) -> CappedGraphs:
    """Each agent's graph restricted to paths of cost ``<= caps[k]``.

    Parameters
    ----------
    scenario : Scenario
        The scenario; only its cost rule (``scenario.cost``) is read.
    tegs : tuple of TimeExpandedGraph
        One time-expanded graph per agent, sharing one base graph and horizon
        (as :func:`dpcopt.graph.time_expanded_graphs` builds them).
    caps : numpy.ndarray
        Per-agent cost caps, shape ``(K,)``, in the scenario's cost units; a tolerance of
        :data:`COST_TOLERANCE` is added.

    Returns
    -------
    CappedGraphs
        The restricted graphs, the move filters and whether anything was cut. An agent
        with no path within its cap gets an empty ``reach``.

    Examples
    --------
    An agent going 4 cells right in 6 steps, capped at the straight-line cost 4, keeps only
    the 15 (time, cell) nodes of its straight paths (two of the six steps are waits):

    >>> from dpcopt.scenario import Agent, GridMap, Scenario
    >>> from dpcopt.graph import time_expanded_graphs
    >>> s = Scenario(grid=GridMap.empty(5, 5), agents=(Agent("a", (0, 0), (4, 0)),), horizon=6)
    >>> tegs = time_expanded_graphs(s)
    >>> cut = capped_graphs(s, tegs, np.array([4.0]))
    >>> int(tegs[0].reach.sum()), int(cut.graphs[0].reach.sum())
    (40, 15)
    """
    caps = np.asarray(caps, dtype=float)
    graph = tegs[0].graph
    out, filters, binding = [], [], False
    for k, teg in enumerate(tegs):
        cap = caps[k] + COST_TOLERANCE
        tau = teg.horizon
        if scenario.cost == "distance":
            ends = graph.lengths_from(np.array([teg.start, teg.goal]))
            via = ends[0] + ends[1]
            reach = teg.reach & (via <= cap)[None, :]
            nb = graph.neighbors
            safe = np.where(nb >= 0, nb, 0)
            ok = (nb >= 0) & (ends[0][:, None] + graph.step_length[None, :] + ends[1][safe] <= cap)
            move_ok = ok
            binding |= bool((~ok & (nb >= 0) & teg.reach.any(axis=0)[:, None]).any())
        else:
            hops = graph.hops_from(np.array([teg.goal]))[0]
            t = np.arange(tau + 1)[:, None]
            reach = teg.reach & (t + hops[None, :] <= cap)
            move_ok = None
        trimmed = _trim(reach, teg, sink_at_goal=scenario.cost == "time")
        binding |= bool((trimmed != teg.reach).any())
        out.append(TimeExpandedGraph(graph, tau, teg.start, teg.goal, trimmed))
        filters.append(move_ok)
    return CappedGraphs(tuple(out), tuple(filters), caps, binding)
