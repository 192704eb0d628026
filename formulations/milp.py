"""The ``milp`` method: the exact optimum on the time-expanded graphs, with HiGHS.

The model is :func:`formulations.model.build_model`: binary arc flows on each
agent's pruned time-expanded graph, the contract's cost, clique rows for
separation, per-cell rows for communication, built as scipy.sparse blocks
and handed to cvxpy (``solver="HIGHS"``). Two strategies
(:mod:`formulations.search`):

- ``"budget"`` (default): visit the possible total costs in increasing
  order, each level with models in which every agent's cost is fixed
  (small, cost-capped graphs), pruned by two-agent models. Exact: the first
  level with a plan is the optimum, and every empty level is a proved bound.
- ``"direct"``: one MILP on the horizon-pruned graphs.

A warm start (a plan; ``"dpc"`` makes :func:`dpcopt.solve` run DPC first) is an incumbent: the
search stops at its level, and HiGHS gets it as a MIP start through highspy
(cvxpy does not pass starts to HiGHS; see :mod:`formulations.highs`).

Examples
--------
>>> from dpcopt.scenario import Agent, GridMap, Scenario
>>> s = Scenario(grid=GridMap.empty(3, 2), agents=(Agent("a", (0, 0), (2, 0)),
...     Agent("b", (2, 0), (0, 0))), moves=4, cost="time", horizon=4, separation=1.0)
>>> out = solve_milp(s, warm_start=None)
>>> out.status, out.lower_bound
('optimal', 6.0)
"""

from __future__ import annotations

from typing import Any

import numpy as np

from dpcopt.deadline import Deadline, TimeLimitReached
from dpcopt.errors import OptionError
from dpcopt.feasibility import endpoint_infeasibility
from dpcopt.graph import default_horizon, time_expanded_graphs
from dpcopt.plan import Plan
from dpcopt.result import Outcome, Result
from dpcopt.scenario import Scenario
from dpcopt.single import independent_paths, infeasibility_reason
from formulations.search import Search

__all__ = ["solve_milp", "STRATEGIES"]

STRATEGIES = ("budget", "direct")
INTERFACE_CHOICES = ("auto", "cvxpy", "highspy")
DEFAULT_MIP_GAP = 1e-7  # HiGHS' own default (1e-4) would call a 0.01 % gap "optimal"


def solve_milp(
    scenario: Scenario,
    *,
    time_limit: float | None = None,
    progress: bool = False,
    mip_gap: float | None = None,
    warm_start: Any = "dpc",
    horizon: int | None = None,
    strategy: str = "budget",
    interface: str = "auto",
    joint: bool = True,
    verbose: bool = False,
) -> Outcome:
    """Solve the scenario exactly (or to ``mip_gap``) as a mixed-integer linear programme.

    Parameters
    ----------
    scenario : Scenario
        The scenario to solve.
    time_limit : float, optional
        Seconds for the whole method: the warm start, model building, every
        model of the search (HiGHS gets only what remains, and a solve that
        overruns, presolve included, is interrupted). At the limit the best
        plan and bound so far come back as ``feasible`` or ``unknown``.
    progress : bool
        A one-line progress bar on stderr (bound, incumbent, gap, elapsed).
    verbose : bool
        HiGHS's raw log on stderr instead of the bar.
    mip_gap : float, optional
        Relative gap at which HiGHS stops (default 1e-7). A result whose gap
        is not closed is ``feasible``, never ``optimal``.
    warm_start : None, a plan, or a method name
        A plan as a :class:`~dpcopt.plan.Plan`, a ``(K, tau' + 1, 2)`` array, a
        ``{name: cells}`` mapping or a :class:`~dpcopt.result.Result`
        (``tau' <= tau``: agents then wait at their goals); ``None`` starts
        cold. Through :func:`dpcopt.solve`, a method name (``"dpc"``, the
        default) runs that method first on a quarter of the time limit; when it
        finds no plan, the search starts cold.
    horizon : int, optional
        Overrides the scenario's horizon (default: :func:`dpcopt.graph.default_horizon`).
    strategy : {"budget", "direct"}
        The search (module docstring); ``"budget"`` by default.
    interface : {"auto", "cvxpy", "highspy"}
        ``auto`` is highspy (interruptible, takes MIP starts); cvxpy is held
        only by HiGHS's own time limit.
    joint : bool
        Under ``"budget"``, try the joint searches before any MILP (default True):
        for up to :data:`formulations.search_steps.MAX_DP_AGENTS` agents, the team's DP under
        growing budgets (:mod:`formulations.joint_dp`), and for each allocation
        the joint feasibility search (:mod:`formulations.joint`). Both are exact,
        and past their state caps they hand over to the MILPs.

    Returns
    -------
    Outcome
        ``extra`` holds the model size (variables, constraints, nonzeros,
        rows per block, build time), the solve time, and one record per model solved.

    Raises
    ------
    OptionError
        If ``mip_gap`` is not a number in ``[0, 1)``, ``horizon`` not an integer
        ``>= 0``, ``strategy`` or ``interface`` not one of its choices, or
        ``warm_start`` a method name (only :func:`dpcopt.solve` runs one) or a plan
        that does not fit the scenario, or ``joint`` not a bool.

    Examples
    --------
    Two agents swapping ends of a 3-by-2 grid: one steps aside, 2 steps more than the
    independent bound 4.

    >>> from dpcopt.scenario import Agent, GridMap, Scenario
    >>> s = Scenario(grid=GridMap.empty(3, 2), agents=(Agent("a", (0, 0), (2, 0)),
    ...     Agent("b", (2, 0), (0, 0))), moves=4, cost="time", horizon=4, separation=1.0)
    >>> out = solve_milp(s, warm_start=None)
    >>> out.status, out.lower_bound, out.extra["independent_bound"], out.paths.shape
    ('optimal', 6.0, 4.0, (2, 5, 2))
    >>> solve_milp(s, warm_start=None, strategy="direct").lower_bound
    6.0
    >>> solve_milp(s, warm_start=None, joint=False).extra["joint"]["dp"]  # MILPs only
    []
    >>> solve_milp(s, warm_start=None, horizon=1).status  # too short to reach the goals
    'infeasible'
    >>> solve_milp(s, mip_gap=2.0)
    Traceback (most recent call last):
    ...
    dpcopt.errors.OptionError: mip_gap: expected a relative gap in [0, 1) (got 2.0)
    """
    _check_options(mip_gap, horizon, strategy, interface, joint)
    deadline = Deadline(time_limit)
    tau = None if horizon is None else int(horizon)
    try:  # the searches on a large map keep the time limit too
        tau = default_horizon(scenario, deadline=deadline) if tau is None else tau
        tegs = time_expanded_graphs(scenario, tau, deadline=deadline)
    except TimeLimitReached as stop:
        return Outcome("unknown", horizon=tau, message=str(stop), extra={"strategy": strategy})
    reason = infeasibility_reason(scenario, tegs)
    reason = reason or endpoint_infeasibility(scenario, tau)
    if reason is not None:  # cheap proofs first: no model, no HiGHS
        return Outcome("infeasible", horizon=tau, message=reason, extra={"strategy": strategy})
    _, alone = independent_paths(scenario, tegs)
    start_plan, start_note = _warm_start_paths(scenario, warm_start, tau)
    if "proved_infeasible" in start_note:  # the start's method proved it: no HiGHS needed
        message = f"proved by {start_note['source']}: {start_note['proved_infeasible']}"
        return Outcome("infeasible", horizon=tau, message=message, extra={"strategy": strategy})
    gap = DEFAULT_MIP_GAP if mip_gap is None else float(mip_gap)
    search = Search(scenario, tau, alone, deadline, gap, interface, progress, verbose)
    search.use_joint = joint
    extra_strategy = {"strategy": strategy}
    if start_plan is not None:
        accepted = search.offer(np.array(start_plan.array))
        start_note = {**start_note, "used": accepted}
        if not accepted:
            start_note["reason"] = "the validator rejected the plan"
    if strategy == "direct":
        search.direct()
    else:
        search.budget()
    out = search.outcome()
    extra = {**extra_strategy, **out.extra, "warm_start": start_note}
    return Outcome(out.status, out.paths, out.lower_bound, out.horizon, out.message, extra, "milp")


def _check_options(
    mip_gap: Any, horizon: Any, strategy: Any, interface: Any, joint: Any = True
) -> None:
    if not isinstance(joint, bool):
        raise OptionError("expected true or false", key="joint", value=joint)
    if mip_gap is not None and (
        isinstance(mip_gap, bool) or not isinstance(mip_gap, (int, float)) or not 0 <= mip_gap < 1
    ):
        raise OptionError("expected a relative gap in [0, 1)", key="mip_gap", value=mip_gap)
    if horizon is not None and (
        isinstance(horizon, bool) or not isinstance(horizon, (int, np.integer)) or horizon < 0
    ):
        raise OptionError("expected an integer >= 0", key="horizon", value=horizon)
    if strategy not in STRATEGIES:
        raise OptionError(
            f"expected one of {', '.join(STRATEGIES)}", key="strategy", value=strategy
        )
    if interface not in INTERFACE_CHOICES:
        raise OptionError(
            f"expected one of {', '.join(INTERFACE_CHOICES)}", key="interface", value=interface
        )


def _warm_start_paths(scenario: Scenario, warm_start: Any, tau: int) -> tuple[Plan | None, dict]:
    """The start plan padded to ``tau``, and a note on where it came from.

    A method name (``"dpc"``) is resolved by the front door, which runs that
    method first and passes its Result here; a failed run means a cold start.
    """
    if warm_start is None:
        return None, {"used": False}
    if isinstance(warm_start, str):
        raise OptionError(
            "a method name is run by dpcopt.solve; solve_milp takes a plan, a Result or None",
            key="warm_start",
            value=warm_start,
        )
    if isinstance(warm_start, Result):
        note = {
            "source": warm_start.method,
            f"{warm_start.method}_status": warm_start.status,
            f"{warm_start.method}_cost": warm_start.cost,
        }
        if warm_start.status == "infeasible" and warm_start.horizon == tau:
            # a proof at this very horizon (e.g. DPC's cheap checks): nothing for HiGHS to do
            note["proved_infeasible"] = warm_start.message or "infeasible"
        if not warm_start.success:
            return None, {**note, "used": False}
    else:
        note = {"source": "plan"}
    plan = Plan.from_any(scenario, warm_start, key="warm_start", error=OptionError)
    if plan.horizon > tau:
        return None, {**note, "used": False, "reason": f"plan longer than the horizon {tau}"}
    return plan.padded(tau), {**note, "used": True}
