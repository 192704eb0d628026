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

__all__ = ["HARD_WEIGHT", "MAX_GROUP", "improve"]

MAX_GROUP = 6
"""The most blockers a group move replans (each costs one best response)."""


def improve(ctx: Context, plan: TeamPaths, weights: np.ndarray, alone: np.ndarray) -> TeamPaths:
    """Run improvement sweeps on the valid ``plan``; ``alone`` holds each agent's own cheapest path."""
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
    return plan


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
