"""The team's exact optimum under a cost budget, by a DP over joint states.

For a handful of tightly coupled agents (a formation whose members must all
stay within ``pi`` of each other), the joint states that a plan of cost
``<= budget`` can pass through are few, while the MILP's relaxation is weak.
This DP is the team version of the pair kernel (:mod:`dpcopt.bounds.pair`):
over the time steps, the least cost of reaching each joint state (one node
per agent), the agents expanded one after another and filtered by the pair
rules (:class:`formulations.joint_rules.PairRules`), equal states merged at
their least cost. A state is kept only while its cost so far plus every
agent's cheapest cost to go stays within the budget (the A* bound), and
each agent is held to its graph capped at its bound alone plus the team's
slack (:func:`formulations.budget.capped_graphs`).

Under ``time`` an agent has a *done* slot (at its goal for good, entered
for free from the goal): it pays 1 per step until it is done, the cost of
:mod:`dpcopt.paths`. The DP is exact: the least cost of a final state is
the team's optimum when it is ``<= budget``; no final state proves that
every plan costs more than the budget. Past ``max_states`` joint states at
one step (or the deadline) the answer is undecided.

Examples
--------
Two agents swapping the ends of a 3-by-2 grid: one steps aside, 2 more than
the independent bound 4.

>>> from dpcopt.scenario import Agent, GridMap, Scenario
>>> from dpcopt.graph import time_expanded_graphs
>>> from dpcopt.single import independent_paths
>>> s = Scenario(grid=GridMap.empty(3, 2), agents=(Agent("a", (0, 0), (2, 0)),
...     Agent("b", (2, 0), (0, 0))), moves=4, cost="time", horizon=4, separation=1.0)
>>> tegs = time_expanded_graphs(s, 4)
>>> alone = independent_paths(s, tegs)[1]
>>> out = joint_optimum(s, tegs, alone, 10.0)
>>> out.cost, out.paths.shape
(6.0, (2, 5, 2))
>>> joint_optimum(s, tegs, alone, 5.0).cost  # nothing within 5
inf
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from dpcopt.deadline import Deadline
from dpcopt.graph import TimeExpandedGraph
from dpcopt.scenario import Scenario
from formulations.budget import COST_TOLERANCE, capped_graphs
from formulations.joint_rules import PairRules, distinct

__all__ = ["JointOptimum", "joint_optimum", "MAX_DP_STATES"]

MAX_DP_STATES = 300_000  # joint states kept at one step
MAX_DP_STORED = 4_000_000  # joint states kept over all steps (for the plan), at most
CHUNK = 20_000  # joint states expanded at once (bounds the memory of the candidates)


@dataclass(frozen=True)
class JointOptimum:
    """The answer of :func:`joint_optimum`.

    Attributes
    ----------
    cost : float or None
        The team's optimal cost when it is within the budget; ``inf`` when every plan
        costs more than the budget (or there is none); ``None`` when undecided.
    paths : numpy.ndarray or None
        With a finite ``cost``, an optimal plan as ``(K, tau + 1, 2)`` cells.
    states : int
        The most joint states held at one step.

    Raises
    ------
    ValueError
        If ``paths`` is given exactly when ``cost`` is not finite.

    Examples
    --------
    >>> JointOptimum(math.inf, None, 3).cost
    inf
    >>> JointOptimum(None, np.zeros((1, 1, 2)), 3)
    Traceback (most recent call last):
    ...
    ValueError: paths come with a finite cost only
    """

    cost: float | None
    paths: np.ndarray | None
    states: int

    def __post_init__(self) -> None:
        finite = self.cost is not None and math.isfinite(self.cost)
        if (self.paths is not None) != finite:
            raise ValueError("paths come with a finite cost only")


def joint_optimum(
    scenario: Scenario,
    tegs: tuple[TimeExpandedGraph, ...],
    alone: np.ndarray,
    budget: float,
    *,
    max_states: int = MAX_DP_STATES,
    deadline: Deadline | None = None,
) -> JointOptimum:
    """The team's least cost if it is ``<= budget``, by the joint DP of the module docstring.

    Parameters
    ----------
    scenario : Scenario
        The scenario (cost rule, separation and its check, communication windows).
    tegs : tuple of TimeExpandedGraph
        The horizon-pruned graphs, one per agent.
    alone : numpy.ndarray
        Shape ``(K,)``: each agent's cheapest cost alone at this horizon.
    budget : float
        Only plans of total cost ``<= budget`` (plus
        :data:`formulations.budget.COST_TOLERANCE`) are searched.
    max_states : int
        Give up (``cost=None``) when one step holds more joint states (or all the
        steps more than :data:`MAX_DP_STORED`).
    deadline : Deadline, optional
        Checked at every step and agent; when it has run out, ``cost=None``.

    Returns
    -------
    JointOptimum
        The optimum and a plan, ``inf`` (nothing within the budget) or undecided.

    Examples
    --------
    >>> from dpcopt.scenario import Agent, GridMap, Scenario
    >>> from dpcopt.graph import time_expanded_graphs
    >>> from dpcopt.single import independent_paths
    >>> s = Scenario(grid=GridMap.empty(3, 3), agents=(Agent("a", (0, 0), (2, 2)),
    ...     Agent("b", (2, 2), (0, 0))), moves=8, cost="distance", horizon=4,
    ...     separation=1.0)
    >>> tegs = time_expanded_graphs(s, 4)
    >>> alone = independent_paths(s, tegs)[1]
    >>> round(joint_optimum(s, tegs, alone, 20.0).cost - float(alone.sum()), 4)
    1.1716
    """
    alone = np.asarray(alone, dtype=float)
    k_count = len(tegs)
    slack = float(budget) - float(alone.sum())
    if slack < -COST_TOLERANCE:
        return JointOptimum(math.inf, None, 0)
    capped = capped_graphs(scenario, tegs, alone + max(slack, 0.0))
    graphs = capped.graphs
    if any(g.is_empty for g in graphs):
        return JointOptimum(math.inf, None, 0)
    graph = graphs[0].graph
    tau, n = graphs[0].horizon, graph.num_nodes
    timed = scenario.cost == "time"
    goals = np.array([g.goal for g in graphs], dtype=np.int64)
    # Node n is the done slot (time rule): at the goal for good. Move slot m_count enters it.
    m_count = graph.num_moves
    nb = np.full((n + 1, m_count + 1), -1, dtype=np.int64)
    nb[:n, :m_count] = graph.neighbors
    step = np.append(graph.move_cost(scenario.cost), 0.0)  # entering / staying done is free
    if timed:
        to_go = [np.append(graph.hops_from(np.array([g]))[0], 0).astype(float) for g in goals]
    else:
        to_go = [np.append(graph.lengths_from(np.array([g]))[0], np.inf) for g in goals]
    expand = _Expander(scenario, capped, to_go, nb, step)
    rules = expand.rules
    pos = np.array([[g.start for g in graphs]], dtype=np.int64)
    if not rules.start_ok(graph.cells[pos[0]]):
        return JointOptimum(math.inf, None, 1)
    value = np.zeros(1)
    top = float(budget) + COST_TOLERANCE
    limits = scenario.communication_limits(tau)
    static = not timed and bool((limits == limits[:1]).all()) and float(n + 1) ** k_count < 2.0**62
    seen = _Seen(n + 1) if static else None
    if seen is not None:
        seen.improves(pos, value)
    best = (math.inf, 0, 0)
    if static and (pos == goals[None, :]).all():
        best = (0.0, 0, 0)
        top = COST_TOLERANCE
    parents: list[np.ndarray] = []
    layers = [pos]
    stored = 1
    peak = 1
    for t in range(tau):
        pieces = []
        for lo in range(0, len(pos), CHUNK):  # memory: one chunk's candidates at a time
            if deadline is not None and deadline.expired():
                return JointOptimum(None, None, peak)
            piece = expand.advance(pos[lo : lo + CHUNK], value[lo : lo + CHUNK], t, top)
            keep = distinct(piece[0], None, n + 1, value=piece[1])
            pieces.append((piece[0][keep], piece[1][keep], piece[2][keep] + lo))
        new = np.concatenate([p[0] for p in pieces])
        cost = np.concatenate([p[1] for p in pieces])
        parent = np.concatenate([p[2] for p in pieces])
        if len(parent) == 0:  # no state goes on: the best plan so far (if any) is the optimum
            break
        first = distinct(new, None, n + 1, value=cost)
        new, cost, parent = new[first], cost[first], parent[first]
        if seen is not None:  # drop states reached before at no more cost (see below)
            fresh = seen.improves(new, cost)
            new, cost, parent = new[fresh], cost[fresh], parent[fresh]
            at_goal = (new == goals[None, :]).all(axis=1)
            if at_goal.any():
                i = int(np.flatnonzero(at_goal)[np.argmin(cost[at_goal])])
                if cost[i] < best[0]:
                    best = (float(cost[i]), t + 1, i)
                    top = min(top, best[0] + COST_TOLERANCE)
        pos, value = new, cost
        peak = max(peak, len(pos))
        stored += len(pos)
        if len(pos) > max_states or stored > MAX_DP_STORED:
            return JointOptimum(None, None, peak)
        parents.append(parent.astype(np.int32))  # kept for every step: half the memory
        layers.append(pos.astype(np.int32))
        if len(pos) == 0:
            break
    if seen is not None:
        if not math.isfinite(best[0]):
            return JointOptimum(math.inf, None, peak)
        cost_found, reached, index = best
    else:
        final = ((pos == goals[None, :]) | (pos == n)).all(axis=1)
        if len(layers) <= tau or not final.any():
            return JointOptimum(math.inf, None, peak)
        index = int(np.flatnonzero(final)[np.argmin(value[final])])
        cost_found, reached = float(value[index]), tau
    nodes = np.tile(goals, (tau + 1, 1))
    for t in range(reached, 0, -1):
        nodes[t] = layers[t][index]
        index = int(parents[t - 1][index])
    nodes[0] = layers[0][index]
    nodes = np.where(nodes == n, goals[None, :], nodes)
    return JointOptimum(cost_found, graph.cells[nodes.T].astype(np.int64), peak)


class _Expander:
    """One step of the DP for a chunk of joint states: the agents moved one after another."""

    def __init__(self, scenario, capped, to_go, nb, step) -> None:
        graphs = capped.graphs
        self.graphs, self.move_ok, self.to_go = graphs, capped.move_ok, to_go
        graph = graphs[0].graph
        self.n, self.m_count = graph.num_nodes, graph.num_moves
        self.k_count = len(graphs)
        self.goals = np.array([g.goal for g in graphs], dtype=np.int64)
        timed = scenario.cost == "time"
        self.rules = PairRules(scenario, graph, graphs[0].horizon)
        self.need_old = self.rules.r > 0 and not self.rules.motion  # the swap rule only
        self.tables = []
        for k in range(self.k_count):
            table = nb.astype(np.int32)
            if timed:
                table[self.goals[k], self.m_count] = self.n  # enter done
                table[self.n, self.m_count] = self.n  # stay done
            self.tables.append(table)
        waits = np.arange(self.m_count + 1) < self.m_count
        self.paid = np.where(waits, 1.0, 0.0) if timed else step
        # deltas[k][v, m]: what move m from v adds to cost so far + cost to go (inf: illegal).
        self.deltas = []
        for k, table in enumerate(self.tables):
            with np.errstate(invalid="ignore"):
                delta = self.paid[None, :] + to_go[k][table] - to_go[k][:, None]
            delta[(table < 0) | np.isnan(delta)] = np.inf
            if self.move_ok[k] is not None:
                delta[: self.n, : self.m_count][~self.move_ok[k]] = np.inf
            self.deltas.append(delta)
        # moves as the pair rules see them: entering or staying done is a wait
        self.physical_move = np.append(np.arange(self.m_count), 0).astype(np.int32)

    def advance(self, pos: np.ndarray, value: np.ndarray, t: int, top: float) -> tuple:
        """``(nodes, cost, parent)`` at ``t + 1`` of the states ``pos`` at ``t`` (within ``top``)."""
        n, goals, to_go = self.n, self.goals, self.to_go
        parent = np.arange(len(pos), dtype=np.int32)
        new, cost = pos.astype(np.int32), value.copy()
        moves = np.zeros((len(pos), self.k_count), dtype=np.int32)
        rest = sum(to_go[k][pos[:, k]] for k in range(self.k_count))
        slack = top - cost - rest  # what the A* bound leaves
        for k in range(self.k_count):
            src = new[:, k]
            cand = self.tables[k][src]  # (S, M + 1)
            delta = self.deltas[k][src]
            # reach at t + 1, then the done slot (always), then -1 (illegal: never)
            reach = np.concatenate([self.graphs[k].reach[t + 1], [True, False]])
            ok = (delta <= slack[:, None]) & reach[cand]
            s_idx, m_idx = np.nonzero(ok)
            node_k = cand[s_idx, m_idx]
            if k:  # the pair rules on physical cells: the done slot is the goal, a wait
                keep = self.rules.pair_ok(
                    _physical(pos[parent[s_idx]], goals, n) if self.need_old else None,
                    _physical(new[s_idx, :k], goals[:k], n),
                    moves[s_idx, :k],
                    k,
                    np.where(node_k == n, goals[k], node_k),
                    self.physical_move[m_idx],
                    t + 1,
                )
                s_idx, m_idx, node_k = s_idx[keep], m_idx[keep], node_k[keep]
            slack = slack[s_idx] - delta[s_idx, m_idx]
            cost = cost[s_idx] + self.paid[m_idx]
            parent, new, moves = parent[s_idx], new[s_idx], moves[s_idx]
            new[:, k] = node_k
            moves[:, k] = self.physical_move[m_idx]
        return new, cost, parent


def _physical(nodes: np.ndarray, goals: np.ndarray, n: int) -> np.ndarray:
    """The grid nodes of joint states: the done slot ``n`` is the agent's goal."""
    done = nodes == n
    return np.where(done, goals[None, : nodes.shape[1]], nodes) if done.any() else nodes


class _Seen:
    """The least cost at which each joint state was reached so far, at any step.

    Under ``distance`` with communication limits that do not change over the
    horizon, a joint wait is free and keeps every rule, so a state reached at
    step ``t`` at cost ``c`` is at least as good as the same state at a later
    step at cost ``>= c``: the later one is dropped. (Its moves one step later
    are moves the earlier one had: every node reachable at the later step is
    reachable at the earlier one and still reaches its goal in time.) Each step
    then holds only the states reached for the first time or more cheaply.
    """

    def __init__(self, n_nodes: int) -> None:
        self.n_nodes = n_nodes
        self.keys = np.zeros((0,), dtype=np.int64)
        self.cost = np.zeros(0)

    def improves(self, pos: np.ndarray, cost: np.ndarray) -> np.ndarray:
        """Which states improve on the table (which is updated with them)."""
        keys = _key(pos, self.n_nodes)
        where = np.searchsorted(self.keys, keys)
        hit = where < len(self.keys)
        hit[hit] = self.keys[where[hit]] == keys[hit]
        fresh = np.ones(len(keys), dtype=bool)
        fresh[hit] = cost[hit] < self.cost[where[hit]] - 1e-9
        self.cost[where[hit & fresh]] = cost[hit & fresh]
        add = fresh & ~hit
        if add.any():
            keys_all = np.concatenate([self.keys, keys[add]])
            cost_all = np.concatenate([self.cost, cost[add]])
            order = np.argsort(keys_all, kind="stable")
            self.keys, self.cost = keys_all[order], cost_all[order]
        return fresh


def _key(pos: np.ndarray, n_nodes: int) -> np.ndarray:
    """One int64 per joint state (the caller checks that ``n_nodes ** K`` fits)."""
    key = np.zeros(len(pos), dtype=np.int64)
    for k in range(pos.shape[1] - 1, -1, -1):
        key = key * n_nodes + pos[:, k]
    return key
