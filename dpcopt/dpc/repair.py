"""A neighbourhood repair for a stalled consensus: MAPF-LNS2's destroy-and-replan step.

When DPC's weights stop making progress (a conflict that needs agents *not*
in it to make room, e.g. a follower between two vehicles of a formation), a
small group is taken out of the plan and put back one agent after the other,
those with the most partners in the plan first (ties in seeded random order), each by an exact best response with prohibitive
prices (:data:`~dpcopt.dpc.loop.HARD_WEIGHT`) on every hinge against the
agents in the plan: fewest violations first, then the lowest cost. The new
paths are kept when the group's violations do not grow (Li et al., AAAI 2022,
accept the same number too, so that the search can cross plateaus).

In a team with communication constraints the agents put back pay, one
step in two (a seeded coin), their distance from their formation slots
(:mod:`dpcopt.dpc.formation`): kept in shape, a formation's repair rarely
breaks it elsewhere, but a greedy re-insertion that fails with slots may fit
without them (measured on the 64-vehicle block at horizon 144: a last
violated pair that 25 slotted repairs could not remove).

The group (:func:`neighbourhood`): the agents in a violated pair, their
communication partners and the agents they ever conflicted with (``W > 0``),
at most :data:`MAX_NEIGHBOURHOOD`, around one violated pair chosen at random
when there are more.
"""

from __future__ import annotations

import numpy as np

from dpcopt.dpc.conflicts import PairViolations
from dpcopt.dpc.formation import formation_slots, slot_prices
from dpcopt.dpc.loop import HARD_WEIGHT, Context, TeamPaths
from dpcopt.dpc.penalties import add_communication, pair_violations
from dpcopt.dpc.weights import PairWeights
from dpcopt.paths import cheapest_path

__all__ = ["MAX_NEIGHBOURHOOD", "close_agents", "neighbourhood", "replan_group", "repair_step"]

MAX_NEIGHBOURHOOD = 12
"""The most agents one repair step takes out of the plan (MAPF-LNS2 uses 8)."""


def neighbourhood(
    ctx: Context,
    violation: PairViolations | np.ndarray,
    weights: PairWeights | np.ndarray,
    *,
    size: int = MAX_NEIGHBOURHOOD,
    cells: np.ndarray | None = None,
) -> np.ndarray:
    """The agents of a repair step (module docstring), sorted.

    One violated agent is drawn, with the agents it violates against (and,
    in a formation, the agents close to it); then, breadth first, each
    member's communication partners, the agents it ever had a weight against
    and those it violates against join, in random order, until ``size`` agents.

    Parameters
    ----------
    ctx : Context
        Gives the partners (``ctx.model.partners``) and the rng.
    violation : PairViolations or (K, K, T + 1) array
        ``V`` of the current plan (:func:`~dpcopt.dpc.conflicts.team_violations`).
    weights : PairWeights or (K, K, T + 1) array
        The weights (a row for ``k`` and ``l``: they conflicted before).
    size : int
        The most agents (default :data:`MAX_NEIGHBOURHOOD`); the violated
        agent's own conflicts always join, even beyond it.
    cells : (K, T + 1, 2) int array, optional
        The plan's paths. Given, in a team with communication constraints,
        the agents within :data:`CROWD_RADIUS` of the drawn agent where it
        violates join right after its conflicts (:func:`close_agents`).

    Returns
    -------
    int array
        The group, increasing; empty when nothing is violated.

    Examples
    --------
    A violated pair whose agents have no partners and no past conflicts is
    its own neighbourhood (``ctx`` is only read for the partners and the rng).

    >>> from types import SimpleNamespace
    >>> v = PairViolations(4, 1, np.array([1]), np.array([2]), np.array([0]), np.array([1.0]))
    >>> ctx = SimpleNamespace(model=SimpleNamespace(partners=(np.array([], int),) * 4),
    ...     rng=np.random.default_rng(0))
    >>> neighbourhood(ctx, v, PairWeights(4, 1)).tolist()
    [1, 2]
    """
    if isinstance(violation, np.ndarray):  # a dense V or W (small teams, older callers)
        violation = PairViolations.from_dense(violation)
    if isinstance(weights, np.ndarray):
        weights = PairWeights.from_dense(weights)
    bad = violation.agents()
    if len(bad) == 0:
        return bad
    seed = int(ctx.rng.choice(bad))
    group = [seed, *violation.partners(seed).tolist()]
    if cells is not None and any(len(p) for p in ctx.model.partners):
        # In a formation the seed is hemmed in by the vehicles around it, not by its conflicts.
        steps = np.flatnonzero(violation[seed].any(axis=0))
        crowd = close_agents(cells, seed, steps, CROWD_RADIUS)
        group += [int(l) for l in ctx.rng.permutation(crowd) if int(l) not in group]
        group = group[: max(size, 2)]
    ring = list(group)
    while ring and len(group) < size:
        k = ring.pop(0)
        near = set(ctx.model.partners[k].tolist()) | set(weights.neighbours(k).tolist())
        near |= set(violation.partners(k).tolist())
        for l in ctx.rng.permutation(sorted(near - set(group))).tolist():
            if len(group) >= size:
                break
            group.append(int(l))
            ring.append(int(l))
    return np.array(sorted(set(group)), dtype=np.int64)


CROWD_RADIUS = 2.9
"""In a formation, agents this close to a violating one where it violates join its repair group."""


def close_agents(cells: np.ndarray, k: int, steps: np.ndarray, radius: float) -> np.ndarray:
    """The agents within ``radius`` of agent ``k`` at any of ``steps``, ``k`` left out.

    The agents that block a violating agent are near it in space and time,
    whether or not they ever conflicted with it: a repair that moves only
    the agents in conflict leaves the crowd around them in place.

    Parameters
    ----------
    cells : (K, T + 1, 2) int array
        Every agent's path.
    k : int
        The agent.
    steps : int array
        The steps looked at (e.g. those where ``k`` violates).
    radius : float
        The distance, in cells (Euclidean, inclusive).

    Returns
    -------
    int array
        The agents, increasing.

    Examples
    --------
    >>> cells = np.array([[[0, 0], [1, 0]], [[3, 0], [2, 0]], [[0, 5], [0, 5]]])
    >>> close_agents(cells, 0, np.array([1]), 1.5).tolist()
    [1]
    """
    at = cells[:, steps, :] - cells[k, steps, :][None]
    near = (np.hypot(at[..., 0], at[..., 1]) <= radius).any(axis=1)
    near[k] = False
    return np.flatnonzero(near)


def replan_group(
    ctx: Context,
    plan: TeamPaths,
    group: np.ndarray,
    *,
    jitter: bool = True,
    slots: np.ndarray | None = None,
) -> TeamPaths:
    """A copy of ``plan`` with ``group`` replanned one by one, hard against everyone placed.

    Agents of ``group`` not yet replanned are out of the plan: they constrain no
    one. The order: the agent with the most partners already placed first,
    ties at random. An agent that finds no path keeps its old one; so do the
    agents not yet replanned when the deadline strikes (a time limit of a
    large team's long horizon is otherwise overrun by a whole group's DPs).

    Parameters
    ----------
    ctx : Context
        The horizon's state (model, graphs, rule, settings, rng).
    plan : TeamPaths
        The current plan (not changed; its table is built if needed).
    group : int array
        The agents to replan.
    jitter : bool
        Add the seeded tie-breaking prices of ``settings.jitter`` (default True).
    slots : (K, T + 1, 2) float array, optional
        Formation slots (:func:`~dpcopt.dpc.formation.formation_slots`):
        each agent replanned also pays its distance from its slot
        (:func:`~dpcopt.dpc.formation.slot_prices`). Default none.

    Returns
    -------
    TeamPaths
        The trial plan, with its separation table in sync.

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
    >>> trial = replan_group(ctx, plan, np.array([1]))
    >>> trial.costs.tolist(), plan.costs.tolist()  # b ducks, plan unchanged
    ([5.0, 7.0], [5.0, 5.0])
    """
    model = ctx.model
    k_all, tau = plan.nodes.shape[0], model.horizon
    trial = plan.copy()
    table = plan.separation_table().copy()
    for j in group:
        table.add(trial.cells[j], -1.0)
    hard = np.full((k_all, tau + 1), HARD_WEIGHT)
    hard[group] = 0.0
    pending = set(int(j) for j in group)
    while pending:
        if ctx.deadline.expired():
            # Out of time: the rest keep their paths (back in the table). Every caller judges
            # the trial by its violations, so a half-replanned group is simply rejected.
            for j in sorted(pending):
                table.add(trial.cells[j])
            break
        j = _next_agent(ctx, pending)
        pending.discard(j)
        node, _, extra = table.priced(HARD_WEIGHT)
        node = node.reshape(table.shape_node)
        if model.partners[j].size:
            add_communication(node, model, trial.cells, int(j), hard)
        if slots is not None:
            node += slot_prices(model, slots[j])
        if jitter and ctx.settings.jitter > 0:
            node += (ctx.settings.jitter / node.shape[0]) * ctx.rng.random(node.shape)
        edge = table.edges(HARD_WEIGHT, extra)
        found = cheapest_path(ctx.tegs[j], ctx.rule, node_penalty=node, edge_penalty=edge)
        if found.found:
            trial.set_agent(int(j), found.nodes)
        table.add(trial.cells[j])
        hard[j] = HARD_WEIGHT
    trial.table = table
    return trial


def _next_agent(ctx: Context, pending: set[int]) -> int:
    """The pending agent with the most partners already placed (ties at random).

    Communication constraints make a free order fail: an agent put back before
    its partners cannot know where to stay; one put back after them follows.
    """
    partners = ctx.model.partners
    candidates = sorted(pending)
    placed = np.array([sum(int(l) not in pending for l in partners[j]) for j in candidates])
    best = np.flatnonzero(placed == placed.max())
    return candidates[int(ctx.rng.choice(best))]


def repair_step(
    ctx: Context, plan: TeamPaths, violation: PairViolations, weights: PairWeights
) -> int:
    """One destroy-and-replan step on ``plan`` (in place); returns the agents replanned (0: rejected).

    The group (:func:`neighbourhood`) is replanned by :func:`replan_group`;
    its paths are kept when the group's total violation does not grow.

    Parameters
    ----------
    ctx : Context
        The horizon's state.
    plan : TeamPaths
        The current plan, changed in place when the step is kept.
    violation : PairViolations
        ``V`` of ``plan`` (:func:`~dpcopt.dpc.conflicts.team_violations`).
    weights : PairWeights
        The current weights (who conflicted before).

    Returns
    -------
    int
        The size of the group replanned, 0 when nothing is violated or the
        step was rejected.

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
    >>> from dpcopt.dpc.conflicts import team_violations
    >>> from dpcopt.dpc.weights import PairWeights
    >>> v = team_violations(model, plan.cells)
    >>> repair_step(ctx, plan, v, PairWeights(2, 7)), bool(pair_violations(model, plan.cells).any())
    (2, False)
    """
    group = neighbourhood(ctx, violation, weights, cells=plan.cells)
    if len(group) == 0:
        return 0
    slots = None
    if any(len(p) for p in ctx.model.partners) and ctx.rng.random() < 0.5:
        # Half the time a formation repaired keeps its shape (dpcopt.dpc.formation); the other
        # half its agents may leave their slots: which greedy re-insertion fits varies.
        slots = formation_slots(ctx.model, plan.cells[:, 0], ctx.model.graph.cells[plan.goals])
    trial = replan_group(ctx, plan, group, slots=slots)
    before = pair_violations(ctx.model, plan.cells, rows=group).sum()
    after = pair_violations(ctx.model, trial.cells, rows=group).sum()
    if after > before + 1e-12:
        return 0
    for j in group:
        plan.set_agent(int(j), trial.nodes[j])
    return len(group)
