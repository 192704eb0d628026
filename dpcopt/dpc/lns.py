"""Anytime large-neighbourhood search on a valid plan (MAPF-LNS, Li et al., IJCAI 2021).

Each *round* destroys a neighbourhood of ``N`` agents, takes their paths out of
the team's reservation table (:class:`~dpcopt.dpc.table.SeparationTable`) and
puts them back one by one, in random order (with communication constraints:
the agent with the most partners already placed first), each by the exact
cheapest path of the DP kernel (:func:`dpcopt.paths.cheapest_path`) with a
prohibitive price (:data:`~dpcopt.dpc.loop.HARD_WEIGHT`) on every separation
hinge against the agents in the table and on every communication hinge
against its partners already placed (fixed agents and group members put back
before it). The new paths are kept only when every member found a path
violating nothing, the group's violations (:func:`~dpcopt.dpc.penalties.pair_violations`,
the validator's rules) are zero and the sum of costs does not rise; otherwise
the plan stays as it was. The plan therefore stays valid and its cost never
rises. Paths of equal cost are kept too (:data:`ACCEPT_EQUAL`; a plateau
move, as MAPF-LNS2 accepts in its repair): the plan moves, so the next
neighbourhoods differ. From one valid plan of random-32-32-10-random-1 with
200 agents, 6 CPU seconds took the sum of costs from 4804 to 4696-4702 with
them and to 4744-4759 without; on den312d-random-1 (100 agents) 5389 against
5400. Only a round that lowers the cost is recorded and resets the patience.

Neighbourhoods (:data:`DESTROYS`):

- ``walk`` (agent-based): the most delayed agent not picked recently (a tabu
  list), and the agents whose paths visit the cells of random walks in
  space-time from its path that could still reach its goal sooner than it
  does now: the agents in the way of a cheaper path;
- ``blockers``: a delayed agent drawn at random, the agents its own cheapest
  path (alone) would violate against, then the agents nearest to its path at
  the same steps;
- ``intersection`` (map-based): the agents passing a random intersection of
  the map and the intersections found breadth first from it;
- ``random``: ``N`` agents drawn at random.

The heuristic and the size ``N`` (:data:`SIZES`) are drawn each round in
proportion to adaptive weights (adaptive LNS, Ropke and Pisinger 2006): after
a round the drawn pair's weights move by :data:`REACTION` towards its cost
decrease per path search, so that the kinds of round that pay on this
instance are drawn more often. Scores count searches, not seconds, so a seed
gives the same run on a loaded machine (up to the time limit).

Exact and cheap replanning: under the time rule an agent is first planned to
arrive by its own horizon (:func:`~dpcopt.dpc.start.own_horizon`), then by the
most its new cost can be while the round may still pay (the group's old cost
minus what the others cost at least); a path violating nothing that arrives by
``a`` is the cheapest such path overall (any other costs more than ``a``), so
the shortcut loses nothing, and when none arrives by the cap the round is
abandoned. Under the distance rule waiting is free, so every search spans the
horizon.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from dpcopt.dpc.loop import COST_TOLERANCE, HARD_WEIGHT, Context, TeamPaths, unpriced_cost
from dpcopt.dpc.penalties import add_communication, pair_violations
from dpcopt.dpc.start import own_horizon
from dpcopt.dpc.weights import PairWeights
from dpcopt.paths import cheapest_path

__all__ = ["DESTROYS", "SIZES", "REACTION", "Replanned", "reinsert_group", "neighbourhood_search"]

DESTROYS = ("walk", "blockers", "intersection", "random")
"""The neighbourhood heuristics of a round (module docstring)."""
SIZES = (4, 8)
"""The neighbourhood sizes ``N`` drawn from (capped at the team's size)."""
REACTION = 0.1
"""How far an adaptive weight moves towards a round's score (ALNS's reaction factor)."""
FLOOR = 1e-3
"""The least weight, so that no heuristic or size is never drawn again."""
JITTER = True
"""Break ties between equal-cost routes by a seeded price per cell (below ``settings.jitter``)."""
ACCEPT_EQUAL = True
"""Keep new paths of equal cost too (plateau moves: the next neighbourhoods differ)."""
WALKS = 8
"""Random walks tried from the delayed agent's path before the group is filled up."""


@dataclass(frozen=True)
class Replanned:
    """The outcome of re-inserting a group (:func:`reinsert_group`).

    Attributes
    ----------
    nodes : (G, T + 1) int array or None
        The new paths of the group, row ``i`` for ``group[i]``; ``None`` when
        some member found no path violating nothing (within its cap).
    costs : (G,) float array or None
        Their costs by the scenario's rule.
    searches : int
        Path searches run (the work of the round).

    Examples
    --------
    >>> Replanned(None, None, 3).nodes is None
    True
    """

    nodes: np.ndarray | None
    costs: np.ndarray | None
    searches: int


def reinsert_group(
    ctx: Context,
    plan: TeamPaths,
    group: np.ndarray,
    *,
    budget: float = math.inf,
    jitter: bool = True,
    first: int | None = None,
) -> Replanned:
    """Put ``group`` back one by one, each by its cheapest path violating nothing (module docstring).

    The other agents' paths stay fixed; each member is hard against them and
    against the members already put back, and ignores those still out.

    Parameters
    ----------
    ctx : Context
        The horizon's state (model, graphs, rule, lower bounds, rng).
    plan : TeamPaths
        The current plan (not changed; its table is built if needed).
    group : int array
        The agents to replan, distinct.
    budget : float
        Give up (``nodes`` None) once the group cannot cost less than this:
        what is placed plus the lower bounds of the rest reaches it (default:
        no limit). The round's improvement test passes the group's old cost.
    jitter : bool
        Add the seeded tie-breaking prices of ``settings.jitter`` (below it
        over a whole path), so that rounds explore among equal-cost paths
        (default True).
    first : int, optional
        A member put back first, before the random order (the delayed agent
        a neighbourhood was built around: the others are out of its way).

    Returns
    -------
    Replanned
        ``nodes`` None also when ``ctx.deadline`` expired before every
        member was back.

    Examples
    --------
    Two agents swap the ends of a corridor with a passing place (horizon 7);
    with ``a`` fixed on its straight path, ``b`` ducks into the passing place.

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
    >>> out = reinsert_group(ctx, plan, np.array([1]))
    >>> out.costs.tolist(), model.graph.cells[out.nodes[0]].tolist()
    ([7.0], [[5, 1], [4, 1], [3, 1], [3, 0], [2, 0], [2, 1], [1, 1], [0, 1]])
    """
    model = ctx.model
    group = np.asarray(group, dtype=np.int64)
    tau = model.horizon
    table = plan.separation_table()
    # Integer hinges cancel exactly: edit the team's table and undo, instead of copying it.
    in_place = table.exact
    if not in_place:
        table = table.copy()
    cells = plan.cells.copy()
    for j in group:
        table.add(cells[j], -1.0)
    hard = None
    if any(model.partners[j].size for j in group):
        hard = np.full((len(cells), tau + 1), HARD_WEIGHT)
        hard[group] = 0.0
    new_nodes = np.empty((len(group), tau + 1), dtype=np.int64)
    new_costs = np.empty(len(group))
    where = {int(j): i for i, j in enumerate(group)}
    pending = set(where)
    placed: list[int] = []
    placed_cost, searches = 0.0, 0
    rest = float(ctx.lower[group].sum())
    timed = ctx.rule == "time"
    ok = True
    while pending and ok:
        j = first if first in pending else _next_agent(ctx, pending)
        pending.discard(j)
        rest -= float(ctx.lower[j])
        # The most j may cost while the group can still come in under the budget.
        cap = budget - placed_cost - rest - COST_TOLERANCE
        found = None
        # At the deadline the round is abandoned: the time limit is a promise.
        if cap >= ctx.lower[j] - COST_TOLERANCE and not ctx.deadline.expired():
            teg = ctx.tegs[j]
            if timed:
                # Integer costs: arriving by floor(cap) covers every path that can still pay.
                limit = tau if math.isinf(cap) else min(tau, int(math.floor(cap)))
                horizons = sorted({min(own_horizon(teg), limit), limit})
            else:
                horizons = [tau]
            for a in horizons:
                searches += 1
                found = _search(ctx, table, cells, hard, j, a, jitter)
                if found is not None:
                    break
        if found is None or found[1] > cap:
            ok = False
            break
        i = where[j]
        new_nodes[i], new_costs[i] = found
        placed_cost += found[1]
        cells[j] = model.graph.cells[found[0]]
        table.add(cells[j])
        placed.append(j)
        if hard is not None:
            hard[j] = HARD_WEIGHT
    if in_place:
        for j in placed:
            table.add(cells[j], -1.0)
        for j in group:
            table.add(plan.cells[j])
    if not ok:
        return Replanned(None, None, searches)
    return Replanned(new_nodes, new_costs, searches)


def _search(ctx, table, cells, hard, j: int, a: int, jitter: bool):
    """Agent ``j``'s cheapest path arriving by ``a`` violating nothing, as ``(nodes, cost)``, or None.

    Only the rows the kernel reads are priced: every node up to ``a``, the
    goal beyond (the agent waits there).
    """
    model, teg = ctx.model, ctx.tegs[j]
    shape = table.shape_node
    base = table.node.reshape(shape)
    node = np.zeros(shape)
    np.multiply(base[: a + 1], HARD_WEIGHT, out=node[: a + 1])
    node[a + 1 :, teg.goal] = HARD_WEIGHT * base[a + 1 :, teg.goal]
    if hard is not None and model.partners[j].size:
        add_communication(node, model, cells, j, hard)
    if jitter and JITTER and ctx.settings.jitter > 0:
        # One random price per cell (below `jitter` over a path): ties between routes break.
        node[: a + 1] += (ctx.settings.jitter / (a + 1)) * ctx.rng.random(shape[1])
    edge = table.edges(HARD_WEIGHT, [])
    trial = cheapest_path(
        teg,
        ctx.rule,
        node_penalty=node,
        edge_penalty=edge,
        arrive_by=a if a < model.horizon else None,
    )
    if not trial.found:
        return None
    cost = unpriced_cost(model, trial, teg.goal, ctx.rule)
    return None if cost is None else (trial.nodes, cost)


def _next_agent(ctx: Context, pending: set[int]) -> int:
    """A pending agent at random, among those with the most partners already placed.

    Without communication constraints every pending agent ties: a random
    order, as MAPF-LNS replans. With them, an agent put back after a partner
    can follow it, where one put back first may leave no room for it.
    """
    candidates = sorted(pending)
    partners = ctx.model.partners
    placed = np.array([sum(int(l) not in pending for l in partners[j]) for j in candidates])
    best = np.flatnonzero(placed == placed.max())
    return candidates[int(ctx.rng.choice(best))]


class _Adaptive:
    """Roulette weights over a few arms, each moved by ``REACTION`` towards its last score."""

    def __init__(self, arms: int) -> None:
        self.weights = np.ones(arms)

    def draw(self, rng: np.random.Generator) -> int:
        return int(rng.choice(len(self.weights), p=self.weights / self.weights.sum()))

    def update(self, arm: int, score: float) -> None:
        w = (1.0 - REACTION) * self.weights[arm] + REACTION * score
        self.weights[arm] = max(FLOOR, w)


def neighbourhood_search(
    ctx: Context,
    plan: TeamPaths,
    weights: PairWeights | np.ndarray | float,
    alone: np.ndarray,
    *,
    patience: int,
) -> TeamPaths:
    """Improve the valid ``plan`` in place by rounds of destroy and replan (module docstring).

    Stops at the deadline, after ``patience`` rounds in a row without a
    cheaper plan (at most :data:`PATIENCE_PER_AGENT` per agent: a small team
    has few neighbourhoods, each one the whole team), or when every agent
    costs its own lower bound. Each round
    that lowers the cost is one history record, phase ``"lns"`` (rounds of
    equal cost are kept unrecorded: :data:`ACCEPT_EQUAL`).

    Parameters
    ----------
    ctx : Context
        The horizon's state: bounds (``ctx.lower``), rng, deadline, history.
    plan : TeamPaths
        A plan without violations, improved in place.
    weights : PairWeights, (K, K, T + 1) float array or float
        The consensus weights (only their largest value is recorded).
    alone : (K, T + 1) int array
        Each agent's own cheapest path, as graph nodes (``blockers``).
    patience : int
        Rounds in a row without improvement after which the search stops, ``>= 1``.

    Returns
    -------
    TeamPaths
        ``plan`` itself, still valid, no costlier.

    Examples
    --------
    Two agents each wait a step for nothing; the search takes both waits back.

    >>> import inspect
    >>> from dpcopt.deadline import Deadline
    >>> from dpcopt.dpc import solve_dpc
    >>> from dpcopt.dpc.loop import Context, TeamPaths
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
    >>> late = np.concatenate([own[:, :1], own[:, :-1]], axis=1)
    >>> plan = TeamPaths(model, late, model.graph.nodes(s.goals), s.cost)
    >>> plan.costs.tolist(), neighbourhood_search(ctx, plan, 0.0, own, patience=20).costs.tolist()
    ([3.0, 3.0], [2.0, 2.0])
    >>> ctx.history[-1]["phase"], ctx.history[-1]["best_cost"]
    ('lns', 4.0)
    """
    k_all = plan.nodes.shape[0]
    if k_all == 0:
        return plan
    if isinstance(weights, PairWeights):
        wmax = weights.max()
    else:
        wmax = float(np.max(weights)) if np.size(weights) else 0.0
    sizes = sorted({min(n, k_all) for n in SIZES})
    destroys, by_size = _Adaptive(len(DESTROYS)), _Adaptive(len(sizes))
    picker = _Destroyer(ctx, plan, alone)
    fails = 0
    patience = min(patience, PATIENCE_PER_AGENT * k_all)
    while fails < patience and not ctx.deadline.expired():
        if (plan.costs <= ctx.lower + COST_TOLERANCE).all():
            break  # every agent at its own bound: the plan is optimal
        h, s = destroys.draw(ctx.rng), by_size.draw(ctx.rng)
        group, seed = picker.pick(DESTROYS[h], sizes[s])
        old = float(plan.costs[group].sum())
        slack = (1.0 if ctx.rule == "time" else 2 * COST_TOLERANCE) if ACCEPT_EQUAL else 0.0
        out = reinsert_group(ctx, plan, group, budget=old + slack, first=seed)
        gain = 0.0
        if out.nodes is not None and out.costs.sum() < old - COST_TOLERANCE + slack:
            trial = plan.cells.copy()
            trial[group] = ctx.model.graph.cells[out.nodes]
            if not pair_violations(ctx.model, trial, rows=group).any():
                gain = max(0.0, old - float(out.costs.sum()))
                for i, j in enumerate(group):
                    plan.set_agent(int(j), out.nodes[i])
                # A plateau move can "gain" a rounding error: only a real drop counts,
                # else two equal plans could reset the patience forever.
                gain = gain if gain > COST_TOLERANCE else 0.0
                if gain > 0:
                    ctx.record(plan, 0.0, wmax, "lns", len(group))
        score = gain / max(1, out.searches)
        destroys.update(h, score)
        by_size.update(s, score)
        fails = 0 if gain > 0 else fails + 1
    return plan


PATIENCE_PER_AGENT = 10
"""The most failed rounds in a row per agent: on the three 4-agent examples 200
rounds took 1-2 s and ended at the same optimal plans as 40 rounds."""


class _Destroyer:
    """The neighbourhood heuristics of :data:`DESTROYS` on one plan (read at each pick)."""

    def __init__(self, ctx: Context, plan: TeamPaths, alone: np.ndarray) -> None:
        self.ctx, self.plan, self.alone = ctx, plan, alone
        graph = ctx.model.graph
        degree = (graph.neighbors[:, 1:] >= 0).sum(axis=1)
        self.intersections = np.flatnonzero(degree > 2)
        self.crossing = set(self.intersections.tolist())
        self.tabu: set[int] = set()
        self._hops: dict[int, np.ndarray] = {}
        # Cells whose occupant conflicts with one at the centre: nearer than r (the cell itself).
        offsets = ctx.model.node_offsets if ctx.model.separation > 0 else np.zeros((1, 2), int)
        self.offsets = offsets.reshape(-1, 2)
        self._order: np.ndarray | None = None

    def pick(self, kind: str, size: int) -> tuple[np.ndarray, int | None]:
        """The group (sorted) and the agent it was built around (put back first), if any."""
        self._order = None  # the plan may have changed: rebuild the visitors' index on demand
        if kind == "walk":
            group = self._walk(size)
        elif kind == "blockers":
            group = self._blockers(size)
        elif kind == "intersection":
            group = self._intersection(size)
        else:
            group = list(self.ctx.rng.choice(len(self.plan.nodes), size=size, replace=False))
        seed = int(group[0]) if group and kind in ("walk", "blockers") else None
        return self._fill(group, size), seed

    def _fill(self, group: list[int], size: int) -> np.ndarray:
        """Top the group up with random agents (a walk or an intersection may find too few)."""
        k_all = len(self.plan.nodes)
        chosen = list(dict.fromkeys(int(j) for j in group))[:size]
        if len(chosen) < size:
            others = np.setdiff1d(np.arange(k_all), chosen)
            extra = self.ctx.rng.choice(others, size=size - len(chosen), replace=False)
            chosen += [int(j) for j in extra]
        return np.array(sorted(chosen), dtype=np.int64)

    def _visitors(self, v: int) -> np.ndarray:
        """The agents whose paths use a cell in conflict with node ``v``, at any step."""
        nodes = self.plan.nodes
        if self._order is None:
            self._order = np.argsort(nodes, axis=None, kind="stable")
            self._sorted = nodes.ravel()[self._order]
        graph = self.ctx.model.graph
        xy = graph.cells[v][None, :] + self.offsets
        h, w = graph.index.shape
        xy = xy[(xy[:, 0] >= 0) & (xy[:, 0] < w) & (xy[:, 1] >= 0) & (xy[:, 1] < h)]
        near = graph.index[xy[:, 1], xy[:, 0]]
        near = near[near >= 0]
        lo = np.searchsorted(self._sorted, near, side="left")
        hi = np.searchsorted(self._sorted, near, side="right")
        hits = [self._order[a:b] for a, b in zip(lo.tolist(), hi.tolist()) if b > a]
        if not hits:
            return np.zeros(0, dtype=np.int64)
        return np.unique(np.concatenate(hits) // nodes.shape[1])

    def _hops_to_goal(self, k: int) -> np.ndarray:
        """Fewest moves from every node to agent ``k``'s goal (inf off its window)."""
        hit = self._hops.get(k)
        if hit is None:
            teg = self.ctx.tegs[k]
            hit = np.full(teg.graph.num_nodes, np.inf)
            hit[teg.window] = teg.horizon - teg.latest
            self._hops[k] = hit
        return hit

    def _delayed(self) -> int | None:
        """The most delayed agent not in the tabu list (cleared when it holds them all)."""
        delay = self.plan.costs - self.ctx.lower
        free = np.flatnonzero(delay > COST_TOLERANCE)
        if len(free) == 0:
            return None
        pool = [k for k in free.tolist() if k not in self.tabu]
        if not pool:
            self.tabu.clear()
            pool = free.tolist()
        top = max(delay[k] for k in pool)
        best = [k for k in pool if delay[k] >= top - COST_TOLERANCE]
        k = int(self.ctx.rng.choice(best))
        self.tabu.add(k)
        return k

    def _walk(self, size: int) -> list[int]:
        ctx, plan = self.ctx, self.plan
        k = self._delayed()
        if k is None:
            return []
        group = [k]
        graph = ctx.model.graph
        hops = self._hops_to_goal(k)
        cost = plan.costs[k]
        tau = ctx.model.horizon
        timed = ctx.rule == "time"
        for _ in range(WALKS):
            if len(group) >= size:
                break
            t = int(ctx.rng.integers(0, max(1, min(int(cost), tau))))
            v = int(plan.nodes[k, t])
            while t < tau and len(group) < size:
                nxt = graph.neighbors[v]
                nxt = nxt[nxt >= 0]
                # A step that can still reach the goal sooner than k does now.
                ok = t + 1 + hops[nxt] < cost if timed else t + 1 + hops[nxt] <= tau
                nxt = nxt[ok]
                if len(nxt) == 0:
                    break
                v, t = int(ctx.rng.choice(nxt)), t + 1
                for j in ctx.rng.permutation(self._visitors(v)).tolist():
                    if j not in group:
                        group.append(int(j))
        for j in ctx.model.partners[k].tolist():  # under communication: its partners too
            if len(group) < size and j not in group:
                group.append(int(j))
        return group

    def _blockers(self, size: int) -> list[int]:
        ctx, plan = self.ctx, self.plan
        delay = plan.costs - ctx.lower
        free = np.flatnonzero(delay > COST_TOLERANCE)
        if len(free) == 0:
            return []
        k = int(ctx.rng.choice(free))
        trial = plan.cells.copy()
        trial[k] = ctx.model.graph.cells[self.alone[k]]
        blocked = pair_violations(ctx.model, trial, rows=np.array([k]))[0].any(axis=1)
        d = plan.cells - plan.cells[k][None]
        near = (d * d).sum(axis=2).min(axis=1).astype(float)
        near += ctx.rng.random(len(near))  # ties at random
        near[blocked] = -1.0
        near[k] = -2.0
        return np.argsort(near)[:size].tolist()

    def _intersection(self, size: int) -> list[int]:
        ctx = self.ctx
        graph = ctx.model.graph
        nodes = self.intersections if len(self.intersections) else np.arange(graph.num_nodes)
        start = int(ctx.rng.choice(nodes))
        seen, queue, group = {start}, [start], []
        while queue and len(group) < size:
            v = queue.pop(0)
            if not self.crossing or v in self.crossing:
                for j in ctx.rng.permutation(self._visitors(v)).tolist():
                    if j not in group:
                        group.append(int(j))
            for u in graph.neighbors[v, 1:].tolist():
                if u >= 0 and u not in seen:
                    seen.add(u)
                    queue.append(u)
        return group
