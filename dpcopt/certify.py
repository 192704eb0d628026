"""Proved lower bounds on a scenario's optimum, from every bound the project has (orchestration).

:func:`lower_bounds` runs the requested bounds at the scenario's horizon
(:func:`dpcopt.graph.default_horizon` when it leaves it open) under one
deadline and reports the best: the independent bound, the pairwise (WDG)
bound, the Lagrangian bound and the column-generation LP bound of
:mod:`dpcopt.bounds` (``colgen``, given the arc LP's separation cliques, so
that converged it is the LP relaxation's value), and the LP relaxation
through :func:`dpcopt.solve` (method ``lp``). Behind ``dpcopt bound``.

Examples
--------
>>> from dpcopt.scenario import Agent, GridMap, Scenario
>>> s = Scenario(grid=GridMap.from_rows(["@.@", "..."]), moves=4, cost="time",
...     separation=1.0, separation_check="steps", horizon=5,
...     agents=(Agent("a", (0, 1), (2, 1)), Agent("b", (2, 1), (0, 1))))
>>> rep = lower_bounds(s, methods=("independent", "pairs"))
>>> rep.lower_bound, rep.bound_source, rep.infeasible
(7.0, 'pairs', False)
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field

from dpcopt.bounds import BOUND_METHODS, default_bound_methods, team_bound
from dpcopt.deadline import Deadline
from dpcopt.errors import OptionError
from dpcopt.feasibility import endpoint_infeasibility
from dpcopt.graph import default_horizon, time_expanded_graphs
from dpcopt.independent import infeasibility_reason
from dpcopt.scenario import Scenario

__all__ = ["BoundReport", "lower_bounds", "METHODS"]

METHODS = (*BOUND_METHODS, "lp")
# lp on request: its model can be large; by default colgen under the time rule, lagrangian
# under distance (dpcopt.bounds.default_bound_methods says why)
DEFAULT_METHODS = ("independent", "pairs", "lagrangian", "colgen")


@dataclass(frozen=True)
class BoundReport:
    """The best proved lower bound and every bound computed.

    ``lower_bound`` is ``None`` when the scenario is proved infeasible
    (``infeasible`` True, with the reason in ``message``).

    Attributes
    ----------
    lower_bound : float or None
        The best bound, in the scenario's cost units; ``None`` when infeasible.
    bound_source : str or None
        Which bound it is (a key of ``bounds``); ``None`` when infeasible.
    bounds : dict of str to (float or None)
        Every bound requested, by method name (``inf``: proved infeasible; ``None``:
        not obtained).
    solve_time : float, default 0.0
        Seconds spent on all of them.
    horizon : int, default 0
        The horizon the bounds hold at.
    infeasible : bool, default False
        Whether no plan exists at ``horizon``.
    message : str or None
        Why it is infeasible, in words.

    Raises
    ------
    ValueError
        When ``infeasible`` disagrees with ``lower_bound is None``, or ``bound_source``
        is not a key of ``bounds``.

    Examples
    --------
    >>> rep = BoundReport(7.0, "pairs", {"independent": 4.0, "pairs": 7.0}, 0.01, 5)
    >>> rep.lower_bound, rep.infeasible
    (7.0, False)
    >>> BoundReport(None, None, {}, 0.0, 5, True, "no path").message
    'no path'
    >>> BoundReport(None, None)
    Traceback (most recent call last):
    ...
    ValueError: a report has a bound exactly when it is not infeasible
    """

    lower_bound: float | None
    bound_source: str | None
    bounds: dict[str, float | None] = field(default_factory=dict)
    solve_time: float = 0.0
    horizon: int = 0
    infeasible: bool = False
    message: str | None = None

    def __post_init__(self) -> None:
        if self.infeasible != (self.lower_bound is None):
            raise ValueError("a report has a bound exactly when it is not infeasible")
        if self.bound_source is not None and self.bound_source not in self.bounds:
            raise ValueError(f"bound_source {self.bound_source!r} is not among the bounds")

    def to_dict(self) -> dict:
        """The report as JSON-ready data (the ``dpcopt bound`` output).

        Returns
        -------
        dict
            ``lower_bound``, ``bound_source``, ``bounds`` (infinite values as the string
            ``"inf"``), ``solve_time`` (rounded to 1e-6 s), ``horizon``, ``status``
            (``"bounded"`` or ``"infeasible"``) and, when there is one, ``message``.

        Examples
        --------
        >>> rep = BoundReport(7.0, "pairs", {"independent": 4.0, "pairs": 7.0}, 0.01, 5)
        >>> rep.to_dict()["status"], rep.to_dict()["bounds"]
        ('bounded', {'independent': 4.0, 'pairs': 7.0})
        >>> BoundReport(None, None, {"pairs": float("inf")}, 0.0, 5, True).to_dict()["bounds"]
        {'pairs': 'inf'}
        """
        d = {
            "lower_bound": self.lower_bound,
            "bound_source": self.bound_source,
            "bounds": {k: _num(v) for k, v in self.bounds.items()},
            "solve_time": round(self.solve_time, 6),
            "horizon": self.horizon,
            "status": "infeasible" if self.infeasible else "bounded",
        }
        if self.message:
            d["message"] = self.message
        return d

    def to_json(self, indent: int | None = None) -> str:
        """:meth:`to_dict` as a JSON string.

        Parameters
        ----------
        indent : int, optional
            Passed to :func:`json.dumps` (``None``: one line).

        Returns
        -------
        str
            The JSON text.

        Examples
        --------
        >>> rep = BoundReport(7.0, "pairs", {"independent": 4.0, "pairs": 7.0}, 0.01, 5)
        >>> rep.to_json()
        '{"lower_bound": 7.0, "bound_source": "pairs", "bounds": {"independent": 4.0, "pairs": 7.0}, "solve_time": 0.01, "horizon": 5, "status": "bounded"}'
        """
        return json.dumps(self.to_dict(), indent=indent)


def _lp_cliques(scenario: Scenario, graphs) -> tuple[list, list]:
    """The arc LP's separation cliques (:mod:`formulations.conflicts`), for the colgen master."""
    from formulations.conflicts import cell_clique_rows, move_clique_rows

    r = scenario.separation
    if r <= 0:
        return [], []
    graph = graphs[0].graph
    return cell_clique_rows(graph, r), move_clique_rows(graph, r, scenario.separation_check)


def _num(v: float | None) -> float | str | None:
    return "inf" if v is not None and math.isinf(v) else v


def lower_bounds(
    scenario: Scenario,
    *,
    methods: tuple[str, ...] = DEFAULT_METHODS,
    time_limit: float | None = None,
) -> BoundReport:
    """Every requested bound at the scenario's horizon, and the best of them.

    Parameters
    ----------
    scenario : Scenario
        The scenario; the bounds hold at its horizon (:func:`dpcopt.graph.default_horizon`).
    methods : tuple of str
        Among :data:`METHODS` (``independent``, ``pairs``, ``lagrangian``, ``colgen``,
        ``lp``). The default set is :func:`dpcopt.bounds.default_bound_methods`'s
        (``colgen`` under the ``time`` rule, ``lagrangian`` under ``distance``).
    time_limit : float, optional
        Seconds for all of them (each stops with its best bound so far).

    Returns
    -------
    BoundReport
        Infeasible when a cheap check (an agent without a path, fixed ends that break a
        pair rule) or some bound proves it. The independent bound is always computed,
        and reported even when ``methods`` omits it if nothing else was obtained.

    Raises
    ------
    OptionError
        An unknown method (or none), or a time limit that is not a number ``> 0``.

    Examples
    --------
    >>> from dpcopt.scenario import Agent, GridMap, Scenario
    >>> s = Scenario(grid=GridMap.from_rows(["@.@", "..."]), moves=4, cost="time",
    ...     separation=1.0, separation_check="steps", horizon=5,
    ...     agents=(Agent("a", (0, 1), (2, 1)), Agent("b", (2, 1), (0, 1))))
    >>> rep = lower_bounds(s, methods=("independent", "pairs"))
    >>> rep.lower_bound, rep.bound_source, rep.bounds, rep.horizon
    (7.0, 'pairs', {'independent': 4.0, 'pairs': 7.0}, 5)
    >>> lower_bounds(s, methods=("independent",), time_limit=0)
    Traceback (most recent call last):
    ...
    dpcopt.errors.OptionError: time_limit: expected seconds > 0 (got 0)
    """
    methods = tuple(methods)
    bad = [m for m in methods if m not in METHODS] or ([] if methods else [""])
    if bad:
        raise OptionError(f"expected some of {', '.join(METHODS)}", key="methods", value=bad[0])
    if time_limit is not None and (
        isinstance(time_limit, bool) or not isinstance(time_limit, (int, float)) or time_limit <= 0
    ):
        raise OptionError("expected seconds > 0", key="time_limit", value=time_limit)
    deadline = Deadline(time_limit)
    tau = default_horizon(scenario)
    graphs = time_expanded_graphs(scenario, tau)
    reason = infeasibility_reason(scenario, graphs) or endpoint_infeasibility(scenario, tau)
    if reason is not None:
        return BoundReport(None, None, {}, deadline.elapsed(), tau, True, reason)
    if methods == DEFAULT_METHODS:  # the default set (the CLI passes it as a list)
        methods = default_bound_methods(scenario)
    share = 0.5 if "lp" in methods else 1.0
    own = tuple(m for m in methods if m in BOUND_METHODS) or ("independent",)
    cliques = _lp_cliques(scenario, graphs) if "colgen" in own else None
    team = team_bound(
        scenario, graphs, deadline=deadline, budget_share=share, methods=own, cliques=cliques
    )
    bounds: dict[str, float | None] = {m: team.bounds.get(m) for m in own}
    if "independent" not in methods:
        bounds.pop("independent", None)
    if "lp" in methods:
        import dpcopt

        left = deadline.remaining()
        lp = dpcopt.solve(
            scenario, method="lp", time_limit=None if left is None else max(left, 0.1)
        )
        if lp.status == "infeasible":
            bounds["lp"] = math.inf
        elif lp.bound_source == "lp" or lp.status == "optimal":
            bounds["lp"] = lp.lower_bound
    finite = {k: v for k, v in bounds.items() if v is not None}
    if any(math.isinf(v) for v in finite.values()):
        who = next(k for k, v in finite.items() if math.isinf(v))
        message = f"proved infeasible at horizon {tau} by the {who} bound"
        return BoundReport(None, None, bounds, deadline.elapsed(), tau, True, message)
    if not finite:  # only independent was computed implicitly
        finite = {"independent": team.bounds["independent"]}
        bounds = {**bounds, **finite}
    source = max(finite, key=lambda k: (finite[k], -list(finite).index(k)))
    return BoundReport(float(finite[source]), source, bounds, deadline.elapsed(), tau)
