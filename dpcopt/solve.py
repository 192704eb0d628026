"""The front door: ``dpcopt.solve(scenario, method=..., **options) -> Result``.

Like ``scipy.optimize.linprog(method=...)``: one entry point, one private
module per method, one :class:`~dpcopt.result.Result` type. Each method is a
function ``f(scenario, *, time_limit=None, progress=False, ...) -> Outcome``
whose keyword-only parameters are its options; anything else is rejected
with the list of valid options. The front door times the method, checks the
plan with the independent validator, prices it by the contract, and never
lets an invalid plan through as ``optimal`` or ``feasible``.

Methods never call the front door themselves. When an option names another
method (``milp``'s ``warm_start="dpc"``, ``qp``'s ``start="dpc"``; see
:data:`CHAINS`), the front door runs that method first, through itself, on a
share of the time limit, and hands its :class:`~dpcopt.result.Result` to the
main method, which gets the rest of the time.
"""

from __future__ import annotations

import importlib
import inspect
import math
from collections.abc import Callable
from dataclasses import replace
from os import PathLike
from typing import Any

from dpcopt.deadline import Deadline, TimeLimitReached
from dpcopt.errors import InputError, OptionError
from dpcopt.feasibility import preflight
from dpcopt.result import SUCCESS, Outcome, Result, relative_gap
from dpcopt.scenario import Scenario

__all__ = ["solve", "METHODS", "CHAINS", "method_options", "register_method"]

# name -> "module:function"; imported on first use so that, e.g., cvxpy is
# only loaded by the methods that need it.
METHODS: dict[str, str] = {
    "independent": "dpcopt.independent:solve_independent",
    "dpc": "dpcopt.dpc:solve_dpc",
    "milp": "formulations.milp:solve_milp",
    "lp": "formulations.lp:solve_lp",
    "qp": "formulations.qp:solve_qp",
}
_LOADED: dict[str, Callable[..., Outcome]] = {}

# method -> (option, share of the time limit, same horizon): when that option is a
# method name, the front door runs that method first and passes its Result instead.
# milp's warm start must be at milp's own horizon (a longer plan cannot start it);
# qp refines whatever horizon its start plan chose.
CHAINS: dict[str, tuple[str, float, bool]] = {
    "milp": ("warm_start", 0.25, True),
    "qp": ("start", 0.5, False),
}
BOUND_TOLERANCE = 1e-9  # relative: a bound this close to the cost proves optimality


def register_method(name: str, func: Callable[..., Outcome] | str) -> None:
    """Add a method to the table (a callable, or ``"module:function"``)."""
    if callable(func):
        _LOADED[name] = func
        METHODS[name] = f"{func.__module__}:{func.__qualname__}"
    else:
        METHODS[name] = func
        _LOADED.pop(name, None)


def _method(name: str) -> Callable[..., Outcome]:
    if not isinstance(name, str) or name not in METHODS:
        raise OptionError(
            f"unknown method (expected one of {', '.join(METHODS)})", key="method", value=name
        )
    if name not in _LOADED:
        module, _, func = METHODS[name].partition(":")
        _LOADED[name] = getattr(importlib.import_module(module), func)
    return _LOADED[name]


def method_options(method: str) -> dict[str, Any]:
    """The options a method takes, with their defaults.

    Examples
    --------
    >>> sorted(method_options("independent"))
    ['progress', 'time_limit']
    """
    sig = inspect.signature(_method(method))
    return {
        p.name: p.default
        for p in sig.parameters.values()
        if p.kind is inspect.Parameter.KEYWORD_ONLY
    }


def solve(scenario: Scenario, method: str = "dpc", **options: Any) -> Result:
    """Plan paths for every agent of ``scenario``.

    Parameters
    ----------
    scenario : Scenario
    method : {"dpc", "independent", "milp", "lp", "qp"}
    **options
        The method's options (see :func:`method_options`); every method takes
        ``time_limit`` (seconds, for the whole call, a chained start included)
        and ``progress`` (a bar on stderr). An option listed in :data:`CHAINS`
        (``milp``'s ``warm_start``, ``qp``'s ``start``) may name a method: it
        runs first, through this function, and its Result is passed on.
        The front door also takes ``memory_limit`` (GB, default 4): a solve
        whose estimated memory exceeds it is refused (see :mod:`dpcopt.memory`);
        and ``precheck`` (default True): False skips the cheap infeasibility
        proofs of :mod:`dpcopt.feasibility`, to test a method's own proofs.

    Raises
    ------
    OptionError
        An unknown method or option, or a bad ``time_limit``, ``progress`` or ``horizon``.
    InputError
        The solve's estimated memory exceeds ``memory_limit``.

    Returns
    -------
    Result

    Examples
    --------
    >>> from dpcopt.scenario import Agent, GridMap, Scenario
    >>> s = Scenario(grid=GridMap.empty(4, 1), agents=(Agent("a", (0, 0), (3, 0)),), horizon=4)
    >>> r = solve(s, method="independent")
    >>> r.status, r.cost, r.paths["a"][-1]
    ('optimal', 3.0, (3, 0))
    """
    if isinstance(scenario, (str, PathLike)):
        from dpcopt.loading import load_scenario

        scenario = load_scenario(scenario)
    if not isinstance(scenario, Scenario):
        raise OptionError(
            "expected a Scenario or a scenario file's path",
            key="scenario",
            value=type(scenario).__name__,
        )
    func = _method(method)
    # The front door's own options, not the method's.
    memory_limit = options.pop("memory_limit", None)
    precheck = options.pop("precheck", True)
    if not isinstance(precheck, bool):
        raise OptionError("expected true or false", key="precheck", value=precheck)
    valid = method_options(method)
    unknown = sorted(set(options) - set(valid))
    if unknown:
        raise OptionError(
            f"unknown option for method {method!r} (valid: {', '.join(sorted(valid))})",
            key=unknown[0],
            value=options[unknown[0]],
        )
    time_limit = options.get("time_limit")
    if time_limit is not None and (
        isinstance(time_limit, bool)
        or not isinstance(time_limit, (int, float))
        or not math.isfinite(time_limit)
        or time_limit <= 0
    ):
        raise OptionError(
            "expected a finite number of seconds > 0", key="time_limit", value=time_limit
        )
    if not isinstance(options.get("progress", False), bool):
        raise OptionError("expected true or false", key="progress", value=options["progress"])
    if options.get("horizon") is not None:
        # A method's horizon option re-poses the problem: the plan is checked at that horizon.
        try:
            scenario = scenario.with_horizon(options["horizon"])
        except InputError as exc:
            raise OptionError(exc.reason, key="horizon", value=options["horizon"]) from None
    deadline = Deadline(time_limit)
    front = {"memory_limit": memory_limit, "precheck": precheck}
    try:
        # Cheap proofs of infeasibility and the memory estimate come before the method builds
        # anything. One search per start and goal, cached for the method; the deadline stops
        # it on large maps only, so that a method may still return a first plan on a small one.
        reason = preflight(
            scenario, method, memory_limit=memory_limit, deadline=deadline, infeasibility=precheck
        )
        if reason is not None:
            outcome = Outcome("infeasible", horizon=scenario.horizon, message=reason)
        else:
            options = _run_chained(scenario, method, options, valid, deadline, front)
            if time_limit is not None:
                # what the checks and a chained run left; never 0, so the method still
                # returns its best so far
                options = {**options, "time_limit": max(deadline.remaining(), 1e-3)}
            outcome = func(scenario, **options)
            if time_limit is not None and outcome.message:  # say the limit the user gave
                given, left = (
                    f"time limit of {time_limit:g} s",
                    f"time limit of {options['time_limit']:g} s",
                )
                outcome = replace(outcome, message=outcome.message.replace(left, given))
    except TimeLimitReached as exc:  # a stage that could not return a partial result
        outcome = Outcome("unknown", horizon=scenario.horizon, message=str(exc))
    return finish(scenario, method, outcome, deadline.elapsed())


def _run_chained(
    scenario: Scenario,
    method: str,
    options: dict[str, Any],
    valid: dict[str, Any],
    deadline: Deadline,
    front: dict[str, Any],
) -> dict[str, Any]:
    """``options`` with a chained method's name (see :data:`CHAINS`) replaced by its Result."""
    if method not in CHAINS:
        return options
    key, share, same_horizon = CHAINS[method]
    first = options.get(key, valid.get(key))
    if not isinstance(first, str):
        return options  # a plan, a Result or None: the method reads it itself
    choices = [m for m in METHODS if m not in CHAINS]
    if first not in choices:
        raise OptionError(
            f"expected a plan or a method to run first ({', '.join(choices)})",
            key=key,
            value=first,
        )
    chained = scenario
    if same_horizon and scenario.horizon is None:
        from dpcopt.graph import default_horizon

        chained = scenario.with_horizon(default_horizon(scenario))
    sub: dict[str, Any] = {k: v for k, v in front.items() if v is not None}
    if deadline.limit is not None:
        sub["time_limit"] = max(deadline.limit * share, 1e-3)
    if "progress" in options:
        sub["progress"] = options["progress"]
    return {**options, key: solve(chained, method=first, **sub)}


def finish(scenario: Scenario, method: str, outcome: Outcome, solve_time: float) -> Result:
    """Validate, price and make honest a method's :class:`Outcome`."""
    from dpcopt.validate import validate_plan

    status, message = outcome.status, outcome.message
    names = scenario.agent_names
    paths = None
    cost = None
    violations: tuple = ()
    if outcome.paths is not None:
        paths = {n: outcome.paths[k].tolist() for k, n in enumerate(names)}
        check = validate_plan(scenario, paths, horizon=outcome.horizon)
        violations = check.violations
        cost = check.cost
        if violations and status in SUCCESS:
            status = "unknown"
            n = len(violations)
            note = f"the validator rejected the plan ({n} violation{'s' if n != 1 else ''})"
            message = f"{message}; {note}" if message else note
    elif status in SUCCESS:
        status, message = "unknown", (message or "the method returned no plan")
    lower_bound, bound_source = outcome.lower_bound, outcome.bound_source
    if status == "optimal" and lower_bound is None:
        lower_bound, bound_source = cost, method
    if status == "infeasible":
        lower_bound = bound_source = None
    if status in SUCCESS and cost is not None and lower_bound is not None:
        # Summation order can put a proved bound a few ulps above the same cost.
        if lower_bound >= cost - BOUND_TOLERANCE * max(1.0, abs(cost)):
            lower_bound = cost
            status = "optimal"  # a valid plan that meets a proved bound is optimal
    gap = relative_gap(cost, lower_bound) if status in SUCCESS else None
    trajectory, trajectory_cost, trajectory_bound, message = _finish_trajectory(
        scenario, outcome, status, message
    )
    return Result(
        status=status,
        method=method,
        cost=cost,
        lower_bound=lower_bound,
        gap=gap,
        solve_time=solve_time,
        horizon=outcome.horizon,
        paths=paths,
        violations=violations,
        message=message,
        extra=outcome.extra,
        bound_source=bound_source if lower_bound is not None else None,
        trajectory=trajectory,
        trajectory_cost=trajectory_cost,
        trajectory_lower_bound=trajectory_bound,
    )


def _finish_trajectory(scenario: Scenario, outcome: Outcome, status: str, message: str | None):
    """A continuous method's trajectory, checked and measured by the continuous validator.

    ``trajectory_cost`` is the validator's length, not the method's claim; an
    invalid trajectory is dropped (with a note), and a bound above the length
    it bounds is clamped to it, as for the grid cost.
    """
    if outcome.trajectory is None or status not in SUCCESS:
        return None, None, None, message
    from dpcopt.continuous import validate_trajectory

    check = validate_trajectory(scenario, outcome.trajectory, horizon=outcome.horizon)
    if not check.valid:
        note = f"trajectory dropped: {check.violations[0].message}"
        return None, None, None, f"{message}; {note}" if message else note
    bound = outcome.trajectory_lower_bound
    if bound is not None and bound >= check.length - BOUND_TOLERANCE * max(1.0, check.length):
        bound = check.length
    return outcome.trajectory, check.length, bound, message
