"""The continuous formulation (``method="qp"``): an energy bound, or a refined trajectory.

Positions ``p_k(t)`` live in the plane, in the grid's coordinates (cell
``(x, y)`` has centre ``(x, y)``), for ``t = 0..tau`` with start and goal
fixed. Two modes, both solved with OSQP:

- ``mode="bound"``: the QP relaxation of :mod:`formulations.qp_bound`. Its
  optimum is a proved lower bound on the squared-step energy
  (:func:`plan_energy`) of every valid plan at that horizon, reported in
  ``extra["energy_bound"]`` (with the closed-form
  ``extra["displacement_bound"]`` beside it). It yields no plan, so the
  status is ``unknown`` (exit code 1) with a message saying so, and
  ``lower_bound`` carries the bound on the contract cost that the better of
  the two energy bounds implies; a relaxation proved infeasible gives
  ``infeasible``.
- ``mode="refine"`` (default): a grid plan (from ``start``, default
  ``"dpc"``, or given as ``paths``) smoothed by sequential convex
  programming (:mod:`formulations.qp_refine`). ``paths`` stay the grid plan
  (the front door validates and prices them); ``extra["trajectory"]`` holds
  the ``(K, tau + 1, 2)`` continuous waypoints, which passed
  :func:`dpcopt.continuous.validate_trajectory`; ``extra["grid_length"]`` and
  ``extra["refined_length"]`` their Euclidean lengths. Status ``feasible``.

Examples
--------
>>> from dpcopt.scenario import Agent, GridMap, Scenario
>>> s = Scenario(grid=GridMap.empty(5, 3), agents=(Agent("a", (0, 0), (4, 1)),), horizon=4)
>>> out = solve_qp(s, mode="bound")
>>> out.status, round(out.extra["energy_bound"], 6)  # straight line: 4 steps of (1, 1/4)
('unknown', 4.25)
>>> out = solve_qp(s, start="independent")
>>> out.status, out.extra["refined_length"] <= out.extra["grid_length"]
('feasible', True)
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from dpcopt.continuous import as_trajectory, trajectory_length, validate_trajectory
from dpcopt.dpc.options import check_count
from dpcopt.errors import OptionError
from dpcopt.graph import default_horizon
from dpcopt.result import Outcome
from dpcopt.scenario import Scenario
from formulations.qp_bound import (
    EnergyBound,
    cost_bound_from_energy,
    displacement_bound,
    energy_bound,
)
from formulations.qp_problem import OSQP_STATUS, objective_value
from formulations.qp_refine import Refinement, RefineSettings, refine_trajectory

__all__ = [
    "solve_qp",
    "plan_energy",
    "energy_bound",
    "displacement_bound",
    "EnergyBound",
    "refine_trajectory",
    "RefineSettings",
    "Refinement",
    "OSQP_STATUS",
]

MODES = ("refine", "bound")


def plan_energy(scenario: Scenario, paths: Any) -> float:
    """``sum_k sum_t ||p_k(t+1) - p_k(t)||^2`` of a plan (cells or waypoints).

    ``paths``: ``(K, tau + 1, 2)`` in agent order, or a mapping name -> cells
    (as in :attr:`dpcopt.result.Result.paths`).

    Examples
    --------
    >>> from dpcopt.scenario import Agent, GridMap, Scenario
    >>> s = Scenario(grid=GridMap.empty(3, 3), agents=(Agent("a", (0, 0), (2, 1)),))
    >>> plan_energy(s, {"a": [[0, 0], [1, 1], [2, 1], [2, 1]]})
    3.0
    """
    x = as_trajectory(scenario, paths)
    return float(np.square(np.diff(x, axis=1)).sum())


def solve_qp(
    scenario: Scenario,
    *,
    time_limit: float | None = None,
    progress: bool = False,
    mode: str = "refine",
    start: str = "dpc",
    paths: Any = None,
    horizon: int | None = None,
    length_weight: float = 1.0,
    smooth_weight: float = 0.5,
    region_radius: int = 2,
    clearance: float = 0.05,
    sides: int = 16,
    max_iterations: int = 50,
    tolerance: float = 1e-4,
    tighten: bool = True,
) -> Outcome:
    """The ``qp`` method (see the module docstring).

    Parameters
    ----------
    mode : {"refine", "bound"}
    start : str
        ``refine``: the method whose plan is refined (any of
        :data:`dpcopt.solve.METHODS` but ``qp``); ignored when ``paths`` is given.
    paths : (K, tau + 1, 2) array-like or mapping name -> cells, optional
        ``refine``: the grid plan to refine.
    horizon : int, optional
        Default: the scenario's, or :func:`dpcopt.graph.default_horizon`
        (``bound``); the start method's choice (``refine``).
    length_weight, smooth_weight : float
        ``refine``: weights of squared steps and squared second differences.
    region_radius, clearance, max_iterations, tolerance
        ``refine``: see :class:`~formulations.qp_refine.RefineSettings`.
    sides : int
        Sides of the polygons that replace communication discs.
    tighten : bool
        ``bound``: add the reach boxes and one-move step limits (still valid).
    """
    if mode not in MODES:
        raise OptionError(f"expected one of {', '.join(MODES)}", key="mode", value=mode)
    check_count(sides, "sides", minimum=3)
    if horizon is not None:
        check_count(horizon, "horizon", minimum=0)
    if mode == "bound":
        return _bound(scenario, horizon, sides, tighten, time_limit)
    try:
        settings = RefineSettings(
            length_weight=length_weight,
            smooth_weight=smooth_weight,
            region_radius=region_radius,
            clearance=clearance,
            sides=sides,
            max_iterations=max_iterations,
            tolerance=tolerance,
        )
    except ValueError as exc:
        key, _, reason = str(exc).partition(": ")
        reason = reason.rsplit(", got ", 1)[0]  # OptionError appends the value itself
        raise OptionError(reason, key=key, value=locals().get(key)) from None
    return _refine(scenario, settings, start, paths, horizon, time_limit, progress)


def _bound(scenario, horizon, sides, tighten, time_limit) -> Outcome:
    if not isinstance(tighten, bool):
        raise OptionError("expected true or false", key="tighten", value=tighten)
    tau = default_horizon(scenario) if horizon is None else int(horizon)
    result = energy_bound(
        scenario, horizon=tau, sides=sides, tighten=tighten, time_limit=time_limit
    )
    extra: dict[str, Any] = {
        "mode": "bound",
        "osqp_status": result.osqp_status,
        "osqp_iterations": result.iterations,
    }
    if result.status == "infeasible":
        return Outcome("infeasible", horizon=tau, message=result.message, extra=extra)
    if result.status != "bound":
        return Outcome("unknown", horizon=tau, message=result.message, extra=extra)
    closed_form = displacement_bound(scenario)
    extra.update(
        energy_bound=result.bound,
        displacement_bound=closed_form,
        relaxed_energy=result.primal,
        relaxed_trajectory=None if result.relaxed is None else result.relaxed.tolist(),
    )
    note = f"; {result.message}" if result.message else ""
    return Outcome(
        "unknown",
        lower_bound=cost_bound_from_energy(scenario, max(result.bound, closed_form)),
        horizon=tau,
        message=(
            f"bound-only mode, no plan: every valid plan at horizon {tau} has squared-step "
            f"energy >= {result.bound:.6g}{note}"
        ),
        extra=extra,
    )


def _refine(scenario, settings, start, paths, horizon, time_limit, progress) -> Outcome:
    began = time.perf_counter()
    lower_bound = None
    source = "paths"
    if paths is not None:
        grid = _given_paths(scenario, paths, horizon)
    else:
        start_result = _start_plan(scenario, start, horizon, time_limit)
        source = start
        if not start_result.success:
            status = "infeasible" if start_result.status == "infeasible" else "unknown"
            why = start_result.message or start_result.status
            return Outcome(
                status, horizon=start_result.horizon, message=f"start method {start!r}: {why}"
            )
        grid = start_result.path_array()
        lower_bound = start_result.lower_bound
    tau = grid.shape[1] - 1
    from dpcopt.validate import validate_plan

    named = {name: grid[k].tolist() for k, name in enumerate(scenario.agent_names)}
    check = validate_plan(scenario, named, horizon=tau)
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
        "mode": "refine",
        "start": source,
        "trajectory": ref.trajectory.tolist(),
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
    )


def _start_plan(scenario: Scenario, start: Any, horizon: int | None, time_limit: float | None):
    from dpcopt.solve import METHODS, solve

    if not isinstance(start, str) or start not in METHODS or start == "qp":
        choices = ", ".join(m for m in METHODS if m != "qp")
        raise OptionError(f"expected a planning method ({choices})", key="start", value=start)
    s = scenario if horizon is None else scenario.with_horizon(int(horizon))
    options = {} if time_limit is None else {"time_limit": time_limit}
    return solve(s, method=start, **options)


def _given_paths(scenario: Scenario, paths: Any, horizon: int | None) -> np.ndarray:
    try:
        arr = as_trajectory(scenario, paths)
    except ValueError as exc:
        raise OptionError(str(exc), key="paths", value=_short(paths)) from None
    if not np.array_equal(arr, np.round(arr)):
        raise OptionError("expected integer cells (x, y)", key="paths", value=_short(paths))
    tau = arr.shape[1] - 1
    if horizon is not None and int(horizon) != tau:
        raise OptionError(
            f"paths have horizon {tau}, not the requested one", key="horizon", value=horizon
        )
    if scenario.horizon is not None and scenario.horizon != tau:
        raise OptionError(
            f"expected {scenario.horizon + 1} cells per agent (the scenario's horizon), "
            f"got {tau + 1}",
            key="paths",
            value=_short(paths),
        )
    return arr.astype(int)


def _short(value: Any) -> str:
    text = repr(value if not isinstance(value, np.ndarray) else value.tolist())
    return text if len(text) <= 60 else text[:57] + "..."


def grid_objective(paths: np.ndarray, settings: RefineSettings | None = None) -> float:
    """The refinement's objective evaluated on a grid plan (what refinement starts from)."""
    s = settings or RefineSettings()
    return objective_value(np.asarray(paths, dtype=float), s.length_weight, s.smooth_weight)
