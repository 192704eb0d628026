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

A warm start (a plan, or ``"dpc"`` to run DPC first) is an incumbent: the
search stops at its level, and HiGHS gets it as a MIP start through highspy
(cvxpy does not pass starts to HiGHS; see :mod:`formulations.highs`).

Examples
--------
>>> from dpcopt.scenario import Agent, GridMap, Scenario
>>> s = Scenario(grid=GridMap.empty(3, 2), agents=(Agent("a", (0, 0), (2, 0)),
...     Agent("b", (2, 0), (0, 0))), moves=4, cost="time", horizon=4, separation=1.0)
>>> out = solve_milp(s)
>>> out.status, out.lower_bound
('optimal', 6.0)
"""

from __future__ import annotations

from typing import Any

import numpy as np

from dpcopt.bounds import endpoint_conflict
from dpcopt.deadline import Deadline
from dpcopt.errors import OptionError
from dpcopt.graph import default_horizon, time_expanded_graphs
from dpcopt.independent import independent_paths, infeasibility_reason
from dpcopt.result import Outcome
from dpcopt.scenario import Scenario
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
    verbose: bool = False,
) -> Outcome:
    """Solve the scenario exactly (or to ``mip_gap``) as a mixed-integer linear programme.

    Parameters
    ----------
    scenario : Scenario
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
    warm_start : None, "dpc", or a plan
        A plan as a ``(K, tau' + 1, 2)`` array, a ``{name: cells}`` mapping or
        a :class:`~dpcopt.result.Result` (``tau' <= tau``: agents then wait
        at their goals); ``"dpc"`` (the default) runs DPC first; ``None`` starts cold.
    horizon : int, optional
        Overrides the scenario's horizon (default: :func:`dpcopt.graph.default_horizon`).
    strategy : {"budget", "direct"}
    interface : {"auto", "cvxpy", "highspy"}
        ``auto`` is highspy (interruptible, takes MIP starts); cvxpy is held
        only by HiGHS's own time limit.

    Returns
    -------
    Outcome
        ``extra`` holds the model size (variables, constraints, nonzeros,
        rows per block, build time), the solve time, and one record per model solved.
    """
    _check_options(mip_gap, horizon, strategy, interface)
    deadline = Deadline(time_limit)
    tau = default_horizon(scenario) if horizon is None else int(horizon)
    tegs = time_expanded_graphs(scenario, tau)
    reason = infeasibility_reason(scenario, tegs)
    reason = reason or endpoint_conflict(scenario, tau)
    if reason is not None:  # cheap proofs first: no model, no HiGHS
        return Outcome("infeasible", horizon=tau, message=reason, extra={"strategy": strategy})
    _, alone = independent_paths(scenario, tegs)
    start_paths, start_note = _warm_start_paths(scenario, warm_start, tau, deadline)
    if start_note.get("dpc_status") == "infeasible":  # proved by DPC's checks: no HiGHS needed
        message = f"proved by dpc: {start_note.get('dpc_message')}"
        return Outcome("infeasible", horizon=tau, message=message, extra={"strategy": strategy})
    gap = DEFAULT_MIP_GAP if mip_gap is None else float(mip_gap)
    search = Search(scenario, tau, alone, deadline, gap, interface, progress, verbose)
    extra_strategy = {"strategy": strategy}
    if start_paths is not None:
        accepted = search.offer(start_paths)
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


def _check_options(mip_gap: Any, horizon: Any, strategy: Any, interface: Any) -> None:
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


def _warm_start_paths(
    scenario: Scenario, warm_start: Any, tau: int, deadline: Deadline
) -> tuple[np.ndarray | None, dict]:
    """The start plan padded to ``tau``, and a note on where it came from."""
    if warm_start is None:
        return None, {"used": False}
    if isinstance(warm_start, str):
        if warm_start != "dpc":
            raise OptionError('expected None, "dpc" or a plan', key="warm_start", value=warm_start)
        import dpcopt

        left = deadline.remaining()
        result = dpcopt.solve(
            scenario,
            method="dpc",
            horizon=tau,
            time_limit=None if left is None else max(left / 4, 0.1),
        )
        note = {"source": "dpc", "dpc_status": result.status, "dpc_cost": result.cost}
        if result.status == "infeasible":
            note["dpc_message"] = result.message
        if not result.success:
            return None, {**note, "used": False}
        plan = result.path_array()
    else:
        note = {"source": "plan"}
        plan = _plan_array(scenario, warm_start)
    if plan.shape[1] - 1 > tau:
        return None, {**note, "used": False, "reason": f"plan longer than the horizon {tau}"}
    if plan.shape[1] - 1 < tau:
        pad = np.repeat(plan[:, -1:], tau + 1 - plan.shape[1], axis=1)
        plan = np.concatenate([plan, pad], axis=1)
    return plan, {**note, "used": True}


def _plan_array(scenario: Scenario, plan: Any) -> np.ndarray:
    if hasattr(plan, "path_array"):
        plan = plan.path_array()
    if isinstance(plan, dict):
        try:
            plan = [plan[name] for name in scenario.agent_names]
        except KeyError as exc:
            raise OptionError(
                "the plan misses an agent", key="warm_start", value=str(exc)
            ) from None
    try:
        arr = np.asarray(plan, dtype=np.int64)
    except (TypeError, ValueError):
        raise OptionError(
            "expected a plan of integer cells", key="warm_start", value=type(plan).__name__
        ) from None
    if (
        arr.ndim != 3
        or arr.shape[0] != scenario.num_agents
        or arr.shape[2] != 2
        or arr.shape[1] < 1
    ):
        raise OptionError(
            f"expected paths of shape ({scenario.num_agents}, steps, 2)",
            key="warm_start",
            value=list(arr.shape),
        )
    return arr
