"""Pairwise pruning of the budget search: two agents alone, at given costs.

If agents ``k`` and ``l`` cannot follow paths of costs ``L_k + e_k`` and
``L_l + e_l`` together while respecting the constraints *between them*,
then no plan of the whole team gives them these costs: the two-agent model
is a relaxation (the others' constraints are dropped). One small model then
rules out every allocation containing ``(e_k, e_l)`` (the pairwise pruning
of ICTS, Sharon et al. 2013, here with exact two-agent MILPs). Results are
cached per ``(k, l, e_k, e_l)``.

Only pairs that can interact are checked: a communication pair, or two
agents whose capped graphs come within reach of each other at some step.

Examples
--------
>>> from dpcopt.scenario import Agent, GridMap, Scenario, CommunicationWindow
>>> s = Scenario(grid=GridMap.empty(4, 1), agents=(Agent("a", (0, 0), (1, 0)),
...     Agent("b", (2, 0), (3, 0)), Agent("c", (3, 0), (2, 0))), moves=4,
...     communication=(CommunicationWindow(0, None, ((0, 2),), 3.0),))
>>> p = pair_scenario(s, 0, 2)
>>> p.agent_names, p.communication[0].pairs
(('a', 'c'), ((0, 1),))
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from dpcopt.graph import TimeExpandedGraph
from dpcopt.scenario import CommunicationWindow, Scenario
from formulations.levels import KEY_DIGITS, Levels

__all__ = ["pair_scenario", "interacting_pairs", "PairCache", "team_bound", "MAX_PAIR_AGENTS"]

MAX_PAIR_AGENTS = 8  # beyond this, K(K-1)/2 pair models cost more than they save
PAIR_TIME_LIMIT = 1.0  # seconds per pair model; undecided pairs prune nothing


def pair_scenario(scenario: Scenario, k: int, l: int) -> Scenario:
    """The scenario with agents ``k`` and ``l`` only (indices 0 and 1), and their constraints.

    Every communication window is kept (same steps and distance) with only the pair
    ``(0, 1)`` if it linked ``k`` and ``l``, else no pair; everything else (map, moves,
    cost, horizon, separation) is unchanged.

    Parameters
    ----------
    scenario : Scenario
        The whole team's scenario.
    k, l : int
        Agent indices into ``scenario.agents``; ``k`` becomes agent 0, ``l`` agent 1.

    Returns
    -------
    Scenario
        The two-agent scenario.

    Examples
    --------
    >>> from dpcopt.scenario import Agent, GridMap, Scenario, CommunicationWindow
    >>> s = Scenario(grid=GridMap.empty(4, 1), agents=(Agent("a", (0, 0), (1, 0)),
    ...     Agent("b", (2, 0), (3, 0)), Agent("c", (3, 0), (2, 0))), moves=4,
    ...     communication=(CommunicationWindow(0, None, ((0, 2),), 3.0),))
    >>> p = pair_scenario(s, 0, 2)
    >>> p.agent_names, p.communication[0].pairs
    (('a', 'c'), ((0, 1),))
    >>> pair_scenario(s, 1, 2).communication[0].pairs
    ()
    """
    windows = []
    for w in scenario.communication:
        pairs = tuple((0, 1) for a, b in w.pairs if {a, b} == {k, l})
        windows.append(CommunicationWindow(w.first, w.last, pairs, w.distance))
    return replace(
        scenario, agents=(scenario.agents[k], scenario.agents[l]), communication=tuple(windows)
    )


def interacting_pairs(
    scenario: Scenario, graphs: tuple[TimeExpandedGraph, ...]
) -> list[tuple[int, int]]:
    """Pairs that may constrain each other, the most entangled first.

    A pair interacts if it has a communication constraint, or if the two
    agents may come within ``r + 3`` of each other at some step; pairs are
    ordered by how many ``(step, cell, cell)`` triples are that close (a
    pair sharing a corridor rules out more allocations). Without separation
    (``scenario.separation <= 0``) only communication pairs interact.

    Parameters
    ----------
    scenario : Scenario
        The scenario (its separation and communication pairs are read).
    graphs : tuple of TimeExpandedGraph
        One (possibly cost-capped) time-expanded graph per agent, on one base graph;
        closeness is the Chebyshev distance of reachable cells at each step.

    Returns
    -------
    list of tuple of int
        Pairs ``(k, l)`` with ``k < l``, the most close triples first (ties by index).

    Examples
    --------
    >>> from dpcopt.scenario import Agent, GridMap, Scenario
    >>> from dpcopt.deadline import Deadline
    >>> from dpcopt.graph import time_expanded_graphs
    >>> from dpcopt.single import independent_paths
    >>> s = Scenario(grid=GridMap.empty(3, 2), agents=(Agent("a", (0, 0), (2, 0)),
    ...     Agent("b", (2, 0), (0, 0))), moves=4, cost="time", horizon=4, separation=1.0)
    >>> tegs = time_expanded_graphs(s, 4)
    >>> alone = independent_paths(s, tegs)[1]
    >>> interacting_pairs(s, tegs)
    [(0, 1)]
    """
    k_count = len(graphs)
    talk = {(a, b) for w in scenario.communication for a, b in w.pairs}
    reach = max(scenario.separation, 0.0) + 3.0  # two moves of length <= sqrt(2) and r
    cells = graphs[0].graph.cells
    scored = []
    for k in range(k_count):
        for l in range(k + 1, k_count):
            close = 0
            if scenario.separation > 0:
                for t in range(graphs[k].horizon + 1):
                    a, b = cells[graphs[k].reach[t]], cells[graphs[l].reach[t]]
                    close += int((np.abs(a[:, None, :] - b[None, :, :]).max(axis=2) <= reach).sum())
            if close or (k, l) in talk or (l, k) in talk:
                scored.append((-close, k, l))
    return [(k, l) for _, k, l in sorted(scored)]


class PairCache:
    """Feasibility of two agents at given extra costs, solved once each.

    Each ``(k, l, e_k, e_l)`` is one two-agent MILP (:func:`pair_scenario`, both agents
    capped at ``alone + e`` and the total fixed), solved with HiGHS through highspy; its
    verdict (``True`` a plan, ``False`` none, ``None`` undecided) is cached in ``known``.
    ``solved`` counts the models and ``solve_time`` their seconds.

    Parameters
    ----------
    scenario : Scenario
        The whole team's scenario.
    tau : int
        The horizon in steps.
    alone : numpy.ndarray
        Shape ``(K,)``: each agent's cheapest cost alone at ``tau``.
    pairs : list of tuple of int
        The pairs to check (as :func:`interacting_pairs` gives them).

    Examples
    --------
    >>> from dpcopt.scenario import Agent, GridMap, Scenario
    >>> from dpcopt.deadline import Deadline
    >>> from dpcopt.graph import time_expanded_graphs
    >>> from dpcopt.single import independent_paths
    >>> s = Scenario(grid=GridMap.empty(3, 2), agents=(Agent("a", (0, 0), (2, 0)),
    ...     Agent("b", (2, 0), (0, 0))), moves=4, cost="time", horizon=4, separation=1.0)
    >>> tegs = time_expanded_graphs(s, 4)
    >>> alone = independent_paths(s, tegs)[1]
    >>> cache = PairCache(s, 4, alone, [(0, 1)])
    >>> cache.rules_out((1.0, 0.0), Deadline(None)), cache.rules_out((2.0, 0.0), Deadline(None))
    (True, False)
    >>> cache.solved
    2
    """

    def __init__(
        self, scenario: Scenario, tau: int, alone: np.ndarray, pairs: list[tuple[int, int]]
    ):
        self.scenario, self.tau, self.alone, self.pairs = scenario, tau, alone, pairs
        self.known: dict[tuple, bool | None] = {}
        self.strikes = {pair: 0 for pair in pairs}
        self.solved = 0
        self.solve_time = 0.0

    def rules_out(self, extra: tuple[float, ...], deadline) -> bool:
        """True when some interacting pair cannot have the costs ``alone + extra``.

        Pairs that ruled out allocations before are tried first, and answers
        already known (either way) before new models. Each new model gets at
        most :data:`PAIR_TIME_LIMIT` of what ``deadline`` leaves; none is
        started once it has run out.

        Parameters
        ----------
        extra : tuple of float
            One extra cost per agent of the team (an allocation).
        deadline : Deadline
            The time limit of the caller's search.

        Returns
        -------
        bool
            ``True`` when some pair's model is infeasible at its two extras; ``False``
            when every pair has a plan or is undecided (time ran out).

        Examples
        --------
        >>> from dpcopt.scenario import Agent, GridMap, Scenario
        >>> from dpcopt.deadline import Deadline
        >>> from dpcopt.graph import time_expanded_graphs
        >>> from dpcopt.single import independent_paths
        >>> s = Scenario(grid=GridMap.empty(3, 2), agents=(Agent("a", (0, 0), (2, 0)),
        ...     Agent("b", (2, 0), (0, 0))), moves=4, cost="time", horizon=4, separation=1.0)
        >>> tegs = time_expanded_graphs(s, 4)
        >>> alone = independent_paths(s, tegs)[1]
        >>> cache = PairCache(s, 4, alone, [(0, 1)])
        >>> cache.rules_out((0.0, 0.0), Deadline(None))  # both straight: they collide
        True
        >>> cache.rules_out((0.0, 2.0), Deadline(None))  # b goes round a
        False
        """
        order = sorted(self.pairs, key=lambda p: -self.strikes[p])
        known = [p for p in order if self._key(p, extra) in self.known]
        for pair in known + [p for p in order if p not in known]:
            left = deadline.remaining()
            left = PAIR_TIME_LIMIT if left is None else min(left, PAIR_TIME_LIMIT)
            if self._feasible(pair[0], pair[1], extra[pair[0]], extra[pair[1]], left) is False:
                self.strikes[pair] += 1
                return True
        return False

    def pair_bound(
        self, k: int, l: int, extras: tuple[np.ndarray, np.ndarray], top: float, deadline
    ) -> float:
        """A proved lower bound on ``e_k + e_l`` in every plan: the pair's own optimum.

        Visits the pair's levels in increasing order; the first level with a
        feasible allocation is the pair's exact optimum. Stops at ``top`` or
        when time runs out, returning the lowest level not proved empty.

        Parameters
        ----------
        k, l : int
            The pair's agent indices.
        extras : tuple of numpy.ndarray
            The possible extras of agent ``k`` and of agent ``l`` (sorted, as
            :func:`formulations.levels.agent_extras` gives them).
        top : float
            Where to stop (an incumbent's extra, or ``inf``): the result is at most ``top``.
        deadline : Deadline
            The time limit of the caller's search; each model gets at most
            :data:`PAIR_TIME_LIMIT` seconds of it.

        Returns
        -------
        float
            A proved lower bound on ``e_k + e_l``, in the scenario's cost units: the pair's
            optimal extra when it was reached below ``top``; ``top`` when every level below
            it is empty (``inf`` if ``top`` is).

        Examples
        --------
        >>> from dpcopt.scenario import Agent, GridMap, Scenario
        >>> from dpcopt.deadline import Deadline
        >>> from dpcopt.graph import time_expanded_graphs
        >>> from dpcopt.single import independent_paths
        >>> s = Scenario(grid=GridMap.empty(3, 2), agents=(Agent("a", (0, 0), (2, 0)),
        ...     Agent("b", (2, 0), (0, 0))), moves=4, cost="time", horizon=4, separation=1.0)
        >>> tegs = time_expanded_graphs(s, 4)
        >>> alone = independent_paths(s, tegs)[1]
        >>> cache = PairCache(s, 4, alone, [(0, 1)])
        >>> e = np.array([0.0, 1.0, 2.0])
        >>> cache.pair_bound(0, 1, (e, e), 10.0, Deadline(None))
        2.0
        """
        levels = Levels(list(extras))
        level = levels.after(-1.0)
        while level is not None and level < top - 1e-9:
            for ek, el in levels.allocations(level):
                left = deadline.remaining()
                verdict = self._feasible(
                    k, l, ek, el, None if left is None else min(left, PAIR_TIME_LIMIT)
                )
                if verdict is not False:  # a plan (the optimum), or undecided: stop here
                    return level
            level = levels.after(level)
        return top if level is None else min(level, top)

    @staticmethod
    def _key(pair: tuple[int, int], extra: tuple[float, ...]) -> tuple:
        k, l = pair
        return (k, l, round(extra[k], KEY_DIGITS), round(extra[l], KEY_DIGITS))

    def _feasible(
        self, k: int, l: int, ek: float, el: float, time_left: float | None
    ) -> bool | None:
        key = (k, l, round(ek, KEY_DIGITS), round(el, KEY_DIGITS))  # as _key
        if key in self.known:
            return self.known[key]
        if time_left is not None and time_left <= 0:
            return None
        from dpcopt.deadline import Deadline
        from formulations.highs import run_highs
        from formulations.model import build_model

        sub = pair_scenario(self.scenario, k, l)
        caps = np.array([self.alone[k] + ek, self.alone[l] + el])
        model = build_model(sub, self.tau, caps=caps, total=float(caps.sum()))
        run = run_highs(
            model, integral=True, deadline=Deadline(time_left), mip_gap=1.0, interface="highspy"
        )
        self.solved += 1
        self.solve_time += run.solve_time
        verdict = False if run.kind == "infeasible" else (True if run.kind == "optimal" else None)
        self.known[key] = verdict
        return verdict


def team_bound(k_count: int, pair_bounds: dict[tuple[int, int], float]) -> float:
    """``min sum_k e_k`` subject to ``e_k + e_l >= bound_kl``, ``e >= 0`` (an LP).

    Every plan's extras satisfy the pair constraints, so this bounds the
    team's total extra from below.

    Parameters
    ----------
    k_count : int
        The number of agents ``K``.
    pair_bounds : dict
        ``{(k, l): b}``: a proved lower bound ``b`` on ``e_k + e_l`` per pair.

    Returns
    -------
    float
        The LP optimum less ``1e-7`` (so that round-off never overstates it); ``0.0``
        without pairs or when the LP does not solve.

    Examples
    --------
    >>> round(team_bound(3, {(0, 1): 2.0, (1, 2): 2.0, (0, 2): 2.0}), 6)  # e = (1, 1, 1)
    3.0
    """
    if not pair_bounds:
        return 0.0
    from scipy.optimize import linprog

    rows = np.zeros((len(pair_bounds), k_count))
    rhs = np.zeros(len(pair_bounds))
    for i, ((k, l), b) in enumerate(pair_bounds.items()):
        rows[i, [k, l]] = -1.0
        rhs[i] = -b
    res = linprog(np.ones(k_count), A_ub=rows, b_ub=rhs, bounds=(0, None), method="highs")
    return float(res.fun) - 1e-7 if res.status == 0 else 0.0
