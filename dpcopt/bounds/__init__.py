"""Lower bounds on the team's optimum, from the project's own DP kernels (model layer).

Every bound here holds for every valid plan at the horizon of the graphs
passed in; each module proves its own validity in its docstring:

- :mod:`dpcopt.bounds.pair`: the exact optimum of a pair of agents (joint DP);
- :mod:`dpcopt.bounds.combine`: pair extra costs -> a team bound (WDG vertex cover);
- :mod:`dpcopt.bounds.lagrange`: a Lagrangian bound (subgradient on penalties);
- :mod:`dpcopt.bounds.colgen`: the LP bound by column generation (DP pricing);
- :func:`team_bound`: all of them, under a deadline, the best of them.

Imports only model modules (scenario, graph, paths, deadline), so methods
(``formulations``, ``dpcopt.dpc``) and orchestration may all use it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

from dpcopt.bounds.colgen import ColgenResult, colgen_bound
from dpcopt.bounds.combine import vertex_cover_bound
from dpcopt.bounds.lagrange import LagrangeResult, lagrangian_bound
from dpcopt.bounds.pair import MAX_PAIR_STATES, PairOptimum, pair_optimum
from dpcopt.deadline import Deadline
from dpcopt.feasibility import endpoint_infeasibility
from dpcopt.graph import TimeExpandedGraph, time_expanded_graphs
from dpcopt.paths import cheapest_path
from dpcopt.result import Outcome
from dpcopt.scenario import Scenario

__all__ = [
    "TeamBound",
    "team_bound",
    "pair_bounds",
    "conflicting_pairs",
    "pair_optimum",
    "PairOptimum",
    "vertex_cover_bound",
    "lagrangian_bound",
    "LagrangeResult",
    "colgen_bound",
    "ColgenResult",
    "BOUND_METHODS",
    "with_team_bound",
    "DEFAULT_BOUND_SHARE",
    "default_bound_methods",
]

BOUND_METHODS = ("independent", "pairs", "lagrangian", "colgen")
DEFAULT_BOUND_SHARE = 0.25  # of a method's time limit spent on a strong bound (DPC)
MIN_BOUND_TIME = 1.0  # seconds a bound may take without a limit, at least (also x2 the method's)
TOLERANCE = 1e-9
_CHUNK = 1 << 20  # agent pairs times steps per block of conflicting_pairs (tens of MB)


@dataclass(frozen=True)
class TeamBound:
    """The best proved lower bound, its source, and every bound computed.

    ``value`` is ``inf`` when the bounds prove that no plan exists at this horizon.

    Attributes
    ----------
    value : float
        The best bound, in the scenario's cost units; ``bounds[source]``.
    source : str
        Which bound it is: a key of ``bounds`` (``"independent"``, ``"pairs"``,
        ``"lagrangian"`` or ``"colgen"``).
    bounds : dict of str to float
        Every bound computed, by name.
    pair_extras : dict
        ``{(k, l): Delta_kl}``: the extra cost each conflicting pair computed must pay
        (``inf``: no joint plan).
    skipped_pairs : int, default 0
        Conflicting pairs not computed (too many joint states, or out of time).

    Raises
    ------
    ValueError
        When ``source`` is not a key of ``bounds``, or ``value`` is NaN.

    Examples
    --------
    >>> b = TeamBound(7.0, "pairs", {"independent": 4.0, "pairs": 7.0}, {(0, 1): 3.0})
    >>> b.value, b.source, b.skipped_pairs
    (7.0, 'pairs', 0)
    >>> TeamBound(7.0, "lp", {"independent": 4.0})
    Traceback (most recent call last):
    ...
    ValueError: source 'lp' is not among the bounds
    """

    value: float
    source: str
    bounds: dict[str, float] = field(default_factory=dict)
    pair_extras: dict[tuple[int, int], float] = field(default_factory=dict)
    skipped_pairs: int = 0

    def __post_init__(self) -> None:
        if self.source not in self.bounds:
            raise ValueError(f"source {self.source!r} is not among the bounds")
        if math.isnan(self.value):
            raise ValueError("a bound is a number")


def _segment_distance(p: np.ndarray, q: np.ndarray) -> np.ndarray:
    qq = (q * q).sum(axis=-1)
    s = np.clip(-(p * q).sum(axis=-1) / np.where(qq > 0, qq, 1.0), 0.0, 1.0)
    return np.linalg.norm(p + np.where(qq > 0, s, 0.0)[..., None] * q, axis=-1)


def conflicting_pairs(scenario: Scenario, cells: np.ndarray, horizon: int) -> list[tuple[int, int]]:
    """Pairs whose paths ``cells`` ``(K, tau + 1, 2)`` break a pair rule (separation, communication).

    Applied to each agent's own cheapest path: a pair whose paths do *not*
    conflict has ``Delta = 0`` exactly (both are optimal alone and jointly
    valid), so only the pairs listed here can raise a pairwise bound.

    Parameters
    ----------
    scenario : Scenario
        The scenario (separation, separation check, communication windows).
    cells : numpy.ndarray
        Int array of shape ``(K, tau + 1, 2)``: each agent's cell ``(x, y)`` per step.
    horizon : int
        ``tau``, the horizon the communication windows are evaluated at.

    Returns
    -------
    list of tuple of int
        Pairs ``(k, l)`` with ``k < l``, in increasing order.

    Examples
    --------
    Two agents swapping the ends of a corridor by their own cheapest paths collide:

    >>> from dpcopt.scenario import Agent, GridMap, Scenario
    >>> from dpcopt.graph import time_expanded_graphs
    >>> from dpcopt.paths import cheapest_path
    >>> s = Scenario(grid=GridMap.from_rows(["@.@", "..."]), moves=4, cost="time",
    ...     separation=1.0, separation_check="steps", horizon=5,
    ...     agents=(Agent("a", (0, 1), (2, 1)), Agent("b", (2, 1), (0, 1))))
    >>> graphs = time_expanded_graphs(s)
    >>> own = [cheapest_path(g, s.cost) for g in graphs]
    >>> alone = np.array([p.cost for p in own])
    >>> cells = np.stack([g.graph.cells[p.nodes] for g, p in zip(graphs, own)])
    >>> conflicting_pairs(s, cells, 5)
    [(0, 1)]
    """
    k_count = len(cells)
    p = cells.astype(float)
    bad = np.zeros((k_count, k_count), dtype=bool)
    r = scenario.separation
    moved = (p[:, 1:] != p[:, :-1]).any(-1)
    pairs, rows = scenario.communication_rows(horizon)
    ck, cl = np.concatenate([pairs[:, 0], pairs[:, 1]]), np.concatenate([pairs[:, 1], pairs[:, 0]])
    cr = np.concatenate([rows, rows])
    # Rows of agents at a time: (K, K, tau + 1, 2) at once is gigabytes at hundreds of agents.
    chunk = max(1, _CHUNK // max(1, k_count * p.shape[1]))
    for lo in range(0, k_count, chunk):
        a = slice(lo, lo + chunk)
        rel = p[a, None] - p[None, :]  # (chunk, K, tau + 1, 2)
        d = np.linalg.norm(rel, axis=-1)
        if r > 0:
            bad[a] |= (d < r - TOLERANCE).any(axis=2)
            q = rel[:, :, 1:] - rel[:, :, :-1]
            if scenario.separation_check == "motion":
                bad[a] |= (_segment_distance(rel[:, :, :-1], q) < r - TOLERANCE).any(axis=2)
            else:
                swap = (p[a, None, :-1] == p[None, :, 1:]).all(-1) & (
                    p[a, None, 1:] == p[None, :, :-1]
                ).all(-1)
                bad[a] |= (swap & moved[a, None]).any(axis=2)
        here = (ck >= lo) & (ck < lo + chunk)
        if here.any():
            limits = np.full(d.shape, np.inf)
            limits[ck[here] - lo, cl[here]] = cr[here]
            bad[a] |= (d > limits + TOLERANCE).any(axis=2)
    k, l = np.nonzero(np.triu(bad, 1))
    return list(zip(k.tolist(), l.tolist()))


def pair_bounds(
    scenario: Scenario,
    graphs: tuple[TimeExpandedGraph, ...],
    alone: np.ndarray,
    cells: np.ndarray,
    *,
    deadline: Deadline | None = None,
    max_states: int = MAX_PAIR_STATES,
) -> tuple[dict[tuple[int, int], float], int]:
    """``Delta_kl`` of every pair whose own paths conflict (most constrained first), and how many were skipped.

    ``Delta_kl`` is the pair's optimum together minus ``alone[k] + alone[l]``, found by
    the pair DP (:func:`pair_optimum`) under growing cost caps; a pair whose exact value
    cannot be reached keeps the last cap it exceeded (still a bound). The first pair
    with no joint plan (``inf``) stops the loop.

    Parameters
    ----------
    scenario : Scenario
        The scenario.
    graphs : tuple of TimeExpandedGraph
        Every agent's pruned graph at one horizon.
    alone : numpy.ndarray
        Shape ``(K,)``: each agent's optimum alone at that horizon.
    cells : numpy.ndarray
        Int array ``(K, tau + 1, 2)``: each agent's own cheapest path, whose conflicts
        (:func:`conflicting_pairs`) select the pairs.
    deadline : Deadline, optional
        Pairs left when it expires are skipped.
    max_states : int, default MAX_PAIR_STATES
        Skip a pair whose DP has more joint states at one step.

    Returns
    -------
    tuple
        ``(deltas, skipped)``: ``{(k, l): Delta_kl}`` (floats, possibly ``inf``) and the
        number of pairs skipped.

    Examples
    --------
    The swap needs 3 steps more than both agents alone (one waits in the pocket):

    >>> from dpcopt.scenario import Agent, GridMap, Scenario
    >>> from dpcopt.graph import time_expanded_graphs
    >>> from dpcopt.paths import cheapest_path
    >>> s = Scenario(grid=GridMap.from_rows(["@.@", "..."]), moves=4, cost="time",
    ...     separation=1.0, separation_check="steps", horizon=5,
    ...     agents=(Agent("a", (0, 1), (2, 1)), Agent("b", (2, 1), (0, 1))))
    >>> graphs = time_expanded_graphs(s)
    >>> own = [cheapest_path(g, s.cost) for g in graphs]
    >>> alone = np.array([p.cost for p in own])
    >>> cells = np.stack([g.graph.cells[p.nodes] for g, p in zip(graphs, own)])
    >>> pair_bounds(s, graphs, alone, cells)
    ({(0, 1): 3.0}, 0)
    """
    deltas: dict[tuple[int, int], float] = {}
    skipped = 0
    timed = scenario.cost == "time"
    for k, l in conflicting_pairs(scenario, cells, graphs[0].horizon):
        if deadline is not None and deadline.expired():
            skipped += 1
            continue
        delta = _pair_delta(scenario, graphs, k, l, alone, deadline, max_states, timed)
        if delta is None:
            skipped += 1
            continue
        deltas[k, l] = delta
        if math.isinf(delta):
            break  # no joint plan for this pair: nor for the team
    return deltas, skipped


def _pair_delta(scenario, graphs, k, l, alone, deadline, max_states, timed) -> float | None:
    """The pair's extra cost: exact within growing cost caps, else the last cap (a bound).

    Caps double from a small slack; once they would cover every path of the
    horizon, one uncapped DP settles it (and may prove the pair infeasible).
    """
    pair = (float(alone[k]), float(alone[l]))
    slack = 2.0 if timed else 1.0
    top = graphs[0].horizon * (1.0 if timed else math.sqrt(2.0))  # no path costs more
    found: float | None = None
    while slack < top:
        out = pair_optimum(
            scenario, graphs, k, l, max_states=max_states, deadline=deadline,
            slack=slack, alone=pair,
        )  # fmt: skip
        if out.cost is None:  # too big or out of time: keep what is proved
            return found
        if out.exact:
            return max(out.cost - pair[0] - pair[1], 0.0)
        found = slack  # the extra exceeds it
        slack *= 2.0
    full = pair_optimum(scenario, graphs, k, l, max_states=max_states, deadline=deadline)
    if full.cost is None:
        return found
    return max(full.cost - pair[0] - pair[1], 0.0) if math.isfinite(full.cost) else math.inf


def default_bound_methods(scenario: Scenario) -> tuple[str, ...]:
    """The bounds worth their time on ``scenario`` (what :func:`team_bound` runs by default).

    Under the ``time`` rule ``colgen`` replaces ``lagrangian``: its rounds are a
    Lagrangian ascent over (at least) the same rows, which ends at their LP value, the
    best any multipliers give; on random-32-32-10 with 100 agents (MAPF) it converges
    in about 10 CPU seconds to the strongest bound (random-1: 2344, against 2339 for the
    pairs and 2342 for 50 s of subgradient steps). Under ``distance`` the LP relaxation
    is (all but) the independent bound, because fractional agents share cells over
    time at no cost: on the generated constrained scenarios of
    ``benchmarks/bench_bounds.py`` (8x8 to 32x32, 3 to 8 agents) it never beat the pair
    bound and did not converge in 20 s from 24x24 on, so the subgradient stays.

    Parameters
    ----------
    scenario : Scenario
        Its cost rule is read.

    Returns
    -------
    tuple of str
        Names among :data:`BOUND_METHODS`, in their order.

    Examples
    --------
    >>> from dpcopt.scenario import Agent, GridMap
    >>> s = Scenario(grid=GridMap.empty(2, 1), agents=(Agent("a", (0, 0), (1, 0)),))
    >>> s.cost, default_bound_methods(s)
    ('distance', ('independent', 'pairs', 'lagrangian'))
    """
    drop = "lagrangian" if scenario.cost == "time" else "colgen"
    return tuple(m for m in BOUND_METHODS if m != drop)


def team_bound(
    scenario: Scenario,
    graphs: tuple[TimeExpandedGraph, ...],
    *,
    deadline: Deadline | None = None,
    budget_share: float = 1.0,
    methods: tuple[str, ...] | None = None,
    upper: float | None = None,
    max_states: int = MAX_PAIR_STATES,
    cliques: tuple[list, list] | None = None,
    paths: np.ndarray | None = None,
) -> TeamBound:
    """The strongest bound of ``methods`` within ``budget_share`` of the deadline's remaining time.

    Parameters
    ----------
    scenario : Scenario
        The scenario (cost rule, separation, communication).
    graphs : tuple of TimeExpandedGraph
        Every agent's pruned graph at the horizon the bound is for.
    deadline : Deadline, optional
        The caller's time limit (``None``: no limit); the bounds stop with their best
        value so far when their share of it runs out.
    budget_share : float
        The share of the deadline's remaining time the bounds may use (in ``(0, 1]``).
    methods : tuple of str, optional
        Among :data:`BOUND_METHODS`; default :func:`default_bound_methods` of the scenario.
    upper : float, optional
        A known plan's cost (the Lagrangian ascent's target).
    max_states : int
        The pair kernel's cap.
    cliques : tuple, optional
        The separation cliques of the ``colgen`` master (:func:`colgen_bound`; default
        its own, from the model layer).
    paths : numpy.ndarray, optional
        ``(K, tau + 1)`` node ids of a plan at this horizon: the ``colgen`` master's
        first columns (with it, the master is feasible from the first round).

    Returns
    -------
    TeamBound
        Under ``time`` the pair bound is rounded up to an integer. When some graph is
        empty the value is ``inf`` (source ``"independent"``).

    Raises
    ------
    ValueError
        If ``methods`` holds a name not in :data:`BOUND_METHODS`, or ``budget_share`` is
        not in ``(0, 1]``.

    Examples
    --------
    >>> from dpcopt.scenario import Agent, GridMap, Scenario
    >>> from dpcopt.graph import time_expanded_graphs
    >>> s = Scenario(grid=GridMap.from_rows(["@.@", "..."]), moves=4, cost="time",
    ...     separation=1.0, separation_check="steps", horizon=5,
    ...     agents=(Agent("a", (0, 1), (2, 1)), Agent("b", (2, 1), (0, 1))))
    >>> b = team_bound(s, time_expanded_graphs(s))
    >>> b.bounds["independent"], b.bounds["pairs"], b.source
    (4.0, 7.0, 'pairs')
    """
    methods = default_bound_methods(scenario) if methods is None else methods
    unknown = set(methods) - set(BOUND_METHODS)
    if unknown:
        raise ValueError(f"unknown bound methods {sorted(unknown)}; expected {BOUND_METHODS}")
    if not 0 < budget_share <= 1:
        raise ValueError(f"budget_share must be in (0, 1], got {budget_share!r}")
    left = None if deadline is None else deadline.remaining()
    mine = Deadline(None if left is None else left * budget_share)
    if any(g.is_empty for g in graphs):
        return TeamBound(math.inf, "independent", {"independent": math.inf})
    searches = [cheapest_path(g, scenario.cost) for g in graphs]
    alone = np.array([s.cost for s in searches])
    floor = float(alone.sum())
    bounds = {"independent": floor}
    timed = scenario.cost == "time"
    deltas: dict[tuple[int, int], float] = {}
    skipped = 0
    if endpoint_infeasibility(scenario, graphs[0].horizon) is not None:
        bounds["pairs"] = math.inf
    elif "pairs" in methods and len(graphs) > 1:
        cells = np.stack([g.graph.cells[s.nodes] for g, s in zip(graphs, searches)])
        deltas, skipped = pair_bounds(
            scenario, graphs, alone, cells, deadline=mine, max_states=max_states
        )
        extra = vertex_cover_bound(
            len(graphs), deltas, integral=timed, time_limit=_cap(mine.remaining(), 5.0)
        )
        bounds["pairs"] = floor + extra if math.isfinite(extra) else math.inf
        if timed and math.isfinite(bounds["pairs"]):
            bounds["pairs"] = float(math.ceil(bounds["pairs"] - 1e-6))
    if "colgen" in methods and len(graphs) > 1 and not math.isinf(bounds.get("pairs", 0.0)):
        if not mine.expired():
            cg = colgen_bound(
                scenario, graphs, deadline=mine, cliques=cliques, upper=upper, paths=paths
            )
            bounds["colgen"] = max(cg.bound, floor)
    if "lagrangian" in methods and len(graphs) > 1 and scenario.separation > 0:
        if not math.isinf(bounds.get("pairs", 0.0)) and not mine.expired():
            res = lagrangian_bound(scenario, graphs, deadline=mine, upper=upper)
            bounds["lagrangian"] = max(res.best, floor)
    source = max(bounds, key=lambda name: (bounds[name], -list(bounds).index(name)))
    return TeamBound(bounds[source], source, bounds, deltas, skipped)


def with_team_bound(
    scenario: Scenario,
    outcome: Outcome,
    *,
    plan_cost: float | None,
    time_limit: float | None,
) -> Outcome:
    """``outcome`` with the stronger of its bound and :func:`team_bound` at its horizon.

    A ``feasible`` plan whose cost meets the new bound becomes ``optimal``; a
    bound proving no plan exists (a pair without joint plan) is not applied
    to a valid plan (that cannot happen: the plan itself is one), so only
    finite bounds are used. ``time_limit`` bounds the work (``None``: no limit).

    Parameters
    ----------
    scenario : Scenario
        The scenario the outcome is for.
    outcome : Outcome
        A method's outcome; returned unchanged when it has no plan or no horizon, or
        when the team bound is not stronger than its ``lower_bound``.
    plan_cost : float or None
        The plan's cost (the new bound is capped at it, and it is the Lagrangian
        target).
    time_limit : float or None
        Seconds for :func:`team_bound`.

    Returns
    -------
    Outcome
        A copy with the new ``lower_bound``, ``bound_source``, ``extra["bounds"]``
        (every bound, ``None`` for infinite ones) and possibly ``status="optimal"``.

    Examples
    --------
    A plan of cost 7 for the corridor swap (``a`` waits in the pocket), proved optimal
    by the pair bound:

    >>> from dpcopt.result import Outcome
    >>> from dpcopt.scenario import Agent, GridMap, Scenario
    >>> s = Scenario(grid=GridMap.from_rows(["@.@", "..."]), moves=4, cost="time",
    ...     separation=1.0, separation_check="steps", horizon=5,
    ...     agents=(Agent("a", (0, 1), (2, 1)), Agent("b", (2, 1), (0, 1))))
    >>> plan = np.array([[(0, 1), (1, 1), (1, 0), (1, 1), (2, 1), (2, 1)],
    ...                  [(2, 1), (2, 1), (1, 1), (0, 1), (0, 1), (0, 1)]])
    >>> out = with_team_bound(s, Outcome("feasible", plan, 4.0, 5), plan_cost=7.0, time_limit=None)
    >>> out.status, out.lower_bound, out.bound_source
    ('optimal', 7.0, 'pairs')
    """
    if outcome.horizon is None or outcome.paths is None:
        return outcome
    graphs = time_expanded_graphs(scenario, outcome.horizon)
    nodes = graphs[0].graph.nodes(np.asarray(outcome.paths))  # the plan seeds colgen's master
    team = team_bound(scenario, graphs, deadline=Deadline(time_limit), upper=plan_cost, paths=nodes)
    old = -math.inf if outcome.lower_bound is None else outcome.lower_bound
    if not math.isfinite(team.value) or team.value <= old + 1e-9:
        return outcome
    value = team.value if plan_cost is None else min(team.value, plan_cost)
    status = outcome.status
    if (
        status == "feasible"
        and plan_cost is not None
        and plan_cost <= value + 1e-7 * max(1.0, value)
    ):
        status = "optimal"
    extra = {**outcome.extra, "bounds": {k: _finite(v) for k, v in team.bounds.items()}}
    return replace(outcome, status=status, lower_bound=value, extra=extra, bound_source=team.source)


def _finite(v: float) -> float | None:
    return v if math.isfinite(v) else None


def _cap(left: float | None, most: float) -> float:
    return most if left is None else max(min(left, most), 0.1)
