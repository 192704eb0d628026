"""Exact feasibility of one cost allocation by a joint search over the agents' capped graphs.

The ``budget`` search (:mod:`formulations.search`) asks, for an allocation
of extra cost, whether some plan gives every agent ``k`` a cost of at most
``cap_k``. The MILP answers that, but on tightly coupled teams (a formation
whose members must all stay within ``pi`` of each other) its relaxation is
weak and HiGHS can spend minutes at the root. The same question is answered
here combinatorially, as the low level of ICTS (Sharon et al., "The
increasing cost tree search for optimal multi-agent pathfinding", AIJ 2013)
does: a breadth-first sweep over the time steps of the *joint* states, each
agent restricted to its cost-capped graph (:func:`formulations.budget.capped_graphs`).

A joint state at step ``t`` is one node per agent and, under ``distance``,
the cost each has spent so far (the cost rule's own arithmetic: waits are
free, a move costs its length). Under ``time`` no spent cost is needed: an
agent of cap ``c`` is at a node with ``t + hops(v, goal) <= c`` while
``t <= c`` and at its goal afterwards, which is exactly a path of cost
``<= c`` (the cost is the step of the last arrival). A step expands the
agents one after another (each by its moves, filtered by its cap and by
separation and communication with the agents already moved), then merges
equal states. Every constraint of the contract is checked between every
pair: separation ``>= r`` at the steps, during the steps (``motion``: the
straight-line motions; ``steps``: swaps), and communication ``<= pi(t)``.

The sweep is exact: it finds a plan (returned, so the caller can validate
it) or proves that none exists. Joint states can be many; past
``max_states`` at one step the answer is ``None`` (undecided), and the
caller falls back to the MILP.

Examples
--------
Two agents swapping the ends of a 3-by-2 grid: at their straight costs they
collide; one of them may step aside at 2 more.

>>> from dpcopt.scenario import Agent, GridMap, Scenario
>>> from dpcopt.graph import time_expanded_graphs
>>> s = Scenario(grid=GridMap.empty(3, 2), agents=(Agent("a", (0, 0), (2, 0)),
...     Agent("b", (2, 0), (0, 0))), moves=4, cost="time", horizon=4, separation=1.0)
>>> tegs = time_expanded_graphs(s, 4)
>>> joint_feasible(s, tegs, np.array([2.0, 2.0])).verdict
False
>>> out = joint_feasible(s, tegs, np.array([2.0, 4.0]))
>>> out.verdict, out.paths.shape
(True, (2, 5, 2))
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

__all__ = ["JointVerdict", "joint_feasible", "MAX_JOINT_STATES"]

MAX_JOINT_STATES = 400_000  # joint states kept at one step (and candidates of one expansion x 8)


@dataclass(frozen=True)
class JointVerdict:
    """The answer of :func:`joint_feasible`.

    Attributes
    ----------
    verdict : bool or None
        ``True``: a plan within the caps exists (``paths``); ``False``: none exists;
        ``None``: undecided (too many joint states, or the deadline ran out).
    paths : numpy.ndarray or None
        With ``verdict`` True, the plan as ``(K, tau + 1, 2)`` cells ``(x, y)``.
    states : int
        The most joint states held at one step.

    Raises
    ------
    ValueError
        If ``paths`` is given exactly when ``verdict`` is not True.

    Examples
    --------
    >>> JointVerdict(False, None, 12).states
    12
    >>> JointVerdict(False, np.zeros((1, 1, 2)), 1)
    Traceback (most recent call last):
    ...
    ValueError: paths come with verdict True only
    """

    verdict: bool | None
    paths: np.ndarray | None
    states: int

    def __post_init__(self) -> None:
        if (self.paths is not None) != (self.verdict is True):
            raise ValueError("paths come with verdict True only")


def _allowed(teg: TimeExpandedGraph, cap: float) -> np.ndarray:
    """``(tau + 1, N)``: where the agent may be at each step, under the ``time`` rule."""
    allowed = teg.reach.copy()
    late = np.arange(teg.horizon + 1) > math.floor(cap + COST_TOLERANCE)
    allowed[late, teg.goal] = True  # past its cap the agent is at its goal for good
    return allowed


def joint_feasible(
    scenario: Scenario,
    tegs: tuple[TimeExpandedGraph, ...],
    caps: np.ndarray,
    *,
    max_states: int = MAX_JOINT_STATES,
    deadline: Deadline | None = None,
) -> JointVerdict:
    """Whether some plan gives every agent ``k`` a cost ``<= caps[k]``, by a joint search.

    Parameters
    ----------
    scenario : Scenario
        The scenario (cost rule, separation and its check, communication windows).
    tegs : tuple of TimeExpandedGraph
        The horizon-pruned graphs, one per agent (as
        :func:`dpcopt.graph.time_expanded_graphs` gives them); they are capped here.
    caps : numpy.ndarray
        Shape ``(K,)``: each agent's cost cap, in the scenario's cost units
        (:data:`formulations.budget.COST_TOLERANCE` of slack).
    max_states : int
        Give up (verdict ``None``) when one step holds more joint states, or one
        agent's expansion more than eight times as many candidates.
    deadline : Deadline, optional
        Checked at every step; when it has run out the verdict is ``None``.

    Returns
    -------
    JointVerdict
        The verdict, a plan when there is one, and the peak number of states.

    Examples
    --------
    Three agents in a 4-by-1 corridor cannot reorder themselves:

    >>> from dpcopt.scenario import Agent, GridMap, Scenario
    >>> from dpcopt.graph import time_expanded_graphs
    >>> s = Scenario(grid=GridMap.empty(4, 1), agents=(Agent("a", (0, 0), (1, 0)),
    ...     Agent("b", (2, 0), (3, 0)), Agent("c", (3, 0), (2, 0))), moves=4,
    ...     cost="time", horizon=6, separation=1.0)
    >>> joint_feasible(s, time_expanded_graphs(s, 6), np.full(3, 6.0)).verdict
    False
    """
    caps = np.asarray(caps, dtype=float)
    k_count = len(tegs)
    capped = capped_graphs(scenario, tegs, caps)
    graphs = capped.graphs
    if any(g.is_empty for g in graphs):
        return JointVerdict(False, None, 0)
    graph = graphs[0].graph
    tau = graphs[0].horizon
    nb = graph.neighbors
    n_nodes = graph.num_nodes
    if scenario.cost == "time":
        allowed = [_allowed(g, caps[k]) for k, g in enumerate(graphs)]
        to_go = None
    else:
        allowed = [g.reach for g in graphs]
        to_go = [graph.lengths_from(np.array([g.goal]))[0] for g in graphs]
    # Spent cost as an exact integer: (orthogonal moves) * (tau + 1) + (diagonal moves).
    diagonal = np.abs(graph.offsets).sum(axis=1) == 2
    units = np.where(diagonal, 1, np.where(graph.offsets.any(axis=1), tau + 1, 0))
    rules = PairRules(scenario, graph, tau)
    pos = np.array([[g.start for g in graphs]], dtype=np.int64)
    if not rules.start_ok(graph.cells[pos[0]]):
        return JointVerdict(False, None, 1)
    code = np.zeros((1, k_count), dtype=np.int64)
    parents: list[np.ndarray] = []
    layers = [pos]
    peak = 1
    for t in range(tau):
        if deadline is not None and deadline.expired():
            return JointVerdict(None, None, peak)
        parent = np.arange(len(pos))
        new, new_code = pos.copy(), code.copy()
        moves = np.zeros((len(pos), k_count), dtype=np.int64)
        for k in range(k_count):
            src = new[:, k]
            cand = nb[src]  # (S, M)
            ok = cand >= 0
            dst = np.where(ok, cand, 0)
            ok &= allowed[k][t + 1][dst]
            if capped.move_ok[k] is not None:
                ok &= capped.move_ok[k][src]
            if to_go is not None:
                spent = _cost_of(new_code[:, k : k + 1] + units[None, :], tau)
                ok &= spent + to_go[k][dst] <= caps[k] + COST_TOLERANCE
            s_idx, m_idx = np.nonzero(ok)
            if len(s_idx) > 8 * max_states:
                return JointVerdict(None, None, peak)
            if k:  # check the pair rules before copying the states (most candidates fail)
                keep = rules.pair_ok(
                    pos[parent[s_idx]],
                    new[s_idx],
                    moves[s_idx],
                    k,
                    cand[s_idx, m_idx],
                    m_idx,
                    t + 1,
                )
                s_idx, m_idx = s_idx[keep], m_idx[keep]
            parent, new, moves, new_code = parent[s_idx], new[s_idx], moves[s_idx], new_code[s_idx]
            new[:, k] = cand[s_idx, m_idx]
            moves[:, k] = m_idx
            new_code[:, k] += units[m_idx]
            if len(parent) == 0:
                return JointVerdict(False, None, peak)
        first = distinct(new, new_code if to_go is not None else None, n_nodes)
        pos, code, parent = new[first], new_code[first], parent[first]
        peak = max(peak, len(pos))
        if len(pos) > max_states:
            return JointVerdict(None, None, peak)
        parents.append(parent)
        layers.append(pos)
    goals = np.array([g.goal for g in graphs])
    done = np.flatnonzero((pos == goals[None, :]).all(axis=1))
    if len(done) == 0:
        return JointVerdict(False, None, peak)
    index = int(done[0])
    nodes = np.zeros((tau + 1, k_count), dtype=np.int64)
    for t in range(tau, 0, -1):
        nodes[t] = layers[t][index]
        index = int(parents[t - 1][index])
    nodes[0] = layers[0][index]
    return JointVerdict(True, graph.cells[nodes.T].astype(np.int64), peak)


def _cost_of(code: np.ndarray, tau: int) -> np.ndarray:
    """The distance cost of spent codes: orthogonal moves plus sqrt(2) per diagonal."""
    return code // (tau + 1) + (code % (tau + 1)) * math.sqrt(2.0)
