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
    """Why some agent has no path at this horizon, in words; ``None`` if all have one."""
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

    Raises
    ------
    TimeLimitReached
        ``deadline`` ran out (checked at every step of every search).
    """
    graph = tegs[0].graph
    searches = [cheapest_path(teg, scenario.cost, deadline=deadline) for teg in tegs]
    paths = np.stack([graph.cells[s.nodes] for s in searches])
    return paths, np.array([s.cost for s in searches])
