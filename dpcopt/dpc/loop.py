"""DPC's iterations at one horizon: best responses and weight growth (eqs. 23-25).

One *iteration* (eq. 25): the weights grow where the current plan violates a
constraint (:mod:`dpcopt.dpc.weights`), then agents replan by their exact best
response (:func:`best_response`) to the others' paths:

- ``sequential`` (Gauss-Seidel): one agent after the other, in a fresh seeded
  random order each iteration, each seeing the paths already updated;
- ``synchronous`` (Jacobi): every agent against the paths broadcast at the end
  of the previous iteration, all updated together, as a distributed team would.

An agent whose path violates nothing and already costs its own lower bound is a
fixed point of its best response and is skipped. The loop stops at the first
plan without violations (then :mod:`dpcopt.dpc.improve` takes over), when the
iterations run out, when no new lowest violation appears for ``patience``
iterations, or at the time limit.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from dpcopt.deadline import Deadline
from dpcopt.dpc.conflicts import PairViolations, team_violations
from dpcopt.dpc.options import Settings
from dpcopt.dpc.penalties import PenaltyModel, add_communication, pair_violations, path_moves
from dpcopt.dpc.table import SeparationTable
from dpcopt.dpc.weights import PairWeights
from dpcopt.graph import TimeExpandedGraph
from dpcopt.paths import cheapest_path

__all__ = [
    "HARD_WEIGHT",
    "TeamPaths",
    "Context",
    "path_costs",
    "best_response",
    "consensus",
    "violating_agents",
]

COST_TOLERANCE = 1e-9
HARD_WEIGHT = 1e9
"""The weight of a hard constraint: any violation outprices every path."""
STALL = 2
"""Iterations without a new lowest violation after which a repair step takes over."""


def path_costs(model: PenaltyModel, nodes: np.ndarray, goals: np.ndarray, rule: str) -> np.ndarray:
    """``(K,)`` cost of each agent's node path under ``rule`` (SCENARIO.md).

    ``time``: the step of the last arrival at the goal (0 for an agent that
    never leaves it); ``distance``: the length travelled.

    Parameters
    ----------
    model : PenaltyModel
        Gives the graph (cells and step lengths).
    nodes : (K, T + 1) int array
        Every agent's path as graph nodes.
    goals : (K,) int array
        Every agent's goal node.
    rule : {"time", "distance"}
        The scenario's cost rule (any other value is taken as ``distance``).

    Returns
    -------
    (K,) float array

    Examples
    --------
    >>> from dpcopt.dpc.penalties import penalty_model
    >>> from dpcopt.scenario import Agent, GridMap, Scenario
    >>> s = Scenario(grid=GridMap.empty(3, 1), agents=(Agent("a", (0, 0), (2, 0)),), moves=4)
    >>> m = penalty_model(s, 4)
    >>> nodes = m.graph.nodes(np.array([[[0, 0], [1, 0], [2, 0], [1, 0], [2, 0]]]))
    >>> path_costs(m, nodes, nodes[:, -1], "time"), path_costs(m, nodes, nodes[:, -1], "distance")
    (array([4.]), array([4.]))
    """
    if rule == "time":
        away = nodes != goals[:, None]
        tau = nodes.shape[1] - 1
        last_away = tau - np.argmax(away[:, ::-1], axis=1)
        return np.where(away.any(axis=1), last_away + 1, 0).astype(float)
    moves = path_moves(model, model.graph.cells[nodes])
    return model.graph.step_length[moves].sum(axis=1)


class TeamPaths:
    """Every agent's current path as nodes, cells, moves and costs (kept in sync).

    ``table`` is the team's :class:`~dpcopt.dpc.table.SeparationTable`, built on
    first use (:meth:`separation_table`) and then kept in sync by :meth:`set_agent`.

    Parameters
    ----------
    model : PenaltyModel
        The scenario's hinge tables at the horizon ``T``.
    nodes : (K, T + 1) int array
        Every agent's path as graph nodes (copied).
    goals : (K,) int array
        Every agent's goal node.
    rule : {"time", "distance"}
        The cost rule.

    Attributes
    ----------
    nodes : (K, T + 1) int array
    cells : (K, T + 1, 2) int array
    moves : (K, T) int array
        :func:`~dpcopt.dpc.penalties.path_moves` of ``cells``.
    costs : (K,) float array
        :func:`path_costs`; :attr:`cost` is their sum.
    table : SeparationTable or None

    Examples
    --------
    >>> from dpcopt.dpc.penalties import penalty_model
    >>> from dpcopt.scenario import Agent, GridMap, Scenario
    >>> s = Scenario(grid=GridMap.empty(4, 1), agents=(Agent("a", (0, 0), (2, 0)),
    ...     Agent("b", (3, 0), (3, 0))), moves=4)
    >>> m = penalty_model(s, 2)
    >>> team = TeamPaths(m, np.array([[0, 1, 2], [3, 3, 3]]), np.array([2, 3]), "time")
    >>> team.costs.tolist(), team.cost, team.moves.tolist()
    ([2.0, 0.0], 2.0, [[1, 1], [0, 0]])
    >>> team.set_agent(1, np.array([3, 2, 3])); team.costs.tolist()
    [2.0, 2.0]
    """

    def __init__(
        self, model: PenaltyModel, nodes: np.ndarray, goals: np.ndarray, rule: str
    ) -> None:
        self.model, self.goals, self.rule = model, goals, rule
        self.nodes = np.array(nodes, dtype=np.int64)
        self.cells = model.graph.cells[self.nodes]
        self.moves = path_moves(model, self.cells)
        self.costs = path_costs(model, self.nodes, goals, rule)
        self.table: SeparationTable | None = None

    def separation_table(self) -> SeparationTable:
        """The team's table of separation hinges, built from every path on first call.

        Returns
        -------
        SeparationTable
            :attr:`table`, the same object on later calls (kept in sync by
            :meth:`set_agent`).

        Examples
        --------
        >>> from dpcopt.dpc.penalties import penalty_model
        >>> from dpcopt.scenario import Agent, GridMap, Scenario
        >>> s = Scenario(grid=GridMap.empty(4, 1), agents=(Agent("a", (0, 0), (2, 0)),
        ...     Agent("b", (3, 0), (3, 0))), moves=4, separation=1.0, separation_check="steps")
        >>> team = TeamPaths(penalty_model(s, 2), np.array([[0, 1, 2], [3, 3, 3]]),
        ...     np.array([2, 3]), "time")
        >>> team.separation_table().node.reshape(3, 4).tolist()  # hinge 1 at each agent's cell
        [[1.0, 0.0, 0.0, 1.0], [0.0, 1.0, 0.0, 1.0], [0.0, 0.0, 1.0, 1.0]]
        """
        if self.table is None:
            self.table = SeparationTable(self.model)
            for k in range(len(self.nodes)):
                self.table.add(self.cells[k])
        return self.table

    def set_agent(self, k: int, nodes: np.ndarray) -> None:
        """Replace agent ``k``'s path by ``nodes`` (its cells, moves, cost and table entries).

        Parameters
        ----------
        k : int
            The agent.
        nodes : (T + 1,) int array
            Its new path as graph nodes.

        Examples
        --------
        See :class:`TeamPaths`.
        """
        if self.table is not None:
            self.table.add(self.cells[k], -1.0)
        self.nodes[k] = nodes
        self.cells[k] = self.model.graph.cells[nodes]
        self.moves[k] = path_moves(self.model, self.cells[k : k + 1])[0]
        self.costs[k] = path_costs(
            self.model, self.nodes[k : k + 1], self.goals[k : k + 1], self.rule
        )[0]
        if self.table is not None:
            self.table.add(self.cells[k])

    def copy(self) -> TeamPaths:
        """A copy of the paths (without the table: copies are kept, rarely replanned).

        Returns
        -------
        TeamPaths
            Its own arrays, the same model, goals and rule, ``table`` None.

        Examples
        --------
        >>> from dpcopt.dpc.penalties import penalty_model
        >>> from dpcopt.scenario import Agent, GridMap, Scenario
        >>> s = Scenario(grid=GridMap.empty(3, 1), agents=(Agent("a", (0, 0), (2, 0)),), moves=4)
        >>> team = TeamPaths(penalty_model(s, 2), np.array([[0, 1, 2]]), np.array([2]), "time")
        >>> twin = team.copy(); twin.set_agent(0, np.array([1, 1, 2]))
        >>> team.nodes.tolist(), twin.nodes.tolist()
        ([[0, 1, 2]], [[1, 1, 2]])
        """
        return TeamPaths(self.model, self.nodes, self.goals, self.rule)

    @property
    def cost(self) -> float:
        return float(self.costs.sum())


def unpriced_cost(model: PenaltyModel, found, goal: int, rule: str) -> float | None:
    """The own cost of a hard-priced search's path, or ``None`` when it paid a hard price.

    A violation is priced at :data:`HARD_WEIGHT` times its hinge, and a hinge can
    be a fraction of a cell (0.29 for a diagonal move past a neighbour under
    ``motion``): the path's price can be below ``HARD_WEIGHT`` and still pay
    one. Every hinge above the tolerance adds at least 1 to the price, jitter
    less than 0.5: a price 0.5 above the path's own cost is a violation.

    Parameters
    ----------
    model : PenaltyModel
        Gives the graph (cells and step lengths).
    found : PathSearch
        A found path (:func:`dpcopt.paths.cheapest_path`) and its price.
    goal : int
        The agent's goal node.
    rule : {"time", "distance"}
        The cost rule.

    Returns
    -------
    float or None
        :func:`path_costs` of the path, or ``None`` when it violates.

    Examples
    --------
    >>> from dpcopt.dpc.penalties import penalty_model
    >>> from dpcopt.paths import PathSearch
    >>> from dpcopt.scenario import Agent, GridMap, Scenario
    >>> s = Scenario(grid=GridMap.empty(2, 1), agents=(Agent("a", (0, 0), (1, 0)),), moves=4)
    >>> m = penalty_model(s, 1)
    >>> unpriced_cost(m, PathSearch(np.array([0, 1]), 1.0), 1, "time")
    1.0
    >>> unpriced_cost(m, PathSearch(np.array([0, 1]), 1.0 + 0.29 * HARD_WEIGHT), 1, "time") is None
    True
    """
    cost = float(path_costs(model, np.asarray(found.nodes)[None], np.array([goal]), rule)[0])
    return None if found.cost - cost >= 0.5 else cost


@dataclass
class Context:
    """Everything one horizon's iterations share (mutable: history, best plan, rng).

    Attributes
    ----------
    model : PenaltyModel
        The hinge tables at this horizon.
    tegs : tuple of TimeExpandedGraph
        Each agent's time-expanded graph at this horizon.
    rule : {"time", "distance"}
        The cost rule.
    lower : (K,) float array
        Each agent's own cheapest cost (its lower bound).
    settings : Settings
        The run's options.
    deadline : Deadline
        The run's time limit.
    rng : numpy.random.Generator
        The run's one random stream (orders, jitter, coins).
    bar : tqdm or None
        A progress bar, advanced once per record.
    history : list of dict
        The records so far (:mod:`dpcopt.dpc.history`), shared across horizons.
    best : TeamPaths or None
        A copy of the best plan recorded: least total violation, then cheapest.
    best_key : (float, float)
        Its ``(violation, cost)``; ``(inf, inf)`` before the first record.
    iteration : int
        The number of the next record (continues across horizons).
    best_cost : float or None
        The lowest cost of a valid plan so far, over every horizon (the anytime curve).
    cpu_start : float
        ``time.process_time()`` when the run started.

    Examples
    --------
    >>> import inspect
    >>> from dpcopt.deadline import Deadline
    >>> from dpcopt.dpc import solve_dpc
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
    >>> ctx.record(plan, pair_violations(model, plan.cells), 0.0, "consensus", 0)
    >>> h = ctx.history[-1]
    >>> h["cost"], h["violation"], h["violated_pairs"], h["valid"], ctx.best_key
    (10.0, 1.0, 1, False, (1.0, 10.0))
    """

    model: PenaltyModel
    tegs: tuple[TimeExpandedGraph, ...]
    rule: str
    lower: np.ndarray
    settings: Settings
    deadline: Deadline
    rng: np.random.Generator
    bar: Any = None
    history: list[dict[str, Any]] = field(default_factory=list)
    best: TeamPaths | None = None
    best_key: tuple[float, float] = (np.inf, np.inf)
    iteration: int = 0
    best_cost: float | None = None
    """The lowest cost of a valid plan so far, over every horizon (the anytime curve)."""
    cpu_start: float = field(default_factory=time.process_time)

    def record(
        self,
        plan: TeamPaths,
        violation: PairViolations | np.ndarray | float,
        weights: PairWeights | np.ndarray | float,
        phase: str,
        replanned: int,
    ) -> None:
        """Append one history record (:mod:`dpcopt.dpc.history`) and keep the best plan.

        Also lowers :attr:`best_cost` for a valid plan, advances the bar and
        :attr:`iteration`.

        Parameters
        ----------
        plan : TeamPaths
            The plan after the iteration (copied into :attr:`best` when it
            beats :attr:`best_key`).
        violation : PairViolations, (K, K, T + 1) array or float
            The plan's :func:`~dpcopt.dpc.conflicts.team_violations` (or the
            dense :func:`~dpcopt.dpc.penalties.pair_violations`), or its
            total violation when already known (then ``violated_pairs`` is 0
            for 0 and -1, unknown, otherwise).
        weights : PairWeights, (K, K, T + 1) array or float
            The weights, or their largest value.
        phase : {"start", "consensus", "improve"}
            What produced the plan.
        replanned : int
            How many agents computed a best response.

        Examples
        --------
        See :class:`Context`.
        """
        if isinstance(violation, PairViolations):
            total, pairs = violation.total, violation.num_pairs
        elif isinstance(violation, np.ndarray):
            total = float(violation.sum()) / 2.0  # V is symmetric: count each pair once
            pairs = int(np.count_nonzero(np.triu(violation.any(axis=2), 1)))
        else:
            total, pairs = float(violation), 0 if violation == 0 else -1
        if isinstance(weights, PairWeights):
            weights = weights.max()
        elif isinstance(weights, np.ndarray):
            weights = float(weights.max()) if weights.size else 0.0
        valid = total <= 0.0
        if valid and (self.best_cost is None or plan.cost < self.best_cost):
            self.best_cost = plan.cost
        self.history.append(
            {
                "iteration": self.iteration,
                "phase": phase,
                "horizon": self.model.horizon,
                "cost": plan.cost,
                "violation": total,
                "violated_pairs": pairs,
                "max_weight": float(weights),
                "replanned": int(replanned),
                "time": self.deadline.elapsed(),
                "cpu_time": time.process_time() - self.cpu_start,
                "valid": valid,
                "best_cost": self.best_cost,
            }
        )
        key = (total, plan.cost)
        if key < self.best_key:
            self.best, self.best_key = plan.copy(), key
        if self.bar is not None:
            self.bar.update(1)
            self.bar.set_postfix(cost=f"{plan.cost:.6g}", violation=f"{total:.3g}", pairs=pairs)
        self.iteration += 1


def best_response(
    ctx: Context,
    plan: TeamPaths,
    k: int,
    weights: np.ndarray,
    *,
    jitter: bool,
    avoid: float = 0.0,
) -> np.ndarray:
    """Agent ``k``'s exact cheapest path given the others' paths in ``plan`` (eq. 24).

    ``weights`` is ``W[k]``, ``(K, T + 1)``; ``avoid`` is added to every
    weight (``W[k] + avoid`` is priced), its separation part read from the
    team's :class:`~dpcopt.dpc.table.SeparationTable` instead of scattered
    over every agent and step. With ``jitter``, a seeded random price per node
    and step, below ``settings.jitter`` summed over a path, breaks ties between
    equal-cost paths, so that symmetric agents do not mirror each other and
    conflicts do not sit still.

    Parameters
    ----------
    ctx : Context
        Gives the model, the agent's time-expanded graph, the rule, the
        jitter size and the rng.
    plan : TeamPaths
        The team's current paths; its separation table is built if needed.
    k : int
        The agent replanning.
    weights : (K, T + 1) float array
        ``W[k]``; row ``k`` is ignored.
    jitter : bool
        Add the random tie-breaking prices (when ``settings.jitter > 0``).
    avoid : float
        The price added to every weight (:data:`HARD_WEIGHT`: hard constraints).

    Returns
    -------
    (T + 1,) int array
        The path as graph nodes (empty when the agent has none).

    Examples
    --------
    Two agents swap the ends of a corridor with a passing place (horizon 7), each
    on its own cheapest path: they meet head on.

    >>> import inspect
    >>> from dpcopt.deadline import Deadline
    >>> from dpcopt.dpc import solve_dpc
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
    >>> nodes = best_response(ctx, plan, 0, np.full((2, 8), 10.0), jitter=False)
    >>> model.graph.cells[nodes].tolist()  # a ducks into the passing place
    [[0, 1], [1, 1], [2, 1], [2, 0], [2, 1], [3, 1], [4, 1], [5, 1]]
    """
    table = plan.separation_table()
    node, _, extra = table.priced(2.0 * avoid, without=plan.cells[k])
    w = np.array(weights, dtype=float)
    w[k] = 0.0
    ls, ts = np.nonzero(w > 0)
    table.add_weighted(node, extra, plan.cells, plan.moves, ls, ts, 2.0 * w[ls, ts])
    node = node.reshape(table.shape_node)
    add_communication(node, ctx.model, plan.cells, k, w + avoid if avoid else w)
    if jitter and ctx.settings.jitter > 0:
        # Scaled so that a whole path's random price stays below `jitter`.
        node += (ctx.settings.jitter / node.shape[0]) * ctx.rng.random(node.shape)
    edge = table.edges(2.0 * avoid, extra)
    found = cheapest_path(ctx.tegs[k], ctx.rule, node_penalty=node, edge_penalty=edge)
    return found.nodes


def violating_agents(violation: PairViolations | np.ndarray) -> np.ndarray:
    """The agents with a violation in ``V``, as an index array.

    Parameters
    ----------
    violation : PairViolations or (K, K, T + 1) float array
        ``V`` (:func:`~dpcopt.dpc.conflicts.team_violations`, or dense
        :func:`~dpcopt.dpc.penalties.pair_violations`).

    Returns
    -------
    int array
        The agents ``k`` with some ``V[k, l, t] > 0``, increasing.

    Examples
    --------
    >>> v = np.zeros((3, 3, 2)); v[0, 2, 1] = v[2, 0, 1] = 0.5
    >>> violating_agents(v).tolist()
    [0, 2]
    """
    if isinstance(violation, PairViolations):
        return violation.agents()
    return np.flatnonzero(violation.any(axis=(1, 2)))


def consensus(
    ctx: Context,
    plan: TeamPaths,
    weights: PairWeights | np.ndarray,
    *,
    budget: int,
    patience: int | None,
    replan: str = "all",
    avoid: float | None = None,
    repair: Callable[[Context, TeamPaths, PairViolations, PairWeights], int] | None = None,
    violation: PairViolations | np.ndarray | None = None,
) -> tuple[TeamPaths, PairWeights, str, int]:
    """Iterate best responses and weight growth until no violation is left.

    The weights grow (:meth:`~dpcopt.dpc.weights.PairWeights.grow`), then
    the agents replan in the order of ``settings.update``; every iteration,
    and the starting plan, is one record (:meth:`Context.record`).

    Parameters
    ----------
    ctx : Context
        The horizon's shared state and options.
    plan : TeamPaths
        The starting plan, replanned in place.
    weights : PairWeights or (K, K, T + 1) float array
        The starting weights, grown in place and returned (a dense array is
        converted, :meth:`~dpcopt.dpc.weights.PairWeights.from_dense`).
    budget : int
        Most iterations to run.
    patience : int or None
        Stop early after this many iterations without a new lowest total violation.
    replan : {"all", "conflicts"}
        Who takes a best response: every agent that is not its own best
        response already (the paper), or only the agents with a violation
        when their turn comes (MAPF-LNS2's repair: the rest of the team is
        left alone until the plan is valid; improvement sweeps then lower
        the cost).
    avoid : float, optional
        The price added to every weight (default ``settings.avoid``).
    repair : callable, optional
        ``repair(ctx, plan, violation, weights) -> replanned``, run instead of
        the best responses once :data:`STALL` iterations in a row brought no
        new lowest violation (:func:`dpcopt.dpc.repair.repair_step`).
    violation : PairViolations or (K, K, T + 1) array, optional
        :func:`~dpcopt.dpc.conflicts.team_violations` of ``plan`` when the
        caller has it already (a dense ``V`` is converted).

    Returns
    -------
    plan, weights, why, used
        The last plan and weights, why it stopped (``"valid"``, ``"iterations"``,
        ``"stalled"`` or ``"time"``) and the iterations used.

    Examples
    --------
    Two agents swap the ends of a corridor with a passing place (horizon 7), each
    on its own cheapest path: they meet head on.

    >>> import inspect
    >>> from dpcopt.deadline import Deadline
    >>> from dpcopt.dpc import solve_dpc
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
    >>> plan, weights, why, used = consensus(ctx, plan, np.zeros((2, 2, 8)), budget=50,
    ...     patience=None)
    >>> why, used, plan.costs.tolist(), ctx.best_key
    ('valid', 2, [7.0, 5.0], (0.0, 12.0))
    """
    s = ctx.settings
    if not isinstance(weights, PairWeights):
        weights = PairWeights.from_dense(weights)
    if violation is None:
        violation = team_violations(ctx.model, plan.cells)
    elif not isinstance(violation, PairViolations):
        violation = PairViolations.from_dense(violation)
    ctx.record(plan, violation, weights, "consensus", 0)
    lowest, since = violation.total, 0
    for used in range(budget):
        if not violation:
            return plan, weights, "valid", used
        if ctx.deadline.expired():
            return plan, weights, "time", used
        if patience is not None and since >= patience:
            return plan, weights, "stalled", used
        weights.grow(violation, rule=s.increment, step=s.step, scope=s.scope)
        if repair is not None and since >= STALL:
            replanned = repair(ctx, plan, violation, weights)
        else:
            step = _sequential if s.update == "sequential" else _synchronous
            replanned = step(
                ctx, plan, weights, violation, replan, s.avoid if avoid is None else avoid
            )
        violation = team_violations(ctx.model, plan.cells)
        ctx.record(plan, violation, weights, "consensus", replanned)
        total = violation.total
        lowest, since = (total, 0) if total < lowest - 1e-12 else (lowest, since + 1)
    return plan, weights, "valid" if not violation else "iterations", budget


def _sequential(
    ctx: Context,
    plan: TeamPaths,
    weights: PairWeights,
    violation: PairViolations,
    replan: str,
    avoid: float,
) -> int:
    agents = np.arange(plan.nodes.shape[0])
    if replan == "conflicts":
        agents = violating_agents(violation)
    replanned = 0
    for k in ctx.rng.permutation(agents):
        if ctx.deadline.expired():
            break
        if replan == "conflicts":
            # An earlier best response of this sweep may have cleared k's conflicts.
            if not pair_violations(ctx.model, plan.cells, rows=np.array([k])).any():
                continue
        elif _settled(ctx, plan, k):
            continue
        plan.set_agent(k, best_response(ctx, plan, k, weights.row(k), jitter=True, avoid=avoid))
        replanned += 1
    return replanned


def _synchronous(
    ctx: Context,
    plan: TeamPaths,
    weights: PairWeights,
    violation: PairViolations,
    replan: str,
    avoid: float,
) -> int:
    s = ctx.settings
    conflicted = violation.conflicted()
    if replan == "conflicts":
        active = np.flatnonzero(conflicted)
    else:
        active = np.flatnonzero(conflicted | (plan.costs > ctx.lower + COST_TOLERANCE))
    if s.inertia > 0 and len(active) > 1:
        # Each agent keeps its path with probability `inertia`: without it the two
        # agents of a violated pair dodge (and come back) together, forever.
        keep = ctx.rng.random(len(active)) < s.inertia
        if keep.all():
            keep[ctx.rng.integers(len(active))] = False
        active = active[~keep]
    new = {}
    for k in active:
        if ctx.deadline.expired():
            break
        new[k] = best_response(ctx, plan, k, weights.row(k), jitter=True, avoid=avoid)
    for k, nodes in new.items():
        plan.set_agent(k, nodes)
    return len(new)


def _settled(ctx: Context, plan: TeamPaths, k: int) -> bool:
    """True when agent ``k`` violates nothing and costs its bound: its own best response."""
    if plan.costs[k] > ctx.lower[k] + COST_TOLERANCE:
        return False
    return not pair_violations(ctx.model, plan.cells, rows=np.array([k])).any()
