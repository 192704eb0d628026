"""The ``lp`` method: the LP relaxation of the exact model, a proved lower bound.

Same model as :mod:`formulations.milp` (the ``direct`` one, on the
horizon-pruned graphs: a relaxation of a *capped* model would bound only
the plans within the caps), with the arcs in ``[0, 1]``. Its optimum bounds
every plan at this horizon from below (rounded up under the ``time`` rule,
whose costs are integers). When the LP optimum is integral it is a plan, and
optimal; an infeasible LP proves the scenario infeasible at this horizon.

Two engines compute the same LP value. ``arcs`` hands the arc model to
HiGHS whole. ``paths`` is column generation
(:func:`dpcopt.bounds.colgen.colgen_bound`): a path master LP whose columns
are priced by the DP kernel, with the arc model's separation cliques added
only where the fractional solution overloads them (Dantzig-Wolfe: the flow
polytope of a time-expanded DAG is the convex hull of its paths, so the two
optima agree). The arc LP of 20 MovingAI agents does not solve in 300 s; the
path LP of 100 converges in about 20 s.

Examples
--------
>>> from dpcopt.scenario import Agent, GridMap, Scenario
>>> s = Scenario(grid=GridMap.empty(3, 2), agents=(Agent("a", (0, 0), (2, 0)),
...     Agent("b", (2, 0), (0, 0))), moves=4, cost="time", horizon=4, separation=1.0)
>>> out = solve_lp(s)
>>> out.lower_bound <= 6.0, out.extra["model"]["variables"] > 0
(True, True)
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np

from dpcopt.bounds.colgen import colgen_bound
from dpcopt.deadline import Deadline, TimeLimitReached
from dpcopt.errors import OptionError
from dpcopt.feasibility import endpoint_infeasibility
from dpcopt.graph import default_horizon, time_expanded_graphs
from dpcopt.result import Outcome
from dpcopt.scenario import Scenario
from dpcopt.single import independent_paths, infeasibility_reason
from formulations.conflicts import cell_clique_rows, move_clique_rows
from formulations.highs import INTERFACES, run_highs
from formulations.model import build_model

__all__ = ["ENGINES", "solve_lp", "check_lp_options"]

ENGINES = ("auto", "arcs", "paths")
"""``lp``'s engines; ``auto`` is ``paths`` under the ``time`` rule from
:data:`PATHS_FROM` agents on (where it was measured to win), else ``arcs``."""

PATHS_FROM = 10
"""``auto`` picks column generation from this many agents on (``time`` rule)."""


def solve_lp(
    scenario: Scenario,
    *,
    time_limit: float | None = None,
    progress: bool = False,
    horizon: int | None = None,
    interface: str = "highspy",
    verbose: bool = False,
    engine: str = "auto",
) -> Outcome:
    """Solve the LP relaxation of the exact model.

    Parameters
    ----------
    scenario : Scenario
    time_limit : float, optional
        Seconds for the whole method (model building included); HiGHS gets
        what remains and is interrupted at the limit (then ``unknown`` with
        the independent bound).
    progress : bool
        A progress line on stderr.
    horizon : int, optional
        Overrides the scenario's horizon.
    interface : {"highspy", "cvxpy"}
        highspy can be interrupted; cvxpy only obeys HiGHS's own time limit.
    verbose : bool
        HiGHS's raw log on stderr.
    engine : {"auto", "arcs", "paths"}, default "auto"
        ``arcs``: the arc model, solved whole. ``paths``: column generation
        (module docstring); stopped by the time limit before it converges, it
        still returns its best Lagrangian bound (``bound_source`` ``colgen``).
        ``auto``: ``paths`` under the ``time`` rule from :data:`PATHS_FROM`
        agents on, else ``arcs``.

    Returns
    -------
    Outcome
        ``optimal`` with the plan when the relaxation is integral (``arcs``),
        ``unknown`` with ``lower_bound`` otherwise, ``infeasible`` when the LP is
        (``arcs``).

    Examples
    --------
    Both engines give the same value:

    >>> from dpcopt.scenario import Agent, GridMap, Scenario
    >>> s = Scenario(grid=GridMap.from_rows(["@.@", "..."]), moves=4, cost="time",
    ...     separation=1.0, separation_check="steps", horizon=5,
    ...     agents=(Agent("a", (0, 1), (2, 1)), Agent("b", (2, 1), (0, 1))))
    >>> solve_lp(s, engine="arcs").lower_bound == solve_lp(s, engine="paths").lower_bound
    True
    """
    check_lp_options({"horizon": horizon, "interface": interface, "engine": engine})
    deadline = Deadline(time_limit)
    tau = scenario.horizon if horizon is None else int(horizon)
    try:  # the searches on a large map keep the time limit too
        tau = default_horizon(scenario, deadline=deadline) if tau is None else tau
        tegs = time_expanded_graphs(scenario, tau, deadline=deadline)
    except TimeLimitReached as stop:
        return Outcome("unknown", horizon=tau, message=str(stop))
    reason = infeasibility_reason(scenario, tegs)
    if reason is not None:
        return Outcome("infeasible", horizon=tau, message=reason)
    reason = endpoint_infeasibility(scenario, tau)
    if reason is not None:  # a cheap proof: no model needed
        return Outcome("infeasible", horizon=tau, message=reason)
    if engine == "paths" or (
        engine == "auto" and scenario.cost == "time" and scenario.num_agents >= PATHS_FROM
    ):
        return _solve_by_paths(scenario, tegs, tau, deadline)
    try:
        model = build_model(scenario, tau, deadline=deadline)
    except TimeLimitReached as stop:
        return _out_of_time(scenario, tegs, tau, str(stop), {})
    if verbose:
        interface = "highspy"  # HiGHS' log on stderr; cvxpy's verbose output goes to stdout
    left = deadline.remaining()
    # Handing the model to HiGHS cannot be interrupted and costs about as much as
    # building it (4.3 s against 6.3 s at 6.3M columns): do not start what cannot end in time.
    if left is not None and left < model.build_time:
        return _out_of_time(
            scenario,
            tegs,
            tau,
            f"time limit reached: {left:.1f} s left, passing the model to HiGHS takes "
            f"about as long as its build ({model.build_time:.1f} s)",
            {"model": model.sizes()},
        )
    run = run_highs(
        model,
        integral=False,
        deadline=deadline,
        interface=interface,
        progress=progress,
        verbose=verbose,
        label="lp",
    )
    extra = {
        "model": model.sizes(),
        "solve_time": round(run.solve_time, 6),
        "raw_status": run.raw_status,
    }
    message = f"HiGHS status {run.raw_status}"
    if run.kind == "infeasible":
        return Outcome(
            "infeasible",
            horizon=tau,
            message=f"the LP relaxation is infeasible, so is every plan at this horizon ({message})",
            extra=extra,
        )
    if run.kind != "optimal" or run.objective is None:
        return _out_of_time(scenario, tegs, tau, message, extra)
    bound = float(math.ceil(run.objective - 1e-6)) if scenario.cost == "time" else run.objective
    extra["lp_value"] = run.objective
    integral = model.is_integral(run.x)
    extra["integral"] = integral
    if integral:
        return Outcome("optimal", model.invert(run.x), bound, tau, message, extra, "lp")
    fractional = int(np.sum(np.abs(run.x - np.round(run.x)) > 1e-6))
    extra["fractional_variables"] = fractional
    return Outcome(
        "unknown",
        lower_bound=bound,
        horizon=tau,
        message=f"the relaxation is fractional ({fractional} variables); {message}",
        extra=extra,
        bound_source="lp",
    )


def check_lp_options(options: Mapping[str, Any]) -> None:
    """The option values :func:`solve_lp` checks first, without a scenario.

    Also :func:`dpcopt.solve.check_options`'s check of ``lp`` (a benchmark
    suite's options are checked when it loads).

    Parameters
    ----------
    options : mapping
        ``horizon``, ``interface`` and ``engine`` (when given) are read.

    Raises
    ------
    OptionError
        A ``horizon`` that is not an integer >= 0, an unknown ``interface`` or
        ``engine``.

    Examples
    --------
    >>> check_lp_options({"horizon": None, "interface": "simplex"})
    Traceback (most recent call last):
    ...
    dpcopt.errors.OptionError: interface: expected one of cvxpy, highspy (got 'simplex')
    """
    horizon, interface = options["horizon"], options["interface"]
    if horizon is not None and (
        isinstance(horizon, bool) or not isinstance(horizon, (int, np.integer)) or horizon < 0
    ):
        raise OptionError("expected an integer >= 0", key="horizon", value=horizon)
    if interface not in INTERFACES:
        raise OptionError(
            f"expected one of {', '.join(INTERFACES)}", key="interface", value=interface
        )
    engine = options.get("engine", "auto")
    if not isinstance(engine, str) or engine not in ENGINES:
        raise OptionError(f"expected one of {', '.join(ENGINES)}", key="engine", value=engine)


def _solve_by_paths(scenario: Scenario, tegs, tau: int, deadline: Deadline) -> Outcome:
    """The LP value by column generation, with the arc model's own separation cliques."""
    r = scenario.separation
    if r > 0:
        graph = tegs[0].graph
        cliques = (
            cell_clique_rows(graph, r),
            move_clique_rows(graph, r, scenario.separation_check),
        )
    else:
        cliques = ([], [])
    res = colgen_bound(scenario, tegs, deadline=deadline, cliques=cliques)
    extra = {
        "engine": "paths",
        "converged": res.converged,
        "iterations": res.iterations,
        "columns": res.columns,
        "rows": res.rows,
        "dp_calls": res.dp_calls,
    }
    if res.converged:
        extra["lp_value"] = res.value
        how = f"the LP relaxation by column generation: converged in {res.iterations} rounds"
    else:
        how = (
            f"column generation stopped after {res.iterations} rounds before converging:"
            " a Lagrangian bound, at most the LP value"
        )
    if res.skipped:
        how += f" (left out: {', '.join(res.skipped)})"
    source = "lp" if res.converged and not res.skipped else "colgen"
    return Outcome(
        "unknown", lower_bound=res.bound, horizon=tau, message=how, extra=extra, bound_source=source
    )


def _out_of_time(scenario: Scenario, tegs, tau: int, message: str, extra: dict) -> Outcome:
    """``unknown`` with the independent bound (each agent alone), which costs milliseconds."""
    _, alone = independent_paths(scenario, tegs)
    return Outcome(
        "unknown",
        lower_bound=float(alone.sum()),
        horizon=tau,
        message=message,
        extra=extra,
        bound_source="independent",
    )
