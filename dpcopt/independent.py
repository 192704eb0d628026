"""The ``independent`` method: each agent's own cheapest path, ignoring the others.

Dropping every pairwise constraint is a relaxation, so the sum of these costs
bounds the optimum below at the same horizon, under both cost rules. When the
independent plan happens to satisfy the constraints it is ``optimal``.
"""

from __future__ import annotations

import numpy as np

from dpcopt.deadline import Deadline, TimeLimitReached
from dpcopt.graph import TimeExpandedGraph, default_horizon, grid_graph, time_expanded_graphs
from dpcopt.paths import cheapest_path
from dpcopt.result import Outcome
from dpcopt.scenario import Scenario

__all__ = ["solve_independent", "independent_paths", "infeasibility_reason"]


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
        ``deadline`` ran out between two agents.
    """
    graph = tegs[0].graph
    searches = []
    for teg in tegs:
        if deadline is not None:
            deadline.check("the independent paths")
        searches.append(cheapest_path(teg, scenario.cost, deadline=deadline))
    paths = np.stack([graph.cells[s.nodes] for s in searches])
    return paths, np.array([s.cost for s in searches])


def solve_independent(
    scenario: Scenario, *, time_limit: float | None = None, progress: bool = False
) -> Outcome:
    """Solve each agent alone on its pruned time-expanded graph.

    ``progress`` is accepted for uniformity; the method is a single pass of
    shortest paths. ``time_limit`` is checked while the graphs are built and
    between agents: when it runs out the outcome is ``unknown``.
    """
    deadline = Deadline(time_limit)
    try:
        horizon = default_horizon(scenario, deadline=deadline)
        tegs = time_expanded_graphs(scenario, horizon, deadline=deadline)
        reason = infeasibility_reason(scenario, tegs)
        if reason is not None:
            return Outcome("infeasible", horizon=horizon, message=reason)
        paths, costs = independent_paths(scenario, tegs, deadline=deadline)
    except TimeLimitReached as exc:
        return Outcome("unknown", horizon=scenario.horizon, message=str(exc))
    return Outcome(
        "optimal",
        paths=paths,
        lower_bound=float(costs.sum()),
        horizon=horizon,
        extra={"agent_costs": costs.tolist()},
        bound_source="independent",
    )
