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

    Parameters
    ----------
    scenario : Scenario
        The problem; its pairwise constraints are ignored.
    time_limit : float or None
        Seconds; ``None``: no limit.
    progress : bool, default False
        Ignored (no progress bar).

    Returns
    -------
    Outcome
        ``optimal`` with the paths (``(K, tau + 1, 2)``), ``lower_bound`` the sum
        of the agents' costs and ``extra["agent_costs"]``: the method's claim,
        which the front door (:func:`dpcopt.solve`) turns into ``unknown`` when
        the plan breaks a pairwise constraint. ``infeasible`` when an agent has
        no path within the horizon (:func:`dpcopt.graph.default_horizon`);
        ``unknown`` when ``time_limit`` runs out.

    Examples
    --------
    >>> from dpcopt.scenario import Agent, GridMap, Scenario
    >>> s = Scenario(grid=GridMap.empty(3, 1), agents=(Agent("a", (0, 0), (2, 0)),), moves=4)
    >>> out = solve_independent(s)
    >>> out.status, out.horizon, out.lower_bound, out.paths[0].tolist()
    ('optimal', 4, 2.0, [[0, 0], [1, 0], [2, 0], [2, 0], [2, 0]])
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
