"""The ``independent`` method: each agent's own cheapest path, ignoring the others.

Dropping every pairwise constraint is a relaxation, so the sum of these costs
bounds the optimum below at the same horizon, under both cost rules. When the
independent plan happens to satisfy the constraints it is ``optimal``.
"""

from __future__ import annotations

from dpcopt.deadline import Deadline, TimeLimitReached
from dpcopt.graph import default_horizon, time_expanded_graphs
from dpcopt.result import Outcome
from dpcopt.scenario import Scenario

# The two helpers live in the model layer (other methods use them); re-exported here.
from dpcopt.single import independent_paths, infeasibility_reason

__all__ = ["solve_independent", "independent_paths", "infeasibility_reason"]


def solve_independent(
    scenario: Scenario, *, time_limit: float | None = None, progress: bool = False
) -> Outcome:
    """Solve each agent alone on its pruned time-expanded graph.

    ``progress`` is accepted for uniformity; the method is a single pass of
    shortest paths. ``time_limit`` is checked while the graphs are built and at
    every step of the searches: when it runs out the outcome is ``unknown``.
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
