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

import numpy as np

from dpcopt.dpc.loop import HARD_WEIGHT, Context, TeamPaths
from dpcopt.dpc.penalties import add_communication
from dpcopt.dpc.table import SeparationTable
from dpcopt.paths import cheapest_path

__all__ = ["HARD_WEIGHT", "priority_order", "prioritized_paths"]


def priority_order(lower: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """Agents by increasing own cost, ties in seeded random order.

    Under the sum of costs short agents planned first arrive early and are
    out of the way; planned last they wait for every long path crossing their
    goal. Measured on random-32-32-10-random-1, 200 agents: 4756 shortest
    first, 5661 random, 6286 longest first (lower bound 4388).

    Examples
    --------
    >>> priority_order(np.array([3.0, 9.0, 5.0]), np.random.default_rng(0)).tolist()
    [0, 2, 1]
    """
    tie = rng.random(len(lower))
    return np.lexsort((tie, np.asarray(lower, dtype=float)))


def prioritized_paths(ctx: Context, plan: TeamPaths, order: np.ndarray) -> int:
    """Replace ``plan``'s paths by prioritized planning in ``order`` (in place).

    Agents not reached before the deadline keep their paths (and count as
    not placed: they constrain no one). Returns the number of agents placed.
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
        node, edge = table.priced(HARD_WEIGHT)
        if model.partners[k].size:
            add_communication(node, model, plan.cells, int(k), hard)
        found = cheapest_path(ctx.tegs[k], ctx.rule, node_penalty=node, edge_penalty=edge)
        if found.found:
            plan.set_agent(int(k), found.nodes)
        table.add(plan.cells[k])
        placed[k] = True
        hard[k] = HARD_WEIGHT
        count += 1
    plan.table = table if placed.all() else None
    return count
