"""DPC's starting plans: every agent alone (the paper), or prioritized planning.

``independent`` (the paper, section 4.3): every agent's own cheapest path,
ignoring the others; DPC's weights then have to remove every conflict.

``prioritized``: the agents plan one after the other (a seeded order, shortest
own path first), each by an exact best response with a prohibitive price
(:data:`HARD_WEIGHT`) on every hinge against the agents already placed and
none against the rest (Silver 2005; Erdmann and Lozano-Perez 1987). The agents
already placed are a :class:`~dpcopt.dpc.table.SeparationTable`, a
reservation table with prices, so each agent costs one DP plus one table copy.
The cheapest path under those prices has the fewest violations first, then
the lowest cost: when an agent cannot avoid the others it still gets the
least-violating path, and DPC's weights repair what is left. Communication
constraints are priced against placed partners the same way, so in a chain
or star the followers plan around the leader.
"""

from __future__ import annotations

import math

import numpy as np

from dpcopt.dpc.loop import HARD_WEIGHT, Context, TeamPaths
from dpcopt.dpc.penalties import add_communication
from dpcopt.dpc.table import SeparationTable
from dpcopt.graph import TimeExpandedGraph
from dpcopt.paths import cheapest_path

__all__ = ["HARD_WEIGHT", "own_horizon", "priority_order", "prioritized_paths"]


def own_horizon(teg: TimeExpandedGraph) -> int:
    """An agent's own horizon: its fewest moves ``d`` plus the default slack, ``d + max(2, ceil(d / 4))``.

    The team's horizon is set by its longest path; a short agent planned over
    it would pay a full DP layer per step of another agent's journey. Planned
    to be at its goal by its own horizon (then waiting there), its DP costs
    ``d`` layers plus slack; only when no violation-free path arrives by
    then does it get the team's (the horizon grows only where it has to).

    Parameters
    ----------
    teg : TimeExpandedGraph
        The agent's time-expanded graph at the team's horizon.

    Returns
    -------
    int
        ``d + max(2, ceil(d / 4))``, at most the team's horizon (the team's
        horizon itself when the goal is unreachable).

    Examples
    --------
    >>> from dpcopt.graph import grid_graph, time_expanded_graph
    >>> from dpcopt.scenario import GridMap
    >>> teg = time_expanded_graph(grid_graph(GridMap.empty(9, 1), 4), (0, 0), (8, 0), 40)
    >>> own_horizon(teg)
    10
    """
    d = teg.first_step(teg.goal)  # not teg.reach: a dense (T + 1, N) table per agent
    d = teg.horizon if d is None else d
    return min(teg.horizon, d + max(2, math.ceil(d / 4)))


def priority_order(
    lower: np.ndarray, rng: np.random.Generator, partners: tuple[np.ndarray, ...] | None = None
) -> np.ndarray:
    """Agents by increasing own cost, ties in seeded random order; partners connected.

    Under the sum of costs short agents planned first arrive early and are
    out of the way; planned last they wait for every long path crossing their
    goal. Measured on random-32-32-10-random-1, 200 agents: 4756 shortest
    first, 5661 random, 6286 longest first (lower bound 4388).

    With communication constraints (``partners[k]``: the agents ``k`` must stay
    near), the order is a breadth-first search of that graph, each component
    from its cheapest agent, neighbours cheapest first: every agent is then
    placed after a partner (in a tree, after exactly one, its parent), so it
    can always follow it, where a free order could leave it between two placed
    partners that drift apart.

    Parameters
    ----------
    lower : (K,) float array
        Each agent's own cheapest cost.
    rng : numpy.random.Generator
        Breaks ties (one draw per agent, always).
    partners : tuple of int arrays, optional
        ``partners[k]``: the agents ``k`` is ever constrained to stay near
        (:attr:`~dpcopt.dpc.penalties.PenaltyModel.partners`); none by default.

    Returns
    -------
    (K,) int array
        Every agent once, in planning order.

    Examples
    --------
    >>> rng = np.random.default_rng(0)
    >>> priority_order(np.array([3.0, 9.0, 5.0]), rng).tolist()
    [0, 2, 1]
    >>> chain = (np.array([1]), np.array([0, 2]), np.array([1]))
    >>> priority_order(np.array([3.0, 1.0, 5.0]), rng, chain).tolist()
    [1, 0, 2]
    >>> priority_order(np.array([1.0, 9.0, 5.0]), rng, chain).tolist()
    [0, 1, 2]
    """
    tie = rng.random(len(lower))
    by_cost = np.lexsort((tie, np.asarray(lower, dtype=float)))
    if partners is None or not any(len(p) for p in partners):
        return by_cost
    rank = np.empty(len(by_cost), dtype=np.int64)
    rank[by_cost] = np.arange(len(by_cost))
    seen = np.zeros(len(by_cost), dtype=bool)
    order: list[int] = []
    for root in by_cost:
        if seen[root]:
            continue
        seen[root] = True
        queue = [int(root)]
        while queue:
            k = queue.pop(0)
            order.append(k)
            for l in sorted(partners[k].tolist(), key=lambda a: rank[a]):
                if not seen[l]:
                    seen[l] = True
                    queue.append(l)
    return np.array(order, dtype=np.int64)


def prioritized_paths(ctx: Context, plan: TeamPaths, order: np.ndarray) -> int:
    """Replace ``plan``'s paths by prioritized planning in ``order`` (in place).

    Each agent plans by its exact cheapest path under prohibitive prices
    (:data:`HARD_WEIGHT`) on its hinges against the agents placed before it,
    first arriving by its :func:`own_horizon`, else over the team's horizon.
    Agents not reached before the deadline keep their paths (and count as
    not placed: they constrain no one). The plan gets the new table only
    when every agent was placed (otherwise its table is None).

    Parameters
    ----------
    ctx : Context
        Gives the model, the agents' time-expanded graphs, the rule and the deadline.
    plan : TeamPaths
        The starting paths, replaced in place.
    order : (K,) int array
        The planning order (:func:`priority_order`).

    Returns
    -------
    int
        The number of agents placed (``K`` unless the deadline struck).

    Examples
    --------
    Two agents swap the ends of a corridor with a passing place (horizon 7),
    each on its own cheapest path: they meet head on.

    >>> import inspect
    >>> from dpcopt.deadline import Deadline
    >>> from dpcopt.dpc import solve_dpc
    >>> from dpcopt.dpc.loop import Context, TeamPaths
    >>> from dpcopt.dpc.options import Settings
    >>> from dpcopt.dpc.penalties import pair_violations, penalty_model
    >>> from dpcopt.graph import time_expanded_graphs
    >>> from dpcopt.scenario import Agent, GridMap, Scenario
    >>> from dpcopt.single import independent_paths
    >>> s = Scenario(grid=GridMap.from_rows(["@@..@@", "......"]), moves=4, cost="time",
    ...     separation=1.0, separation_check="steps",
    ...     agents=(Agent("a", (0, 1), (5, 1)), Agent("b", (5, 1), (0, 1))))
    >>> tegs, model = time_expanded_graphs(s, 7), penalty_model(s, 7)
    >>> alone, lower = independent_paths(s, tegs)
    >>> defaults = {k: p.default for k, p in inspect.signature(solve_dpc).parameters.items()}
    >>> settings = Settings(**{k: defaults[k] for k in Settings.__dataclass_fields__})
    >>> ctx = Context(model, tegs, s.cost, lower, settings, Deadline(None),
    ...     np.random.default_rng(0))
    >>> plan = TeamPaths(model, model.graph.nodes(alone), model.graph.nodes(s.goals), s.cost)
    >>> prioritized_paths(ctx, plan, priority_order(lower, ctx.rng, model.partners))
    2
    >>> plan.costs.tolist(), bool(pair_violations(model, plan.cells).any())
    ([7.0, 5.0], False)
    """
    model = ctx.model
    k_all, tau = plan.nodes.shape[0], model.horizon
    table = SeparationTable(model)
    plan.table = None  # set_agent must not update a table of the old paths
    placed = np.zeros(k_all, dtype=bool)
    hard = np.zeros((k_all, tau + 1))
    count = 0
    for k in order:
        if ctx.deadline.expired():
            break
        node, _, extra = table.priced(HARD_WEIGHT)
        node = node.reshape(table.shape_node)
        if model.partners[k].size:
            add_communication(node, model, plan.cells, int(k), hard)
        edge = table.edges(HARD_WEIGHT, extra)
        teg = ctx.tegs[k]
        found = cheapest_path(
            teg, ctx.rule, node_penalty=node, edge_penalty=edge, arrive_by=own_horizon(teg)
        )
        if not found.found or found.cost >= HARD_WEIGHT:
            # Blocked within its own horizon: the agent may use the team's.
            found = cheapest_path(teg, ctx.rule, node_penalty=node, edge_penalty=edge)
        if found.found:
            plan.set_agent(int(k), found.nodes)
        table.add(plan.cells[k])
        placed[k] = True
        hard[k] = HARD_WEIGHT
        count += 1
    plan.table = table if placed.all() else None
    return count
