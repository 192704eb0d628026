"""From a solver's own status to the contract's (SCENARIO.md), through one table.

HiGHS reports a *model status* (``kOptimal``, ``kTimeLimit``, ...); cvxpy
reports its own status strings (``optimal``, ``user_limit``, ...). Both are
first mapped to a *kind*; the kind, whether an incumbent exists and the
proved bound then give the contract's status:

===========  =====================================  ==========================
kind         incumbent                              contract status
===========  =====================================  ==========================
optimal      yes, and the gap is closed              ``optimal``
optimal      yes, gap open (a loose ``mip_gap``)     ``feasible`` + bound
limit        yes                                     ``feasible`` + bound
limit        no                                      ``unknown`` + bound
infeasible   --                                      ``infeasible``
error        --                                      ``unknown``
===========  =====================================  ==========================

The raw status always goes into the message, so nothing is lost.

Examples
--------
>>> HIGHS_KINDS["kTimeLimit"], CVXPY_KINDS["user_limit"]
('limit', 'limit')
>>> contract_status("limit", has_incumbent=True, objective=12.0, bound=10.0)
('feasible', 10.0)
>>> contract_status("optimal", has_incumbent=True, objective=12.0, bound=12.0)
('optimal', 12.0)
"""

from __future__ import annotations

import math

__all__ = ["HIGHS_KINDS", "CVXPY_KINDS", "kind_of", "contract_status", "GAP_TOLERANCE"]

HIGHS_KINDS: dict[str, str] = {
    "kOptimal": "optimal",
    "kInfeasible": "infeasible",
    # Every variable of the model is bounded, so "unbounded or infeasible" is infeasible.
    "kUnboundedOrInfeasible": "infeasible",
    "kTimeLimit": "limit",
    "kIterationLimit": "limit",
    "kSolutionLimit": "limit",
    "kObjectiveBound": "limit",
    "kObjectiveTarget": "limit",
    "kInterrupt": "limit",
    "kHighsInterrupt": "limit",
    "kMemoryLimit": "limit",
    "kUnbounded": "error",
    "kModelEmpty": "error",
    "kNotset": "error",
    "kLoadError": "error",
    "kModelError": "error",
    "kPresolveError": "error",
    "kSolveError": "error",
    "kPostsolveError": "error",
    "kUnknown": "error",
}
"""HiGHS model status name -> kind."""

CVXPY_KINDS: dict[str, str] = {
    "optimal": "optimal",
    "optimal_inaccurate": "error",  # HiGHS never reports it; trust nothing inaccurate
    "infeasible": "infeasible",
    "infeasible_inaccurate": "error",
    "infeasible_or_unbounded": "infeasible",
    "unbounded": "error",
    "unbounded_inaccurate": "error",
    "user_limit": "limit",
    "solver_error": "error",
}
"""cvxpy status string -> kind (cvxpy's HiGHS interface maps every limit to ``user_limit``)."""

GAP_TOLERANCE = 1e-6
"""Relative gap under which a solution counts as proved optimal."""


def kind_of(raw: str) -> str:
    """The kind of a raw HiGHS or cvxpy status (``error`` for anything unknown)."""
    return HIGHS_KINDS.get(raw) or CVXPY_KINDS.get(raw) or "error"


def _closed(objective: float, bound: float | None) -> bool:
    if bound is None or not math.isfinite(bound):
        return False
    return objective - bound <= GAP_TOLERANCE * max(1.0, abs(objective))


def contract_status(
    kind: str, *, has_incumbent: bool, objective: float | None, bound: float | None
) -> tuple[str, float | None]:
    """``(status, lower_bound)`` of the contract for a solver outcome.

    ``bound`` is the solver's proved dual bound (``None`` or ``-inf`` when it
    has none); it is returned as the lower bound when it is finite.
    """
    finite = bound if bound is not None and math.isfinite(bound) else None
    if kind == "infeasible":
        return "infeasible", None
    if kind in ("optimal", "limit") and has_incumbent and objective is not None:
        if kind == "optimal" and (finite is None or _closed(objective, finite)):
            return "optimal", objective if finite is None else min(finite, objective)
        return "feasible", finite
    return "unknown", finite
