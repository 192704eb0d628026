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

Formations (:func:`prioritized_start`). A follower must stay within ``pi`` of
a partner placed before it at *every* step. Measured on a block of 32
vehicles (``formation_case`` in ``benchmarks/bench_dpc_scale.py``), the plain
pass leaves 11 of them unplaceable: each placed vehicle takes its own
cheapest path, all of them funnel into the same gaps between obstacles at
full speed, and a follower that must detour around an obstacle its partner
did not meet can neither catch up nor squeeze past the file. When the plain
pass leaves violations in a team with communication constraints, a second
pass prices every agent's distance to its *formation slot*
(:func:`~dpcopt.dpc.formation.formation_slots`: its start-to-goal line, travelled by the whole team
in step at a reduced speed), so that the block moves as a block, at a pace
that leaves followers room to catch up; the pass with fewer violations is
kept. The reference's pace comes from the horizon: when the slotted pass
still fails, the horizon is too short for the formation to keep together
around obstacles, and the caller extends it (:func:`dpcopt.dpc.solve_dpc`).
"""

from __future__ import annotations

import math

import numpy as np

from dpcopt.dpc.conflicts import PairViolations, team_violations
from dpcopt.dpc.formation import formation_slots, rear_first, slot_prices
from dpcopt.dpc.loop import HARD_WEIGHT, Context, TeamPaths, unpriced_cost, violating_agents
from dpcopt.dpc.penalties import add_communication, pair_violations
from dpcopt.dpc.repair import replan_group
from dpcopt.dpc.table import SeparationTable
from dpcopt.graph import TimeExpandedGraph
from dpcopt.paths import cheapest_path

__all__ = [
    "HARD_WEIGHT",
    "own_horizon",
    "priority_order",
    "prioritized_paths",
    "prioritized_start",
]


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


def prioritized_paths(
    ctx: Context, plan: TeamPaths, order: np.ndarray, *, slots: np.ndarray | None = None
) -> int:
    """Replace ``plan``'s paths by prioritized planning in ``order`` (in place).

    Each agent plans by its exact cheapest path under prohibitive prices
    (:data:`HARD_WEIGHT`) on its hinges against the agents placed before it,
    first arriving by its :func:`own_horizon`, else over the team's horizon
    (with ``slots``: over the team's horizon only).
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
    slots : (K, T + 1, 2) float array, optional
        Each agent's formation slot per step (:func:`~dpcopt.dpc.formation.formation_slots`): when
        given, every agent also pays :data:`~dpcopt.dpc.formation.FORMATION_PRICE` per step and
        per cell of distance from its slot.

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
        if slots is not None:
            node += slot_prices(model, slots[k])
        edge = table.edges(HARD_WEIGHT, extra)
        teg = ctx.tegs[k]
        # In formation the slots set the pace: an agent hurrying to its own horizon leaves them.
        own = None if slots is not None else own_horizon(teg)
        found = cheapest_path(teg, ctx.rule, node_penalty=node, edge_penalty=edge, arrive_by=own)
        if own is not None and (
            not found.found or unpriced_cost(model, found, int(plan.goals[k]), ctx.rule) is None
        ):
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


def prioritized_start(
    ctx: Context, plan: TeamPaths, order: np.ndarray, *, plain: bool = True
) -> tuple[int, np.ndarray]:
    """Prioritized planning (:func:`prioritized_paths`), then a formation pass if it left violations.

    The formation pass (module docstring) runs only in a team with
    communication constraints whose plain pass left a violation, in its own
    order (a breadth-first search of the communication graph from the
    rearmost vehicle: :func:`~dpcopt.dpc.formation.rear_first`); it replaces
    the plain plan when it has less total violation (then a lower cost).

    Parameters
    ----------
    ctx : Context
        As for :func:`prioritized_paths`.
    plan : TeamPaths
        The starting paths, replaced in place.
    order : (K,) int array
        The planning order of the plain pass (:func:`priority_order`).
    plain : bool
        Run the plain pass (default True). False, in a team with
        communication constraints: the formation pass only (the plain one
        failed at a shorter horizon already).

    Returns
    -------
    placed : int
        The number of agents placed by the pass kept.
    violation : PairViolations
        :func:`~dpcopt.dpc.conflicts.team_violations` of the plan kept.

    Examples
    --------
    Two agents swap the ends of a corridor with a passing place (horizon 7):
    the plain pass is valid, and no formation pass runs.

    >>> import inspect
    >>> from dpcopt.deadline import Deadline
    >>> from dpcopt.dpc import solve_dpc
    >>> from dpcopt.dpc.loop import Context, TeamPaths
    >>> from dpcopt.dpc.options import Settings
    >>> from dpcopt.dpc.penalties import penalty_model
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
    >>> placed, violation = prioritized_start(ctx, plan, np.array([0, 1]))
    >>> placed, bool(violation.any()), plan.costs.tolist()
    (2, False, [5.0, 7.0])
    """
    model = ctx.model
    coupled = any(len(p) for p in model.partners)
    if plain or not coupled:
        placed = prioritized_paths(ctx, plan, order)
        violation = team_violations(model, plan.cells)
        if not violation.any() or not coupled or placed < len(order) or ctx.deadline.expired():
            return placed, violation
        kept = (plan.nodes.copy(), plan.table, violation.total, plan.cost)
    else:
        placed, violation, kept = 0, None, None
    starts, goals = plan.cells[:, 0], model.graph.cells[plan.goals]
    slots = formation_slots(model, starts, goals)
    order = priority_order(rear_first(starts, goals), ctx.rng, model.partners)
    placed_f = prioritized_paths(ctx, plan, order, slots=slots)
    violation_f = team_violations(model, plan.cells)
    if placed_f == len(order):
        violation_f = _settle(ctx, plan, violation_f, slots)
    if kept is None or (placed_f == len(order) and (violation_f.total, plan.cost) < kept[2:]):
        return placed_f, violation_f
    # The plain pass was better: put its paths (and table) back.
    plan.table = None
    for k in range(len(order)):
        plan.set_agent(k, kept[0][k])
    plan.table = kept[1]
    return placed, violation


SETTLE_ROUNDS = 1
"""Rounds of :func:`_settle` after a formation pass (each replans every agent still violating).

One: a second round rarely finds more, and the consensus's repair
(:func:`dpcopt.dpc.repair.repair_step`, groups with the crowd around) follows.
"""

SETTLE_MAX_SHARE = 0.25
""":func:`_settle` runs while at most this share of the team (plus 2) violates."""


def _settle(
    ctx: Context, plan: TeamPaths, violation: PairViolations, slots: np.ndarray
) -> PairViolations:
    """Put back each agent still violating, with its partners and the agents it violates against.

    Placed late, such an agent had to fit around paths that ignored it; now that
    everyone is placed, its group replanned hard against the rest (slots
    priced, else, when that does not help, unpriced) usually fits. A group's
    new paths are kept when its violations do not grow. Returns the violations of ``plan`` (changed in place).
    """
    model = ctx.model
    for _ in range(SETTLE_ROUNDS):
        bad = violating_agents(violation)
        if len(bad) == 0 or len(bad) > SETTLE_MAX_SHARE * len(plan.nodes) + 2:
            # Many agents violating: the horizon is too short, not the order (the caller extends it).
            break
        if ctx.deadline.expired():
            break
        for k in ctx.rng.permutation(bad):
            rows = pair_violations(model, plan.cells, rows=np.array([k]))
            if not rows.any() or ctx.deadline.expired():
                continue
            near = np.flatnonzero(rows[0].any(axis=1))
            group = np.unique(np.concatenate([[k], near, model.partners[k]])).astype(np.int64)
            before = pair_violations(model, plan.cells, rows=group).sum()
            trial = replan_group(ctx, plan, group, slots=slots)
            after = pair_violations(model, trial.cells, rows=group).sum()
            if after >= before - 1e-12:
                # Greedy re-insertion in shape failed: the group may fit out of its slots.
                other = replan_group(ctx, plan, group)
                found = pair_violations(model, other.cells, rows=group).sum()
                trial, after = (other, found) if found < after else (trial, after)
            if after <= before + 1e-12:
                for j in group:
                    plan.set_agent(int(j), trial.nodes[j])
        violation = team_violations(model, plan.cells)
    return violation
