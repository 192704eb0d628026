"""``solve_dpc``: the DPC method of :func:`dpcopt.solve` (options, horizon, honesty)."""

from __future__ import annotations

import math
import sys
from typing import Any

import numpy as np

from dpcopt.dpc.improve import improve
from dpcopt.dpc.loop import COST_TOLERANCE, Clock, Context, Plan, consensus
from dpcopt.dpc.options import Settings, check_count
from dpcopt.dpc.penalties import TOLERANCE, penalty_model
from dpcopt.errors import OptionError
from dpcopt.graph import default_horizon, time_expanded_graphs
from dpcopt.independent import independent_paths, infeasibility_reason
from dpcopt.result import Outcome
from dpcopt.scenario import Scenario

__all__ = ["solve_dpc", "extended_horizon"]


def extended_horizon(horizon: int) -> int:
    """The next horizon DPC tries: ``h + max(2, ceil(h / 4))`` (the default slack rule again).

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
    weights: str = "both",
    avoid: float = 1e-3,
    jitter: float = 1e-3,
    inertia: float = 0.5,
    seed: int = 0,
    improve: bool = True,
    max_improve_sweeps: int = 20,
    horizon: int | None = None,
    max_extensions: int = 3,
    patience: int = 50,
    bound: bool = True,
) -> Outcome:
    """Distributed path consensus (paper section 4.3, eqs. 21-25).

    Parameters
    ----------
    scenario : Scenario
    time_limit : float, optional
        Seconds; at the limit the best plan seen is returned.
    progress : bool
        A progress bar over the iterations on stderr.
    max_iterations : int
        Consensus iterations in all (over every horizon tried).
    update : {"sequential", "synchronous"}
        Gauss-Seidel (agents one after the other, order from ``seed``) or
        Jacobi (all against the paths of the previous iteration).
    increment : {"constant", "proportional", "multiplicative"}
        How a violated weight grows (:mod:`dpcopt.dpc.weights`).
    step : float
        The increment's size.
    weights : {"both", "pair", "step"}
        Where a violated pair's weights grow: at the violated steps, at all
        its steps, or both (:mod:`dpcopt.dpc.weights`).
    avoid : float
        A fixed price per unit of violation added to every weight, so that
        among equal-cost paths a best response picks one that avoids the
        others (a conflict-avoidance tie-break, as in CBS); 0 disables it.
    jitter : float
        A seeded random price per node and step, at most ``jitter`` over a
        whole path, that breaks ties between equal-cost paths; 0 disables it.
    inertia : float
        Synchronous updates only: the probability that an agent keeps its
        path in an iteration (seeded coin flips), which breaks the symmetric
        oscillation of simultaneous best responses; 0 disables it.
    seed : int
        Seeds the agent order and the jitter: the same seed gives the same plan.
    improve : bool
        After the first valid plan, run improvement sweeps.
    max_improve_sweeps : int
    horizon : int, optional
        The starting horizon when the scenario leaves it open (default:
        :func:`dpcopt.graph.default_horizon`); must agree with the scenario's.
    max_extensions : int
        When the horizon is the planner's and no valid plan is found, extend
        it (:func:`extended_horizon`) up to this many times.
    patience : int
        When the horizon is the planner's, move on to a longer one after this
        many iterations without a new lowest total violation.
    bound : bool
        Spend a bounded share of the time (:data:`dpcopt.bounds.DEFAULT_BOUND_SHARE`
        of the limit, else twice DPC's own time and at least 1 s) on a
        stronger lower bound (:func:`dpcopt.bounds.team_bound`) for a valid plan.

    Returns
    -------
    Outcome
        ``optimal`` when the plan's cost meets the lower bound, ``feasible``
        for another valid plan, ``infeasible`` when no plan can exist (a goal
        unreachable, a horizon too short, starts or goals that break a
        constraint), otherwise ``unknown`` with the best plan seen.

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
        scope=weights,
        avoid=avoid,
        jitter=jitter,
        inertia=inertia,
        improve=improve,
        max_improve_sweeps=max_improve_sweeps,
        seed=seed,
        patience=patience,
    )
    check_count(max_extensions, "max_extensions", minimum=0)
    fixed = scenario.horizon is not None
    if horizon is not None:
        check_count(horizon, "horizon", minimum=0)
        if fixed and horizon != scenario.horizon:
            raise OptionError(
                f"the scenario fixes the horizon at {scenario.horizon}",
                key="horizon",
                value=horizon,
            )
    tau = int(horizon) if horizon is not None else default_horizon(scenario)
    clock = Clock(time_limit)
    tegs = time_expanded_graphs(scenario, tau)
    reason = infeasibility_reason(scenario, tegs) or _endpoint_conflict(scenario, tau)
    if reason is not None:
        return Outcome("infeasible", horizon=tau, message=reason)

    from tqdm import tqdm

    bar = tqdm(desc="dpc", unit="it", file=sys.stderr, disable=not progress, leave=False)
    try:
        out = _run(
            scenario,
            settings,
            clock,
            tau,
            tegs,
            bar,
            extendable=not fixed,
            max_extensions=max_extensions,
        )
    finally:
        bar.close()
    if bound and out.status == "feasible":
        from dpcopt.bounds import DEFAULT_BOUND_SHARE, MIN_BOUND_TIME, with_team_bound

        spent = clock.elapsed()
        budget = max(MIN_BOUND_TIME, 2.0 * spent)
        if time_limit is not None:
            budget = min(budget, max(time_limit - spent, 0.0), DEFAULT_BOUND_SHARE * time_limit)
        cost = float(sum(out.extra["agent_costs"]))
        out = with_team_bound(scenario, out, plan_cost=cost, time_limit=budget)
    return out


def _run(
    scenario, settings, clock, tau, tegs, bar, *, extendable: bool, max_extensions: int
) -> Outcome:
    rng = np.random.default_rng(settings.seed)
    history: list[dict[str, Any]] = []
    horizons = [tau]
    best: tuple[tuple[float, float], Plan, np.ndarray] | None = None
    budget, iteration = settings.max_iterations, 0
    while True:
        # Each horizon starts afresh: weights learnt where no plan existed mislead at a longer one.
        start, lower = independent_paths(scenario, tegs)
        model = penalty_model(scenario, tau)
        goals = model.graph.nodes(scenario.goals)
        plan = Plan(model, model.graph.nodes(start), goals, scenario.cost)
        weights = np.zeros((scenario.num_agents, scenario.num_agents, tau + 1))
        ctx = Context(model, tegs, scenario.cost, lower, settings, clock, rng, bar, history)
        ctx.iteration = iteration
        last = not extendable or len(horizons) > max_extensions
        patience = None if last else settings.patience
        plan, weights, why, used = consensus(ctx, plan, weights, budget=budget, patience=patience)
        budget -= used
        if why == "valid" and settings.improve:
            plan = improve(ctx, plan, weights, model.graph.nodes(start))
        iteration = ctx.iteration
        if best is None or ctx.best_key < best[0]:
            best = (ctx.best_key, ctx.best, lower)
        if why in ("valid", "time") or last or budget <= 0:
            break
        tau = extended_horizon(tau)
        horizons.append(tau)
        tegs = time_expanded_graphs(scenario, tau)
    key, plan, lower = best
    return _outcome(plan, key, lower, history, horizons, settings, why)


def _outcome(
    best: Plan,
    best_key: tuple[float, float],
    lower: np.ndarray,
    history: list[dict[str, Any]],
    horizons: list[int],
    settings: Settings,
    why: str,
) -> Outcome:
    bound = float(lower.sum())
    tau = best.model.horizon
    paths = best.cells.copy()
    violation, cost = best_key
    extensions = len(horizons) - 1
    extra = {
        "history": history,
        "iterations": sum(1 for h in history if h["phase"] == "consensus") - len(horizons),
        "improve_sweeps": sum(1 for h in history if h["phase"] == "improve"),
        "horizons": horizons,
        "update": settings.update,
        "increment": settings.increment,
        "step": settings.step,
        "seed": settings.seed,
        "agent_costs": best.costs.tolist(),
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


def _endpoint_conflict(scenario: Scenario, horizon: int) -> str | None:
    """A constraint broken at ``t = 0`` by the starts or at ``t = horizon`` by the goals.

    Both are fixed, so such a scenario has no plan at this horizon, nor at any
    longer one (the last communication window stays active past its end).
    """
    r = scenario.separation
    limits = scenario.communication_limits(horizon)
    names = scenario.agent_names
    for what, cells, t in (("starts", scenario.starts, 0), ("goals", scenario.goals, horizon)):
        d = np.hypot(*(cells[:, None, :] - cells[None, :, :]).transpose(2, 0, 1).astype(float))
        k_all = len(cells)
        for k in range(k_all):
            for l in range(k + 1, k_all):
                if r > 0 and d[k, l] < r - TOLERANCE:
                    return f"the {what} of {names[k]!r} and {names[l]!r} are {d[k, l]:.4g} apart, closer than r = {r:g}"
                if d[k, l] > limits[t, k, l] + TOLERANCE:
                    return (
                        f"the {what} of {names[k]!r} and {names[l]!r} are {d[k, l]:.4g} apart at step {t},"
                        f" beyond the communication distance {limits[t, k, l]:g}"
                    )
    return None
