"""The front door: ``dpcopt.solve(scenario, method=..., **options) -> Result``.

Like ``scipy.optimize.linprog(method=...)``: one entry point, one private
module per method, one :class:`~dpcopt.result.Result` type. Each method is a
function ``f(scenario, *, time_limit=None, progress=False, ...) -> Outcome``
whose keyword-only parameters are its options; anything else is rejected
with the list of valid options. The front door times the method, checks the
plan with the independent validator, prices it by the contract, and never
lets an invalid plan through as ``optimal`` or ``feasible``.
"""

from __future__ import annotations

import importlib
import inspect
import math
import time
from collections.abc import Callable
from dataclasses import replace
from os import PathLike
from typing import Any

from dpcopt.deadline import Deadline, TimeLimitReached
from dpcopt.errors import InputError, OptionError
from dpcopt.feasibility import preflight
from dpcopt.result import SUCCESS, Outcome, Result, relative_gap
from dpcopt.scenario import Scenario

__all__ = ["solve", "METHODS", "method_options", "register_method"]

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
        ``time_limit`` (seconds) and ``progress`` (a bar on stderr). The front door
        also takes ``memory_limit`` (GB, default 4): a solve whose estimated
        memory exceeds it is refused (see :mod:`dpcopt.memory`); and
        ``precheck`` (default True): False skips the cheap infeasibility
        proofs of :mod:`dpcopt.feasibility`, to test a method's own proofs.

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
    start = time.perf_counter()
    # Cheap proofs of infeasibility and the memory estimate come before the method builds anything.
    deadline = Deadline(time_limit)
    try:
        # One search per start and goal, cached for the method; the deadline stops it on
        # large maps only, so that a method may still return a first plan on a small one.
        reason = preflight(
            scenario, method, memory_limit=memory_limit, deadline=deadline, infeasibility=precheck
        )
        if reason is not None:
            outcome = Outcome("infeasible", horizon=scenario.horizon, message=reason)
        else:
            if time_limit is not None:  # the limit covers the checks too
                options["time_limit"] = max(deadline.remaining(), 1e-3)
            outcome = func(scenario, **options)
            if time_limit is not None and outcome.message:  # say the limit the user gave
                given, left = (
                    f"time limit of {time_limit:g} s",
                    f"time limit of {options['time_limit']:g} s",
                )
                outcome = replace(outcome, message=outcome.message.replace(left, given))
    except TimeLimitReached as exc:  # a stage that could not return a partial result
        outcome = Outcome("unknown", horizon=scenario.horizon, message=str(exc))
    elapsed = time.perf_counter() - start
    return finish(scenario, method, outcome, elapsed)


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
    )
