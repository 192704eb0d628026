"""The continuous formulation (``method="qp"``): a grid plan refined into a shorter trajectory.

Positions ``p_k(t)`` live in the plane, in the grid's coordinates (cell
``(x, y)`` has centre ``(x, y)``), for ``t = 0..tau`` with start and goal
fixed. A grid plan (``start``: a plan, a :class:`~dpcopt.result.Result`, or,
through :func:`dpcopt.solve`, a method name, default ``"dpc"``) is smoothed by
sequential convex programming with OSQP (:mod:`formulations.qp_refine`).

What the numbers mean (SCENARIO.md): ``paths``, ``cost``, ``lower_bound`` and
``gap`` describe the *grid plan* (the front door validates and prices it, so
every method's numbers compare); the Outcome's ``trajectory`` is the refined
``(K, tau + 1, 2)`` waypoints, which passed
:func:`dpcopt.continuous.validate_trajectory`, and ``trajectory_lower_bound``
the proved bound on any valid trajectory's length (the straight lines from
start to goal). The front door adds ``trajectory_cost``, its length.

The QP relaxation that bounds every grid plan's squared-step energy is the
function :func:`energy_bound` (from :mod:`formulations.qp_bound`), not a mode
of this method.

Examples
--------
>>> from dpcopt.scenario import Agent, GridMap, Scenario
>>> s = Scenario(grid=GridMap.empty(5, 3), agents=(Agent("a", (0, 0), (4, 1)),), horizon=4)
>>> round(energy_bound(s).bound, 6)  # straight line: 4 steps of (1, 1/4)
4.25
>>> out = solve_qp(s, start=[[[0, 0], [1, 0], [2, 1], [3, 1], [4, 1]]])
>>> out.status, out.extra["refined_length"] <= out.extra["grid_length"]
('feasible', True)
"""

from __future__ import annotations

import time
from collections.abc import Mapping
from typing import Any

import numpy as np

from dpcopt.continuous import as_trajectory, trajectory_length, validate_trajectory
from dpcopt.errors import OptionError
from dpcopt.plan import Plan
from dpcopt.result import Outcome, Result
from dpcopt.scenario import Scenario
from formulations.qp_bound import (
    EnergyBound,
    cost_bound_from_energy,
    displacement_bound,
    energy_bound,
)
from formulations.qp_problem import OSQP_STATUS
from formulations.qp_refine import Refinement, RefineSettings, refine_trajectory

__all__ = [
    "solve_qp",
    "check_qp_options",
    "plan_energy",
    "straight_line_bound",
    "energy_bound",
    "cost_bound_from_energy",
    "displacement_bound",
    "EnergyBound",
    "refine_trajectory",
    "RefineSettings",
    "Refinement",
    "OSQP_STATUS",
]


def plan_energy(scenario: Scenario, paths: Any) -> float:
    """``sum_k sum_t ||p_k(t+1) - p_k(t)||^2`` of a plan (cells or waypoints).

    Parameters
    ----------
    scenario : Scenario
        Gives the agents (their number and order).
    paths : (K, tau + 1, 2) array-like or mapping name -> cells
        In agent order, or a mapping (as :attr:`dpcopt.result.Result.paths`, or
        a :class:`~dpcopt.plan.Plan`); cells or continuous waypoints.

    Returns
    -------
    float
        In squared cell units.

    Raises
    ------
    ValueError
        When ``paths`` is not waypoints for the scenario's agents
        (:func:`dpcopt.continuous.as_trajectory`).

    Examples
    --------
    >>> from dpcopt.scenario import Agent, GridMap, Scenario
    >>> s = Scenario(grid=GridMap.empty(3, 3), agents=(Agent("a", (0, 0), (2, 1)),))
    >>> plan_energy(s, {"a": [[0, 0], [1, 1], [2, 1], [2, 1]]})
    3.0
    """
    x = as_trajectory(scenario, paths)
    return float(np.square(np.diff(x, axis=1)).sum())


def straight_line_bound(scenario: Scenario) -> float:
    """``sum_k ||goal_k - start_k||``: no continuous trajectory is shorter.

    Parameters
    ----------
    scenario : Scenario
        Its starts and goals.

    Returns
    -------
    float
        The summed Euclidean distance from start to goal, in cell units: the
        ``trajectory_lower_bound`` of the ``qp`` method.

    Examples
    --------
    >>> from dpcopt.scenario import Agent, GridMap, Scenario
    >>> s = Scenario(grid=GridMap.empty(4, 5), agents=(Agent("a", (0, 0), (3, 4)),))
    >>> straight_line_bound(s)
    5.0
    """
    return float(np.linalg.norm(scenario.goals - scenario.starts, axis=1).sum())


def _check_count(value: Any, key: str, minimum: int) -> None:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < minimum:
        raise OptionError(f"expected an integer >= {minimum}", key=key, value=value)


def check_qp_options(options: Mapping[str, Any]) -> RefineSettings:
    """The option values :func:`solve_qp` checks first, without a scenario.

    Also :func:`dpcopt.solve.check_options`'s check of ``qp`` (a benchmark
    suite's options are checked when it loads). ``start`` needs the scenario
    and is read when the method runs.

    Parameters
    ----------
    options : mapping
        ``horizon``, ``sides`` and the fields of
        :class:`~formulations.qp_refine.RefineSettings` are read.

    Returns
    -------
    RefineSettings
        The refinement's settings.

    Raises
    ------
    OptionError
        A value out of its range, naming the option and the value.

    Examples
    --------
    >>> check_qp_options({"horizon": None, "sides": 16, "clearance": 0.0}).sides
    Traceback (most recent call last):
    ...
    dpcopt.errors.OptionError: clearance: expected a number in (0, 0.5) (got 0.0)
    """
    _check_count(options["sides"], "sides", 3)
    if options["horizon"] is not None:
        _check_count(options["horizon"], "horizon", 0)
    fields = {k: options[k] for k in RefineSettings.__dataclass_fields__ if k in options}
    try:
        return RefineSettings(**fields)
    except ValueError as exc:
        key, _, reason = str(exc).partition(": ")
        reason = reason.rsplit(", got ", 1)[0]  # OptionError appends the value itself
        raise OptionError(reason, key=key, value=fields.get(key)) from None


def solve_qp(
    scenario: Scenario,
    *,
    time_limit: float | None = None,
    progress: bool = False,
    start: Any = "dpc",
    horizon: int | None = None,
    length_weight: float = 1.0,
    smooth_weight: float = 0.5,
    region_radius: int = 2,
    clearance: float = 0.05,
    sides: int = 16,
    max_iterations: int = 50,
    tolerance: float = 1e-4,
) -> Outcome:
    """The ``qp`` method (see the module docstring).

    Parameters
    ----------
    scenario : Scenario
        The problem; when it fixes a horizon, the start plan must have it.
    time_limit : float, optional
        Seconds for this function (checking the start plan included); at the
        limit the last accepted SCP iterate is returned. ``None``: no limit.
    progress : bool, default False
        A bar over the SCP iterations on stderr.
    start : Result, Plan, (K, tau + 1, 2) array-like, mapping name -> cells, or str
        The grid plan to refine. Through :func:`dpcopt.solve`, a method name
        (``"dpc"``, the default; any method without a chained option of its own,
        see :data:`dpcopt.solve.CHAINS`) runs that method first on half the time limit.
        Called directly, a name is rejected: pass a plan or a Result.
    horizon : int, optional
        When given, the start plan must have this horizon.
    length_weight, smooth_weight : float, default 1.0 and 0.5
        Weights of squared steps and squared second differences.
    region_radius, clearance, max_iterations, tolerance
        See :class:`~formulations.qp_refine.RefineSettings` (defaults 2, 0.05,
        50, 1e-4).
    sides : int, default 16
        Sides of the inner polygons that replace communication discs (>= 3).

    Returns
    -------
    Outcome
        ``feasible`` with the grid plan, its bound (from the start Result), the
        refined ``trajectory`` and ``trajectory_lower_bound`` (the straight
        lines, :func:`straight_line_bound`); ``extra`` holds grid and refined
        lengths, energies and objectives, the weights and the SCP history.
        ``infeasible`` or ``unknown`` (with the start's message) when the start
        Result has no plan; ``unknown`` with the grid plan when the start plan
        breaks the grid rules. (The front door makes a ``feasible`` plan whose
        cost meets its bound ``optimal``.)

    Raises
    ------
    OptionError
        ``start`` a method name (called directly) or not a plan for the
        scenario's agents; its horizon not ``horizon`` or the scenario's; a
        setting out of range (:class:`~formulations.qp_refine.RefineSettings`).

    Examples
    --------
    >>> from dpcopt.scenario import Agent, GridMap, Scenario
    >>> s = Scenario(grid=GridMap.empty(3, 2), agents=(Agent("a", (0, 0), (2, 1)),), horizon=3)
    >>> out = solve_qp(s, start=[[[0, 0], [1, 0], [2, 0], [2, 1]]])
    >>> out.status, out.trajectory.shape, round(out.trajectory_lower_bound, 6)
    ('feasible', (1, 4, 2), 2.236068)
    >>> out.extra["refined_length"] < out.extra["grid_length"]
    True
    >>> solve_qp(s, start="dpc")
    Traceback (most recent call last):
    ...
    dpcopt.errors.OptionError: start: a method name is run by dpcopt.solve; solve_qp takes a plan or a Result (got 'dpc')
    """
    settings = check_qp_options(
        {
            "horizon": horizon,
            "length_weight": length_weight,
            "smooth_weight": smooth_weight,
            "region_radius": region_radius,
            "clearance": clearance,
            "sides": sides,
            "max_iterations": max_iterations,
            "tolerance": tolerance,
        }
    )
    began = time.perf_counter()
    if isinstance(start, str):
        raise OptionError(
            "a method name is run by dpcopt.solve; solve_qp takes a plan or a Result",
            key="start",
            value=start,
        )
    lower_bound = bound_source = None
    source = "plan"
    if isinstance(start, Result):
        source = start.method
        if not start.success:
            status = "infeasible" if start.status == "infeasible" else "unknown"
            why = start.message or start.status
            return Outcome(status, horizon=start.horizon, message=f"start method {source!r}: {why}")
        lower_bound, bound_source = start.lower_bound, start.bound_source
    plan = Plan.from_any(scenario, start, key="start", error=OptionError)
    tau = plan.horizon
    if horizon is not None and int(horizon) != tau:
        raise OptionError(
            f"the start plan has horizon {tau}, not the requested one", key="horizon", value=horizon
        )
    if scenario.horizon is not None and scenario.horizon != tau:
        raise OptionError(
            f"expected {scenario.horizon + 1} cells per agent (the scenario's horizon), "
            f"got {tau + 1}",
            key="start",
            value=plan.array.shape[1],
        )
    grid = np.array(plan.array)
    from dpcopt.validate import validate_plan

    check = validate_plan(scenario, plan.to_mapping(), horizon=tau)
    if not check.valid:
        return Outcome(
            "unknown",
            paths=grid,
            horizon=tau,
            message=f"the starting plan is not valid: {check.violations[0]}",
        )
    left = None if time_limit is None else max(time_limit - (time.perf_counter() - began), 1e-3)
    ref = refine_trajectory(scenario, grid, settings=settings, time_limit=left, progress=progress)
    final = validate_trajectory(scenario, ref.trajectory, horizon=tau)
    extra = {
        "start": source,
        "grid_length": trajectory_length(grid),
        "refined_length": trajectory_length(ref.trajectory),
        "grid_energy": plan_energy(scenario, grid),
        "refined_energy": plan_energy(scenario, ref.trajectory),
        "grid_objective": ref.grid_objective,
        "refined_objective": ref.objective,
        "weights": {"length": settings.length_weight, "smooth": settings.smooth_weight},
        "scp_iterations": ref.iterations,
        "converged": ref.converged,
        "scp_history": list(ref.history),
    }
    if not final.valid:  # refine_trajectory only accepts valid iterates; a guard, not a path
        return Outcome(
            "unknown",
            paths=grid,
            horizon=tau,
            extra=extra,
            message="the refined trajectory failed the continuous validator: "
            + final.violations[0].message,
        )
    return Outcome(
        "feasible",
        paths=grid,
        lower_bound=lower_bound,
        horizon=tau,
        message=ref.message,
        extra=extra,
        bound_source=bound_source,
        trajectory=ref.trajectory,
        trajectory_lower_bound=straight_line_bound(scenario),
    )
