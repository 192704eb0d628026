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
from collections.abc import Callable, Mapping
from dataclasses import replace
from os import PathLike
from typing import Any

from dpcopt.deadline import Deadline, TimeLimitReached
from dpcopt.errors import InputError, OptionError
from dpcopt.feasibility import preflight
from dpcopt.result import SUCCESS, Outcome, Result, relative_gap
from dpcopt.scenario import Scenario, check_horizon

__all__ = [
    "solve",
    "METHODS",
    "CHAINS",
    "OPTION_CHECKS",
    "method_options",
    "check_options",
    "register_method",
]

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

# name -> "module:function": the method's check of its option values without a scenario,
# ``check(options)`` with every keyword option filled in (the same validators the method
# runs first). check_options (and so solve) runs it; a method without one is checked by
# its signature alone until it runs.
OPTION_CHECKS: dict[str, Callable[[Mapping[str, Any]], None] | str] = {
    "dpc": "dpcopt.dpc.checks:check_dpc_options",
    "milp": "formulations.milp_options:check_milp_options",
    "lp": "formulations.lp:check_lp_options",
    "qp": "formulations.qp:check_qp_options",
}
_FRONT = ("memory_limit", "precheck")  # the front door's own options, not a method's

# method -> (option, share of the time limit, same horizon): when that option is a
# method name, the front door runs that method first and passes its Result instead.
# milp's warm start must be at milp's own horizon (a longer plan cannot start it);
# qp refines whatever horizon its start plan chose.
CHAINS: dict[str, tuple[str, float, bool]] = {
    "milp": ("warm_start", 0.25, True),
    "qp": ("start", 0.5, False),
}
BOUND_TOLERANCE = 1e-9  # relative: a bound this close to the cost proves optimality
CLAIM_TOLERANCE = 1e-6  # relative: a method that claims optimality may have this margin


def register_method(
    name: str,
    func: Callable[..., Outcome] | str,
    *,
    check: Callable[[Mapping[str, Any]], None] | str | None = None,
) -> None:
    """Add a method to the table (a callable, or ``"module:function"``).

    The method is then available as ``solve(scenario, method=name)``; its
    keyword-only parameters become its options (see :func:`method_options`).
    Registering an existing name replaces it (and its option check).

    Parameters
    ----------
    name : str
        The method's name, the key in :data:`METHODS`.
    func : callable or str
        ``func(scenario, *, time_limit=None, progress=False, ...) -> Outcome``, or
        its ``"module:function"`` path, imported on first use.
    check : callable or str, optional
        ``check(options)``, the method's check of its option values without a
        scenario (every option filled in; raises
        :class:`~dpcopt.errors.OptionError`), or its ``"module:function"``
        path: :data:`OPTION_CHECKS`, run by :func:`check_options`. None: the
        signature check alone.

    Examples
    --------
    >>> from dpcopt.result import Outcome
    >>> def give_up(scenario, *, time_limit=None, progress=False):
    ...     return Outcome("unknown", message="did not try")
    >>> register_method("give_up", give_up)
    >>> method_options("give_up")
    {'time_limit': None, 'progress': False}
    >>> from dpcopt.scenario import Agent, GridMap, Scenario
    >>> s = Scenario(grid=GridMap.empty(2, 1), agents=(Agent("a", (0, 0), (1, 0)),), horizon=1)
    >>> solve(s, method="give_up").message
    'did not try'
    >>> del METHODS["give_up"], _LOADED["give_up"]  # leave the table as it was
    """
    if callable(func):
        _LOADED[name] = func
        METHODS[name] = f"{func.__module__}:{func.__qualname__}"
    else:
        METHODS[name] = func
        _LOADED.pop(name, None)
    if check is None:
        OPTION_CHECKS.pop(name, None)
    else:
        OPTION_CHECKS[name] = check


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

    Parameters
    ----------
    method : str
        A key of :data:`METHODS`; its module is imported if it was not yet.

    Returns
    -------
    dict
        ``{option: default}`` for each keyword-only parameter of the method's
        function, in signature order. A chained option (:data:`CHAINS`) shows its
        default method name, e.g. ``method_options("qp")["start"] == "dpc"``.

    Raises
    ------
    OptionError
        When ``method`` is not a registered method.

    Examples
    --------
    >>> sorted(method_options("independent"))
    ['progress', 'time_limit']
    >>> method_options("dpc")["max_iterations"]
    200
    >>> method_options("simplex")
    Traceback (most recent call last):
    ...
    dpcopt.errors.OptionError: method: unknown method (expected one of independent, dpc, milp, lp, qp) (got 'simplex')
    """
    sig = inspect.signature(_method(method))
    return {
        p.name: p.default
        for p in sig.parameters.values()
        if p.kind is inspect.Parameter.KEYWORD_ONLY
    }


def check_options(method: str, options: Mapping[str, Any]) -> None:
    """Check a method's options as :func:`solve` does, without a scenario: nothing is built.

    The checks, in order: the method is registered; every option is a
    keyword-only parameter of its function (or ``memory_limit``/``precheck``,
    the front door's own); ``time_limit`` is a finite number > 0,
    ``progress`` and ``precheck`` are bools, ``memory_limit`` a number of GB
    > 0 and ``horizon`` an integer in ``0..MAX_HORIZON``; a chained option
    (:data:`CHAINS`) that names a method names one that can run first; then
    the method's own check of its values (:data:`OPTION_CHECKS`). What needs
    the scenario (a plan given as an option, a horizon other than the
    scenario's) is checked when it runs.

    Parameters
    ----------
    method : str
        A key of :data:`METHODS`.
    options : mapping
        Option name -> value, as passed to :func:`solve`.

    Raises
    ------
    OptionError
        The first bad option, naming it and its value (an unknown one with the
        list of valid options).

    Examples
    --------
    >>> check_options("dpc", {"step": 0.5, "update": "synchronous"})
    >>> check_options("dpc", {"update": "gauss"})
    Traceback (most recent call last):
    ...
    dpcopt.errors.OptionError: update: expected one of sequential, synchronous (got 'gauss')
    >>> check_options("milp", {"warm_start": "qp"})
    Traceback (most recent call last):
    ...
    dpcopt.errors.OptionError: warm_start: expected a plan or a method to run first (independent, dpc, lp) (got 'qp')
    """
    valid = method_options(method)
    unknown = sorted(set(options) - set(valid) - set(_FRONT))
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
    for key in ("progress", "precheck"):
        if key in options and not isinstance(options[key], bool):
            raise OptionError("expected true or false", key=key, value=options[key])
    if options.get("memory_limit") is not None:
        from dpcopt.memory import check_limit

        try:
            check_limit(options["memory_limit"])
        except InputError as exc:
            raise OptionError(
                exc.reason, key="memory_limit", value=options["memory_limit"]
            ) from None
    if options.get("horizon") is not None:
        try:
            check_horizon(options["horizon"])
        except InputError as exc:
            raise OptionError(exc.reason, key="horizon", value=options["horizon"]) from None
    _check_chained(method, {**valid, **options})
    check = OPTION_CHECKS.get(method)
    if isinstance(check, str):
        module, _, name = check.partition(":")
        check = getattr(importlib.import_module(module), name)
    if check is not None:
        check({**valid, **{k: v for k, v in options.items() if k not in _FRONT}})


def _check_chained(method: str, options: Mapping[str, Any]) -> None:
    """A chained option that names a method must name one that can run first."""
    if method not in CHAINS:
        return
    key = CHAINS[method][0]
    first = options.get(key)
    choices = [m for m in METHODS if m not in CHAINS]
    if isinstance(first, str) and first not in choices:
        raise OptionError(
            f"expected a plan or a method to run first ({', '.join(choices)})",
            key=key,
            value=first,
        )


def solve(scenario: Scenario, method: str = "dpc", **options: Any) -> Result:
    """Plan paths for every agent of ``scenario``.

    One entry point for every method. The front door checks the options
    against the method's signature, runs the method (after a chained start,
    if any) under one :class:`~dpcopt.deadline.Deadline`, checks the plan with
    the independent validator (:func:`dpcopt.validate.validate_plan`), prices
    it by the scenario's cost rule and makes the status honest: a plan the
    validator rejects is never ``optimal`` or ``feasible``, and a valid plan
    whose cost meets a proved bound is ``optimal``.

    Parameters
    ----------
    scenario : Scenario or str or os.PathLike
        The problem; a path is read with :func:`dpcopt.loading.load_scenario`.
    method : {"dpc", "independent", "milp", "lp", "qp"}, default "dpc"
        Any key of :data:`METHODS` (more with :func:`register_method`):

        - ``"dpc"``: distributed path consensus (paper section 4.3), a
          heuristic with a lower bound from the agents' own cheapest paths;
          extends an open horizon when it finds no valid plan
          (:func:`dpcopt.dpc.solve_dpc`).
        - ``"independent"``: each agent's cheapest path alone, ignoring
          separation and communication; ``optimal`` when those happen to hold,
          ``unknown`` with the plan and its violations otherwise.
        - ``"milp"``: the exact mixed-integer model, solved by HiGHS
          (:func:`formulations.milp.solve_milp`); proves optimality or
          infeasibility at the horizon, or stops at ``time_limit`` with its
          best plan and bound.
        - ``"lp"``: the LP relaxation of that model
          (:func:`formulations.lp.solve_lp`): a lower bound, and a plan only
          when the relaxation is integral.
        - ``"qp"``: refines a grid plan into a smooth continuous trajectory
          (:func:`formulations.qp.solve_qp`); the grid plan and its status are
          the start's, the trajectory goes in ``Result.trajectory``.
    **options
        The method's keyword-only options; :func:`method_options` lists them
        with their defaults, and anything else is rejected. Common ones:

        time_limit : float, optional
            Seconds (finite, > 0) for the whole call, a chained start
            included; at the limit a method returns its best so far. Default:
            no limit.
        progress : bool, default False
            A progress bar or solver log on stderr.
        horizon : int, optional (``dpc``, ``milp``, ``lp``, ``qp``)
            Re-poses the problem at this horizon ``tau`` (each path has
            ``tau + 1`` cells); the plan is checked at it.
        warm_start : None, plan, Result or method name, default "dpc" (``milp``)
            A start plan for HiGHS. A method name (any method not in
            :data:`CHAINS`) runs that method first, through this function, on
            a quarter of ``time_limit`` and at ``milp``'s horizon; its
            :class:`~dpcopt.result.Result` is passed on and ``milp`` gets
            the rest of the time. ``None`` starts cold.
        start : plan, Result or method name, default "dpc" (``qp``)
            The grid plan to refine; a method name runs first on half of
            ``time_limit``, at whatever horizon it chooses.
        memory_limit : float, default 4
            Gigabytes: a solve whose estimated memory (:mod:`dpcopt.memory`)
            exceeds it is refused as bad input, before anything is built.
        precheck : bool, default True
            Run the cheap infeasibility proofs of :mod:`dpcopt.feasibility`
            first; False leaves every proof to the method (to test its own).

    Returns
    -------
    Result
        ``status`` is one of :data:`dpcopt.result.STATUSES`:

        - ``"optimal"``: a valid plan whose cost meets a proved lower bound;
        - ``"feasible"``: a valid plan, optimality not proved (``lower_bound``
          and ``gap`` when a bound is known);
        - ``"infeasible"``: proved that no valid plan exists at ``horizon``
          (``message`` says why; no plan, no bound);
        - ``"unknown"``: no valid plan and nothing proved about the optimum (a
          time limit, a heuristic that did not converge, a plan the validator
          rejected: ``paths`` and ``violations`` then show it); a proved
          ``lower_bound`` may still be given.

        ``solve_time`` is the wall time of the whole call (a chained start
        included, loading a scenario file not).

    Raises
    ------
    OptionError
        An unknown method or option; ``time_limit`` not a finite number > 0;
        ``progress`` not a bool; a ``horizon`` the scenario rejects; a chained
        option naming a method that cannot run first; ``scenario`` neither a
        :class:`~dpcopt.scenario.Scenario` nor a path. A method may raise its
        own :class:`OptionError` for a bad value of its other options.
    InputError
        When ``scenario`` is a path and the file is missing or malformed, or
        the solve's estimated memory exceeds ``memory_limit``.

    See Also
    --------
    method_options : The options of a method, with their defaults.
    register_method : Add a method.
    dpcopt.compare.compare_methods : Run several methods on one scenario.
    dpcopt.summary.summarize : The result as the lines ``dpcopt solve`` prints.
    dpcopt.validate.validate_plan : The independent validator.

    Examples
    --------
    >>> from dpcopt.scenario import Agent, GridMap, Scenario
    >>> s = Scenario(grid=GridMap.empty(4, 1), agents=(Agent("a", (0, 0), (3, 0)),), horizon=4)
    >>> r = solve(s, method="independent")
    >>> r.status, r.cost, r.paths["a"][-1]
    ('optimal', 3.0, (3, 0))

    Two agents swapping ends of a 4 x 2 room, by DPC (the default method):

    >>> two = Scenario(
    ...     grid=GridMap.empty(4, 2),
    ...     agents=(Agent("a", (0, 0), (3, 0)), Agent("b", (3, 0), (0, 0))),
    ...     moves=4,
    ...     horizon=6,
    ... )
    >>> r = solve(two, time_limit=10)
    >>> r.success, r.violations
    (True, ())

    A chained start: ``qp`` smooths the plan of the method named by ``start``:

    >>> r = solve(s, method="qp", start="independent")
    >>> r.extra["start"], r.trajectory.shape
    ('independent', (1, 5, 2))

    A horizon too short is a result, not an error:

    >>> short = solve(s, method="dpc", horizon=2)
    >>> short.status, short.message
    ('infeasible', "horizon 2 is too short: agent 'a' needs at least 3 steps")

    Options are checked before anything runs:

    >>> solve(s, method="dpc", seeds=3)
    Traceback (most recent call last):
    ...
    dpcopt.errors.OptionError: seeds: unknown option for method 'dpc' (valid: ...) (got 3)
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
    check_options(method, options)  # before anything runs: the same checks a suite makes
    # The front door's own options, not the method's.
    memory_limit = options.pop("memory_limit", None)
    precheck = options.pop("precheck", True)
    valid = method_options(method)
    time_limit = options.get("time_limit")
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
    _check_chained(method, {key: first})
    chained = scenario
    if same_horizon and scenario.horizon is None:
        from dpcopt.graph import default_horizon

        chained = scenario.with_horizon(default_horizon(scenario, deadline=deadline))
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
        elif status == "optimal":
            # A method's optimality proof may carry a solver's safety margin (an LP value
            # less 1e-7, a MIP gap): within CLAIM_TOLERANCE that is the proof, and the
            # bound is the cost; beyond it "optimal" is not what the numbers say.
            if lower_bound >= cost - CLAIM_TOLERANCE * max(1.0, abs(cost)):
                lower_bound = cost
            else:
                status = "feasible"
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
