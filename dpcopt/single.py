"""Single-agent facts every method starts from: each agent's own cheapest path.

Model layer: pure functions of a scenario and its time-expanded graphs, used
by the ``independent`` method, DPC and the formulations alike (a method never
imports another method for them).
"""

from __future__ import annotations

import numpy as np

from dpcopt.deadline import Deadline
from dpcopt.graph import TimeExpandedGraph, grid_graph
from dpcopt.paths import cheapest_path
from dpcopt.scenario import Scenario

__all__ = ["independent_paths", "infeasibility_reason"]


def infeasibility_reason(scenario: Scenario, tegs: tuple[TimeExpandedGraph, ...]) -> str | None:
    """Why some agent has no path at this horizon, in words; ``None`` if all have one.

    Parameters
    ----------
    scenario : Scenario
        The scenario whose agents the graphs belong to (for names, grid and moves).
    tegs : tuple of TimeExpandedGraph
        One pruned time-expanded graph per agent, in ``scenario.agents`` order
        (:func:`dpcopt.graph.time_expanded_graphs`).

    Returns
    -------
    str or None
        For the first agent whose graph is empty: that its goal is unreachable,
        or the fewest steps it needs; ``None`` when every agent has a path.

    Examples
    --------
    >>> from dpcopt.graph import time_expanded_graphs
    >>> from dpcopt.scenario import Agent, GridMap, Scenario
    >>> s = Scenario(grid=GridMap.empty(5, 1), agents=(Agent("a", (0, 0), (4, 0)),))
    >>> infeasibility_reason(s, time_expanded_graphs(s, 4)) is None
    True
    >>> infeasibility_reason(s, time_expanded_graphs(s, 3))
    "horizon 3 is too short: agent 'a' needs at least 4 steps"
    """
    graph = grid_graph(scenario.grid, scenario.moves)
    for k, teg in enumerate(tegs):
        if not teg.is_empty:
            continue
        name = scenario.agents[k].name
        hops = graph.hops_from(np.array([teg.start]))[0, teg.goal]
        if not np.isfinite(hops):
            return f"the goal of agent {name!r} is unreachable from its start"
        return (
            f"horizon {teg.horizon} is too short: agent {name!r} needs at least {int(hops)} steps"
        )
    return None


def independent_paths(
    scenario: Scenario,
    tegs: tuple[TimeExpandedGraph, ...],
    *,
    deadline: Deadline | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Each agent's cheapest cells ``(K, tau + 1, 2)`` and costs ``(K,)`` on its own graph.

    Every agent is planned alone, ignoring separation and communication, under
    ``scenario.cost``.

    Parameters
    ----------
    scenario : Scenario
        Supplies the cost rule (``distance`` or ``time``).
    tegs : tuple of TimeExpandedGraph
        One non-empty pruned time-expanded graph per agent, all at the same
        horizon ``tau`` (check :func:`infeasibility_reason` first).
    deadline : Deadline, optional
        Checked at every step of every search.

    Returns
    -------
    paths : ndarray of int, shape (K, tau + 1, 2)
        Cell ``(x, y)`` of agent ``k`` at step ``t``.
    costs : ndarray of float, shape (K,)
        Each agent's own path cost.

    Raises
    ------
    TimeLimitReached
        ``deadline`` ran out.

    Examples
    --------
    >>> from dpcopt.graph import time_expanded_graphs
    >>> from dpcopt.scenario import Agent, GridMap, Scenario
    >>> s = Scenario(grid=GridMap.empty(3, 1), agents=(Agent("a", (0, 0), (2, 0)),))
    >>> paths, costs = independent_paths(s, time_expanded_graphs(s, 3))
    >>> paths.shape, costs.tolist()
    ((1, 4, 2), [2.0])
    >>> paths[0, -1].tolist()
    [2, 0]
    """
    graph = tegs[0].graph
    searches = [cheapest_path(teg, scenario.cost, deadline=deadline) for teg in tegs]
    paths = np.stack([graph.cells[s.nodes] for s in searches])
    return paths, np.array([s.cost for s in searches])
