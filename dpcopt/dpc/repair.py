"""A neighbourhood repair for a stalled consensus: MAPF-LNS2's destroy-and-replan step.

When DPC's weights stop making progress (a conflict that needs agents *not*
in it to make room, e.g. a follower between two vehicles of a formation), a
small group is taken out of the plan and put back one agent after the other,
those with the most partners in the plan first (ties in seeded random order), each by an exact best response with prohibitive
prices (:data:`~dpcopt.dpc.loop.HARD_WEIGHT`) on every hinge against the
agents in the plan: fewest violations first, then the lowest cost. The new
paths are kept when the group's violations do not grow (Li et al., AAAI 2022,
accept the same number too, so that the search can cross plateaus).

The group (:func:`neighbourhood`): the agents in a violated pair, their
communication partners and the agents they ever conflicted with (``W > 0``),
at most :data:`MAX_NEIGHBOURHOOD`, around one violated pair chosen at random
when there are more.
"""

from __future__ import annotations

import numpy as np

from dpcopt.dpc.loop import HARD_WEIGHT, Context, TeamPaths
from dpcopt.dpc.penalties import add_communication, pair_violations
from dpcopt.paths import cheapest_path

__all__ = ["MAX_NEIGHBOURHOOD", "neighbourhood", "replan_group", "repair_step"]

MAX_NEIGHBOURHOOD = 12
"""The most agents one repair step takes out of the plan (MAPF-LNS2 uses 8)."""


def neighbourhood(
    ctx: Context, violation: np.ndarray, weights: np.ndarray, *, size: int = MAX_NEIGHBOURHOOD
) -> np.ndarray:
    """The agents of a repair step (module docstring), sorted.

    Examples
    --------
    A violated pair whose agents have no partners and no past conflicts is
    its own neighbourhood (``ctx`` is only read for the partners and the rng).

    >>> from types import SimpleNamespace
    >>> v = np.zeros((4, 4, 2)); v[1, 2, 0] = v[2, 1, 0] = 1.0
    >>> ctx = SimpleNamespace(model=SimpleNamespace(partners=(np.array([], int),) * 4),
    ...     rng=np.random.default_rng(0))
    >>> neighbourhood(ctx, v, np.zeros((4, 4, 2))).tolist()
    [1, 2]
    """
    pairs = violation.any(axis=2)
    bad = np.flatnonzero(pairs.any(axis=1))
    if len(bad) == 0:
        return bad
    seed = int(ctx.rng.choice(bad))
    group = [seed, *np.flatnonzero(pairs[seed]).tolist()]
    ring = list(group)
    while ring and len(group) < size:
        k = ring.pop(0)
        near = set(ctx.model.partners[k].tolist()) | set(
            np.flatnonzero(weights[k].any(axis=1)).tolist()
        )
        near |= set(np.flatnonzero(pairs[k]).tolist())
        for l in ctx.rng.permutation(sorted(near - set(group))).tolist():
            if len(group) >= size:
                break
            group.append(int(l))
            ring.append(int(l))
    return np.array(sorted(set(group)), dtype=np.int64)


def replan_group(
    ctx: Context, plan: TeamPaths, group: np.ndarray, *, jitter: bool = True
) -> TeamPaths:
    """A copy of ``plan`` with ``group`` replanned one by one, hard against everyone placed.

    Agents of ``group`` not yet replanned are out of the plan: they constrain no
    one. ``jitter`` adds the seeded tie-breaking prices of ``settings.jitter``.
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
        j = _next_agent(ctx, pending)
        pending.discard(j)
        node, _, extra = table.priced(HARD_WEIGHT)
        node = node.reshape(table.shape_node)
        if model.partners[j].size:
            add_communication(node, model, trial.cells, int(j), hard)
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


def repair_step(ctx: Context, plan: TeamPaths, violation: np.ndarray, weights: np.ndarray) -> int:
    """One destroy-and-replan step on ``plan`` (in place); returns the agents replanned (0: rejected)."""
    group = neighbourhood(ctx, violation, weights)
    if len(group) == 0:
        return 0
    trial = replan_group(ctx, plan, group)
    before = pair_violations(ctx.model, plan.cells, rows=group).sum()
    after = pair_violations(ctx.model, trial.cells, rows=group).sum()
    if after > before + 1e-12:
        return 0
    for j in group:
        plan.set_agent(int(j), trial.nodes[j])
    return len(group)
