"""``solve_dpc``: the DPC method of :func:`dpcopt.solve` (options, horizon, honesty)."""

from __future__ import annotations

import math
import sys
from typing import Any

import numpy as np

from dpcopt.deadline import Deadline, TimeLimitReached
from dpcopt.dpc.improve import improve
from dpcopt.dpc.lns import neighbourhood_search
from dpcopt.dpc.loop import COST_TOLERANCE, Context, TeamPaths, consensus
from dpcopt.dpc.options import Settings, check_count
from dpcopt.dpc.penalties import TOLERANCE, penalty_model
from dpcopt.dpc.repair import repair_step
from dpcopt.dpc.start import prioritized_start, priority_order
from dpcopt.dpc.weights import PairWeights
from dpcopt.errors import OptionError
from dpcopt.feasibility import endpoint_infeasibility
from dpcopt.graph import default_horizon, minimum_horizon, time_expanded_graphs
from dpcopt.paths import cheapest_path
from dpcopt.result import Outcome
from dpcopt.scenario import Scenario
from dpcopt.single import independent_paths, infeasibility_reason

__all__ = ["solve_dpc", "extended_horizon"]


def extended_horizon(horizon: int) -> int:
    """The next horizon DPC tries: ``h + max(2, ceil(h / 4))`` (the default slack rule again).

    Parameters
    ----------
    horizon : int
        The horizon ``h`` just tried, in steps.

    Returns
    -------
    int
        The longer horizon, at least ``h + 2``.

    Examples
    --------
    >>> extended_horizon(4), extended_horizon(40)
    (6, 50)
    """
    return horizon + max(2, math.ceil(horizon / 4))


def solve_dpc(
    scenario: Scenario,
    *,
    time_limit: float | None = None,
    progress: bool = False,
    max_iterations: int = 200,
    update: str = "sequential",
    increment: str = "constant",
    step: float = 0.25,
    scope: str = "both",
    avoid: float = 1e-3,
    jitter: float = 1e-3,
    inertia: float = 0.5,
    seed: int = 0,
    improve: bool = True,
    max_improve_sweeps: int = 20,
    improve_by: str = "lns",
    lns_patience: int = 200,
    horizon: int | None = None,
    start_horizon: int | None = None,
    max_extensions: int = 3,
    patience: int = 50,
    start: str = "both",
    repair_avoid: float = 10.0,
    execution: str = "centralized",
    loss: float = 0.0,
    delay: Any = 0,
    max_rounds: int = 500,
    backend: str = "simulated",
    bound: bool = True,
) -> Outcome:
    """Distributed path consensus (paper section 4.3, eqs. 21-25).

    Every pairwise constraint becomes a hinge priced by a weight per pair and
    step; agents take exact best responses on their time-expanded graphs and
    the weights grow where violations remain (:mod:`dpcopt.dpc`). Each
    horizon runs the stages of ``start`` in turn, each a consensus from a
    starting plan followed, once valid, by improvement; the least-violating,
    then cheapest, plan seen over every stage and horizon is returned.

    Parameters
    ----------
    scenario : Scenario
        The problem. When it fixes its horizon, DPC plans at that horizon
        only; otherwise the horizon is the planner's (``start_horizon``,
        ``max_extensions``).
    time_limit : float, optional
        Wall-clock seconds for the whole call (default: none). Centralized
        runs stop 5 % early (at most 0.5 s) so that the last best response
        and the outcome fit in, and return the best plan seen; the ``bound``
        step spends only what is left. Distributed runs check the full limit
        once per round.
    progress : bool
        A tqdm progress bar on stderr, one tick per history record
        (iterations and improvement sweeps; rounds when distributed).
        Default False.
    max_iterations : int
        Consensus iterations in all, shared by every stage and every horizon
        tried, ``>= 0`` (default 200). Improvement sweeps do not count.
        Centralized only.
    update : {"sequential", "synchronous"}
        ``sequential`` (Gauss-Seidel, the default): agents one after the
        other, in a fresh random order from ``seed`` each iteration, each
        seeing the paths already updated. ``synchronous`` (Jacobi): every
        agent against the paths of the previous iteration, all updated
        together (see ``inertia``). Centralized only.
    increment : {"constant", "proportional", "multiplicative"}
        How a violated weight grows each iteration (:mod:`dpcopt.dpc.weights`):
        ``W += step``, ``W += step * V`` or ``W = (1 + step) * W + step``.
        Default ``"constant"``.
    step : float
        The increment's size, ``> 0`` (default 0.25).
    scope : {"both", "pair", "step"}
        Where a violated pair's weights grow (:mod:`dpcopt.dpc.weights`):
        ``step`` at the violated steps only, ``pair`` at every step of the
        pair, ``both`` (the default) the two increments added.
    avoid : float
        A fixed price added to every weight of a best response (``W + avoid``
        is priced), so that among equal-cost paths one that avoids the others
        wins (a conflict-avoidance tie-break, as in CBS); ``>= 0``, 0 disables
        it (default 1e-3). The repair of a prioritized start uses
        ``repair_avoid`` instead.
    jitter : float
        A seeded random price per node and step, below ``jitter`` summed over
        a whole path, that breaks ties between equal-cost paths in the
        consensus, its repair steps and the neighbourhood search (and in the
        distributed agents' replanning); ``>= 0``, 0 disables it (default 1e-3).
    inertia : float
        The probability, in ``[0, 1)``, that an agent keeps its path in a
        round (seeded coin flips; in a synchronous iteration at least one of
        the agents due replans), which breaks the symmetric oscillation of
        simultaneous best responses; 0 disables it (default 0.5). Used by
        ``update="synchronous"`` and by every agent of a distributed run;
        ignored by sequential updates.
    seed : int
        Seeds every random draw, ``>= 0`` (default 0): agent orders, jitter,
        coin flips, repair and improvement choices and, when distributed,
        the network's losses and delays. The same seed gives the same plan
        (up to the time limit).
    improve : bool
        When a stage reaches a valid plan, improve it (``improve_by``); only
        valid, cheaper changes are kept. Distributed: agents improve their
        own paths. Default True.
    max_improve_sweeps : int
        The most improvement sweeps per stage, ``>= 0``; 0 also skips the
        sweeps' own neighbourhood search (default 20). Distributed: the most
        improving replans per agent.
    improve_by : {"lns", "sweeps", "both"}
        How ``improve`` improves a stage's valid plan: ``lns`` (the default),
        the anytime large-neighbourhood search (:mod:`dpcopt.dpc.lns`:
        MAPF-LNS with adaptive neighbourhoods, until the time limit or
        ``lns_patience``); ``sweeps``, the improvement sweeps and their short
        neighbourhood search (:mod:`dpcopt.dpc.improve`; the behaviour before
        the search existed); ``both``, the sweeps, then the search.
        Centralized only.
    lns_patience : int
        The large-neighbourhood search stops after this many rounds in a row
        without a cheaper plan, ``>= 1`` (default 200); with a time limit it
        also stops there. Centralized only.
    horizon : int, optional
        The planning horizon ``tau`` (steps), ``>= 0``. When the scenario
        fixes its horizon, it must equal it. When the scenario leaves it
        open, it is the first horizon tried and may still be extended, as
        ``start_horizon`` (:func:`dpcopt.solve` re-poses the scenario at
        ``horizon`` first, which fixes it).
    start_horizon : int, optional
        The first horizon tried when the scenario leaves it open, ``>= 0``
        (default: :func:`dpcopt.graph.default_horizon`); it may be extended.
        Rejected when the scenario fixes its horizon.
    max_extensions : int
        When the horizon is open and every stage at a horizon stalled
        (``patience``) without a valid plan, with iterations and time left,
        try a longer one (:func:`extended_horizon`), up to this many times,
        ``>= 0`` (default 3); the weights restart at 0 on each. Under
        communication constraints a prioritized start that is not valid
        extends the horizon at once, skipping the stages left at this one: a
        formation that cannot keep together needs a slower pace, which only a
        longer horizon gives (:mod:`dpcopt.dpc.formation`). Centralized
        only.
    patience : int
        A stage stops after this many iterations in a row without a new
        lowest total violation, ``>= 1`` (default 50); then the next stage
        runs, or the next horizon. It does not apply at the last horizon
        allowed (the only one when the scenario fixes it) while no valid plan
        exists: a stage there runs until the iterations or the time run out.
        Centralized only.
    start : {"both", "prioritized", "independent"}
        The stages (:mod:`dpcopt.dpc.start`). ``prioritized``: prioritized
        planning with a priced reservation table, whose few conflicts DPC's
        weights repair, replanning only the agents in conflict, with a
        neighbourhood repair (:mod:`dpcopt.dpc.repair`) after two iterations
        without progress (MAPF-LNS2's repair); a valid plan fast, at any
        scale. ``independent``: every agent's own cheapest path, every agent
        not yet its own best response replanning each iteration: the paper's
        plain iteration. ``both`` (the default): prioritized, then, with the
        iterations and time left, independent too (often cheaper on small
        coupled teams); the cheapest valid plan wins. Centralized only:
        distributed agents start from their own cheapest paths.
    repair_avoid : float
        ``avoid`` during the consensus of a prioritized start, ``>= 0``
        (default 10.0): a conflict there costs about this many steps of
        detour, so that a repair does not push new conflicts onto the rest
        of the team. Centralized only.
    execution : {"centralized", "distributed"}
        ``centralized`` (the default): one process runs the iterations above.
        ``distributed``: DPC as a message-passing protocol between agents over
        a lossy, delayed network (:mod:`dpcopt.dpc.protocol`), at one horizon
        (no extension), with no ``bound`` step; each agent replans on what it
        has heard (``update``, ``max_iterations``, ``patience``, ``start``,
        ``repair_avoid``, ``max_extensions``, ``improve_by`` and ``lns_patience``
        do not apply).
    loss : float
        Distributed only: the probability, in ``[0, 1]``, that a hop
        transmission is lost (default 0.0).
    delay : int, str or mapping
        Distributed only: the extra rounds a hop takes, drawn per hop from
        ``seed`` (:class:`~dpcopt.dpc.protocol.network.DelayModel`): an integer
        ``>= 0``, ``"uniform:A-B"`` or a mapping ``{rounds: weight}``
        (default 0: delivered the next round).
    max_rounds : int
        Distributed only: the most protocol rounds, ``>= 1`` (default 500).
    backend : {"simulated", "processes"}
        Distributed only: ``simulated`` (the default: deterministic rounds in
        this process) or ``processes`` (one OS process per agent); the same
        seed gives the same run in both.
    bound : bool
        Centralized only: when the plan is ``feasible`` (valid, above the
        independent bound), spend a bounded time on the stronger lower bound
        :func:`dpcopt.bounds.team_bound`, which may prove it ``optimal``: the
        larger of :data:`dpcopt.bounds.MIN_BOUND_TIME` seconds and twice
        DPC's own time, and, under a ``time_limit``, at most what is left of
        it and :data:`dpcopt.bounds.DEFAULT_BOUND_SHARE` of it. Default True.

    Returns
    -------
    Outcome
        ``optimal`` when the plan's cost meets the lower bound, ``feasible``
        for another valid plan, ``infeasible`` when no plan exists at the
        first horizon tried (a goal unreachable, the horizon too short, starts
        or goals that break a constraint; a ``horizon`` or ``start_horizon``
        too short is reported so, not extended), otherwise ``unknown`` with
        the best plan seen (least total violation, then cheapest) or,
        distributed without agreement, the latest consistent plan announced
        (or none). ``lower_bound`` is
        the sum of the agents' own cheapest costs unless ``bound`` improved
        it; ``extra`` holds the ``history`` (:mod:`dpcopt.dpc.history`),
        ``iterations``, ``improve_sweeps``, ``horizons``, ``agent_costs``,
        ``first_valid_time`` and the options used (distributed: the
        ``messages`` tally and the ``network``).

    Raises
    ------
    OptionError
        For an option of the wrong type or out of range, a ``horizon`` that
        disagrees with the scenario's, a ``start_horizon`` when the scenario
        fixes its horizon, or a network option (``loss``, ``delay``,
        ``max_rounds``, ``backend``) away from its default under
        ``execution="centralized"``.

    Examples
    --------
    Two agents swap ends of a corridor with a passing place (4 moves, MAPF
    rules): one of them steps aside, two moves more than alone, and the pair bound
    proves that optimal.

    >>> from dpcopt.scenario import Agent, GridMap, Scenario
    >>> s = Scenario(grid=GridMap.from_rows(["@@..@@", "......"]), moves=4, cost="time",
    ...     separation=1.0, separation_check="steps",
    ...     agents=(Agent("a", (0, 1), (5, 1)), Agent("b", (5, 1), (0, 1))))
    >>> out = solve_dpc(s)
    >>> out.status, out.horizon, out.lower_bound, sorted(out.extra["agent_costs"])
    ('optimal', 7, 12.0, [5.0, 7.0])
    """
    settings = Settings(
        max_iterations=max_iterations,
        update=update,
        increment=increment,
        step=step,
        scope=scope,
        avoid=avoid,
        jitter=jitter,
        inertia=inertia,
        improve=improve,
        max_improve_sweeps=max_improve_sweeps,
        seed=seed,
        patience=patience,
        start=start,
        repair_avoid=repair_avoid,
        improve_by=improve_by,
        lns_patience=lns_patience,
    )
    check_count(max_extensions, "max_extensions", minimum=0)
    from dpcopt.dpc.protocol.run import check_execution

    net = check_execution(execution, loss=loss, delay=delay, max_rounds=max_rounds, backend=backend)
    fixed = scenario.horizon is not None or horizon is not None  # a given horizon stays
    if horizon is not None:
        check_count(horizon, "horizon", minimum=0)
        if scenario.horizon is not None and horizon != scenario.horizon:
            raise OptionError(
                f"the scenario fixes the horizon at {scenario.horizon}",
                key="horizon",
                value=horizon,
            )
    if start_horizon is not None:
        check_count(start_horizon, "start_horizon", minimum=0)
        if fixed:
            raise OptionError(
                "the horizon is fixed (by the scenario or the horizon option)",
                key="start_horizon",
                value=start_horizon,
            )
    # The last best response and the outcome run past the moment the limit is checked:
    # stop a little early so that the limit holds (5 %, at most half a second).
    margin = 0.0 if time_limit is None else min(0.5, 0.05 * float(time_limit))
    deadline = Deadline(None if time_limit is None else float(time_limit) - margin)
    tau = None
    if horizon is not None:
        tau = int(horizon)
    elif start_horizon is not None:
        # below the fewest steps no plan exists: start there instead of proving that
        fewest = minimum_horizon(scenario)  # inf when a goal is unreachable: proved below
        tau = int(start_horizon) if math.isinf(fewest) else max(int(start_horizon), int(fewest))
    try:  # the searches on a large map keep the time limit too
        tau = default_horizon(scenario, deadline=deadline) if tau is None else tau
        tegs = time_expanded_graphs(scenario, tau, deadline=deadline)
    except TimeLimitReached as stop:
        return Outcome("unknown", horizon=tau, message=str(stop))
    setup = {"start": deadline.elapsed()}
    reason = infeasibility_reason(scenario, tegs) or endpoint_infeasibility(scenario, tau)
    if reason is not None:
        return Outcome("infeasible", horizon=tau, message=reason)
    if net is not None:
        from dpcopt.dpc.protocol.run import solve_distributed

        return solve_distributed(
            scenario, settings, tau, tegs, net, time_limit=time_limit, progress=progress
        )

    from tqdm import tqdm

    bar = tqdm(desc="dpc", unit="it", file=sys.stderr, disable=not progress, leave=False)
    try:
        out = _run(
            scenario,
            settings,
            deadline,
            tau,
            tegs,
            bar,
            extendable=not fixed,
            max_extensions=max_extensions,
            setup=setup,
        )
    finally:
        bar.close()
    if bound and out.status == "feasible":
        from dpcopt.bounds import DEFAULT_BOUND_SHARE, MIN_BOUND_TIME, with_team_bound

        spent = deadline.elapsed()
        budget = max(MIN_BOUND_TIME, 2.0 * spent)
        if time_limit is not None:
            budget = min(budget, max(time_limit - spent, 0.0), DEFAULT_BOUND_SHARE * time_limit)
        # The bound first rebuilds every agent's graph and own cheapest path, as DPC did
        # (`setup`), then runs pairs and column generation: with less than a few setups'
        # time it overruns the limit and proves nothing (measured 1.6-2 s at 200 agents on
        # random-64-64-10 against a 0.4 s setup); on small teams setup is milliseconds.
        if budget >= BOUND_STEP_SETUPS * setup.get("seconds", 0.0):
            cost = float(sum(out.extra["agent_costs"]))
            out = with_team_bound(scenario, out, plan_cost=cost, time_limit=budget)
    return out


BOUND_STEP_SETUPS = 4.0
"""The bound step after a run needs about this many times DPC's setup (graphs and own paths)."""


def _run(
    scenario,
    settings,
    deadline,
    tau,
    tegs,
    bar,
    *,
    extendable: bool,
    max_extensions: int,
    setup: dict[str, float],
) -> Outcome:
    rng = np.random.default_rng(settings.seed)
    history: list[dict[str, Any]] = []
    horizons = [tau]
    best: tuple[tuple[float, float], TeamPaths, np.ndarray] | None = None
    budget, iteration, best_cost, calls = settings.max_iterations, 0, None, 0
    stages = ("prioritized", "independent") if settings.start == "both" else (settings.start,)
    while True:
        # Each horizon starts afresh: weights learnt where no plan existed mislead at a longer one.
        alone, lower = _alone(scenario, tegs)
        # graphs and own paths at the first horizon: what the bound step must redo first
        setup.setdefault("seconds", deadline.elapsed() - setup.get("start", 0.0))
        model = penalty_model(scenario, tau)
        goals = model.graph.nodes(scenario.goals)
        ctx = Context(model, tegs, scenario.cost, lower, settings, deadline, rng, bar, history)
        ctx.iteration, ctx.best_cost = iteration, best_cost
        last = not extendable or len(horizons) > max_extensions
        for stage in stages:
            plan = TeamPaths(model, model.graph.nodes(alone), goals, scenario.cost)
            # sparse: a row per pair that ever violated (a dense (K, K, T + 1) grows as K ** 2)
            weights = PairWeights(scenario.num_agents, tau)
            # Once a valid plan exists a later stage only tries to beat it: it may stall early.
            patience = None if last and ctx.best_cost is None else settings.patience
            violation = None
            if stage == "prioritized":
                order = priority_order(lower, rng, model.partners)
                placed, violation = prioritized_start(ctx, plan, order, plain=len(horizons) == 1)
                ctx.record(plan, violation, weights, "start", placed)
                if violation.any() and not last and any(len(p) for p in model.partners):
                    # A formation that cannot keep together needs a longer horizon, not weights.
                    why = "stalled"
                    break
                replan, avoid, repair = "conflicts", settings.repair_avoid, repair_step
            else:
                replan, avoid, repair = "all", settings.avoid, None
            plan, weights, why, used = consensus(
                ctx,
                plan,
                weights,
                budget=budget,
                patience=patience,
                replan=replan,
                avoid=avoid,
                repair=repair,
                violation=violation,
            )
            budget, calls = budget - used, calls + 1
            if why == "valid" and settings.improve:
                own = model.graph.nodes(alone)
                if settings.improve_by != "lns":
                    plan = improve(ctx, plan, weights, own)
                if settings.improve_by != "sweeps":
                    plan = neighbourhood_search(
                        ctx, plan, weights, own, patience=settings.lns_patience
                    )
            if deadline.expired() or budget <= 0:
                why = "time" if deadline.expired() else why
                break
        iteration, best_cost = ctx.iteration, ctx.best_cost
        if best is None or ctx.best_key < best[0]:
            best = (ctx.best_key, ctx.best, lower)
        if ctx.best_cost is not None or why == "time" or last or budget <= 0:
            break
        tau = extended_horizon(tau)
        horizons.append(tau)
        tegs = time_expanded_graphs(scenario, tau)
    key, plan, lower = best
    return _outcome(plan, key, lower, history, horizons, settings, why, calls)


def _alone(scenario: Scenario, tegs) -> tuple[np.ndarray, np.ndarray]:
    """Every agent's own cheapest path and cost (the start of the paper's iteration, the bound).

    Under the time rule an agent alone arrives after its fewest moves ``d`` and
    waits: its DP needs ``d`` layers only (``arrive_by``), not the team's
    horizon, which on a large map with one long journey is most of the work.
    """
    if scenario.cost != "time":
        return independent_paths(scenario, tegs)
    graph = tegs[0].graph
    paths, costs = [], []
    for teg in tegs:
        d = teg.first_step(teg.goal)  # not teg.reach: a dense (T + 1, N) table per agent
        found = cheapest_path(teg, "time", arrive_by=d)
        paths.append(graph.cells[found.nodes])
        costs.append(found.cost)
    return np.stack(paths), np.array(costs, dtype=float)


def _outcome(
    best: TeamPaths,
    best_key: tuple[float, float],
    lower: np.ndarray,
    history: list[dict[str, Any]],
    horizons: list[int],
    settings: Settings,
    why: str,
    calls: int,
) -> Outcome:
    bound = float(lower.sum())
    tau = best.model.horizon
    paths = best.cells.copy()
    violation, cost = best_key
    extensions = len(horizons) - 1
    extra = {
        "history": history,
        # Each consensus call records its starting plan once before iterating.
        "iterations": sum(1 for h in history if h["phase"] == "consensus") - calls,
        "improve_sweeps": sum(1 for h in history if h["phase"] == "improve"),
        "lns_improvements": sum(1 for h in history if h["phase"] == "lns"),
        "horizons": horizons,
        "update": settings.update,
        "increment": settings.increment,
        "step": settings.step,
        "seed": settings.seed,
        "agent_costs": best.costs.tolist(),
        "start": settings.start,
        "first_valid_time": next((h["time"] for h in history if h["valid"]), None),
        "first_valid_cpu_time": next((h["cpu_time"] for h in history if h["valid"]), None),
    }
    grew = f" (horizon extended from {horizons[0]} to {tau})" if extensions else ""
    if violation <= TOLERANCE:
        status = "optimal" if cost <= bound + COST_TOLERANCE * max(1.0, bound) else "feasible"
        message = f"valid plan after {extra['iterations']} iterations{grew}"
        return Outcome(
            status,
            paths=paths,
            lower_bound=bound,
            horizon=tau,
            message=message,
            extra=extra,
            bound_source="independent",
        )
    stop = "the time limit" if why == "time" else f"{settings.max_iterations} iterations"
    tried = f" at horizons {', '.join(map(str, horizons))}" if extensions else ""
    message = f"no valid plan within {stop}{tried}; the best plan seen has total violation {violation:.4g}"
    return Outcome(
        "unknown",
        paths=paths,
        lower_bound=bound,
        horizon=tau,
        message=message,
        extra=extra,
        bound_source="independent",
    )
