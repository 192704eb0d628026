"""Improvement sweeps on a valid plan: only valid, cheaper changes are kept.

Once DPC's consensus has produced a plan without violations, each sweep visits
the agents that cost more than their own lower bound, in a seeded random order,
and tries two moves:

1. *alone*: the agent's best response to the others with hard constraints (a
   prohibitive weight :data:`HARD_WEIGHT` on every violation), kept if it is
   valid and cheaper;
2. *group*: when the agent's own cheapest path is blocked by a few others
   (at most ``max_group``), it takes that path and the blockers replan one after
   the other, in random order, with hard constraints against everyone already
   placed (a small large-neighbourhood search, as in MAPF-LNS); kept only if
   every blocker finds a valid path and the total cost drops
   (:func:`dpcopt.dpc.repair.replan_group`, the team's table copied once).

Sweeps repeat until one changes nothing, ``max_improve_sweeps`` or the time limit.
Then, anytime, a large-neighbourhood search (MAPF-LNS, Li et al. 2021) keeps
going: a delayed agent, the blockers of its own cheapest path and the agents
nearest to it in space-time (:data:`LNS_SIZE` in all) are taken out and put
back one by one, hard against the rest; kept when valid and cheaper, until
:data:`LNS_PATIENCE` rounds in a row bring nothing or the time runs out. Each
improvement is one history record (phase ``improve``).
"""

from __future__ import annotations

import numpy as np

from dpcopt.dpc.loop import (
    COST_TOLERANCE,
    HARD_WEIGHT,
    Context,
    TeamPaths,
    best_response,
    path_costs,
)
from dpcopt.dpc.penalties import pair_violations
from dpcopt.dpc.repair import replan_group
from dpcopt.dpc.weights import PairWeights

__all__ = ["HARD_WEIGHT", "MAX_GROUP", "LNS_SIZE", "LNS_PATIENCE", "improve"]

MAX_GROUP = 6
"""The most blockers a group move replans (each costs one best response)."""
LNS_SIZE = 8
"""Agents per large-neighbourhood round (MAPF-LNS's default neighbourhood)."""
LNS_PATIENCE = 50
"""Rounds in a row without a cheaper valid plan after which the search stops."""


def improve(
    ctx: Context, plan: TeamPaths, weights: PairWeights | np.ndarray, alone: np.ndarray
) -> TeamPaths:
    """Run improvement sweeps on the valid ``plan``; ``alone`` holds each agent's own cheapest path.

    Sweeps (module docstring) until one changes nothing, after
    ``settings.max_improve_sweeps`` or at the deadline, one ``improve``
    record each; then, when ``max_improve_sweeps > 0``, the
    large-neighbourhood search, one record per improvement.

    Parameters
    ----------
    ctx : Context
        The horizon's state: bounds (``ctx.lower``), settings, rng, deadline, history.
    plan : TeamPaths
        A plan without violations, improved in place.
    weights : PairWeights or (K, K, T + 1) float array
        The weights (only their largest value is recorded).
    alone : (K, T + 1) int array
        Each agent's own cheapest path, as graph nodes.

    Returns
    -------
    TeamPaths
        ``plan`` itself, still valid, no costlier.

    Examples
    --------
    Agent ``a`` waits a step for nothing; an alone move takes that back:

    >>> import inspect
    >>> from dpcopt.deadline import Deadline
    >>> from dpcopt.dpc import solve_dpc
    >>> from dpcopt.dpc.options import Settings
    >>> from dpcopt.dpc.penalties import penalty_model
    >>> from dpcopt.graph import time_expanded_graphs
    >>> from dpcopt.scenario import Agent, GridMap, Scenario
    >>> from dpcopt.single import independent_paths
    >>> s = Scenario(grid=GridMap.empty(3, 3), moves=4, cost="time", separation=1.0,
    ...     separation_check="steps",
    ...     agents=(Agent("a", (0, 0), (2, 0)), Agent("b", (0, 2), (2, 2))))
    >>> tegs, model = time_expanded_graphs(s, 4), penalty_model(s, 4)
    >>> alone, lower = independent_paths(s, tegs)
    >>> defaults = {k: p.default for k, p in inspect.signature(solve_dpc).parameters.items()}
    >>> settings = Settings(**{k: defaults[k] for k in Settings.__dataclass_fields__})
    >>> ctx = Context(model, tegs, s.cost, lower, settings, Deadline(None),
    ...     np.random.default_rng(0))
    >>> own = model.graph.nodes(alone)
    >>> late = own.copy(); late[0] = np.concatenate([own[0][:1], own[0][:-1]])
    >>> plan = TeamPaths(model, late, model.graph.nodes(s.goals), s.cost)
    >>> plan.costs.tolist(), improve(ctx, plan, np.zeros((2, 2, 5)), own).costs.tolist()
    ([3.0, 2.0], [2.0, 2.0])
    """
    s = ctx.settings
    k_all = plan.nodes.shape[0]
    for _ in range(s.max_improve_sweeps):
        changed = 0
        for k in ctx.rng.permutation(k_all):
            if ctx.deadline.expired():
                break
            if plan.costs[k] <= ctx.lower[k] + COST_TOLERANCE:
                continue
            if _alone_move(ctx, plan, k) or _group_move(ctx, plan, k, alone[k]):
                changed += 1
        ctx.record(plan, 0.0, weights, "improve", changed)
        if changed == 0 or ctx.deadline.expired():
            break
    if s.max_improve_sweeps > 0:
        _neighbourhood_search(ctx, plan, weights, alone)
    return plan


def _neighbourhood_search(
    ctx: Context, plan: TeamPaths, weights: PairWeights | np.ndarray, alone: np.ndarray
) -> None:
    fails = 0
    while fails < LNS_PATIENCE and not ctx.deadline.expired():
        delayed = np.flatnonzero(plan.costs > ctx.lower + COST_TOLERANCE)
        if len(delayed) == 0:
            return
        k = int(ctx.rng.choice(delayed))
        group = _around(ctx, plan, k, alone[k])
        trial = replan_group(ctx, plan, group)
        if (
            trial.cost < plan.cost - COST_TOLERANCE
            and not pair_violations(ctx.model, trial.cells, rows=group).any()
        ):
            for j in group:
                plan.set_agent(int(j), trial.nodes[j])
            ctx.record(plan, 0.0, weights, "improve", len(group))
            fails = 0
        else:
            fails += 1


def _around(ctx: Context, plan: TeamPaths, k: int, own: np.ndarray) -> np.ndarray:
    """Agent ``k``, the blockers of its own cheapest path, then its nearest in space-time."""
    trial_cells = plan.cells.copy()
    trial_cells[k] = ctx.model.graph.cells[own]
    blockers = pair_violations(ctx.model, trial_cells, rows=np.array([k]))[0].any(axis=1)
    d = plan.cells - plan.cells[k][None]
    near = (d * d).sum(axis=2).min(axis=1).astype(float)
    near[blockers] = -1.0  # blockers first
    near[k] = -2.0
    near += 1e-3 * ctx.rng.random(len(near))  # ties at random
    return np.sort(np.argsort(near)[:LNS_SIZE])


def _alone_move(ctx: Context, plan: TeamPaths, k: int) -> bool:
    k_all, horizon = plan.nodes.shape[0], ctx.model.horizon
    # Hard against everyone: the team's separation table priced prohibitively.
    nodes = best_response(
        ctx, plan, k, np.zeros((k_all, horizon + 1)), jitter=False, avoid=HARD_WEIGHT
    )
    if len(nodes) == 0:
        return False
    trial = path_costs(ctx.model, nodes[None], plan.goals[k : k + 1], ctx.rule)[0]
    if trial >= plan.costs[k] - COST_TOLERANCE:
        return False
    old = plan.nodes[k].copy()
    plan.set_agent(k, nodes)
    if pair_violations(ctx.model, plan.cells, rows=np.array([k])).any():
        plan.set_agent(k, old)
        return False
    return True


def _group_move(ctx: Context, plan: TeamPaths, k: int, own: np.ndarray) -> bool:
    trial = plan.copy()
    trial.table = plan.separation_table().copy()
    trial.set_agent(k, own)
    blocked_by = pair_violations(ctx.model, trial.cells, rows=np.array([k]))[0].any(axis=1)
    group = np.flatnonzero(blocked_by)
    if len(group) == 0 or len(group) > MAX_GROUP:
        return False
    # Blockers not yet put back are out of the plan: they constrain no one.
    trial = replan_group(ctx, trial, group, jitter=False)
    if pair_violations(ctx.model, trial.cells, rows=np.array([k, *group])).any():
        return False
    if trial.cost >= plan.cost - COST_TOLERANCE:
        return False
    for j in (k, *group):
        plan.set_agent(j, trial.nodes[j])
    return True
