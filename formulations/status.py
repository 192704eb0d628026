"""From a solver's own status to a *kind*, through one table.

HiGHS reports a *model status* (``kOptimal``, ``kTimeLimit``, ...); cvxpy
reports its own status strings (``optimal``, ``user_limit``, ...). Both are
mapped to a kind (:func:`kind_of`); the search (:mod:`formulations.search`)
turns the kind, whether an incumbent exists and the proved bound into the
contract's status:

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
>>> kind_of("kOptimal"), kind_of("something new")
('optimal', 'error')
"""

from __future__ import annotations

__all__ = ["HIGHS_KINDS", "CVXPY_KINDS", "kind_of"]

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


def kind_of(raw: str) -> str:
    """The kind of a raw HiGHS or cvxpy status (``error`` for anything unknown).

    Parameters
    ----------
    raw : str
        A HiGHS model status name (``"kOptimal"``) or a cvxpy status string
        (``"user_limit"``); looked up in :data:`HIGHS_KINDS`, then :data:`CVXPY_KINDS`.

    Returns
    -------
    str
        One of ``"optimal"``, ``"limit"``, ``"infeasible"``, ``"error"``.

    Examples
    --------
    >>> kind_of("kTimeLimit"), kind_of("infeasible"), kind_of("kSomethingNew")
    ('limit', 'infeasible', 'error')
    """
    return HIGHS_KINDS.get(raw) or CVXPY_KINDS.get(raw) or "error"
