"""Run several methods on one scenario and compare them against the best proved bound.

Every method goes through the front door (:func:`dpcopt.solve`), so every
plan is validated and priced by the contract. The *best proved bound* is the
largest ``lower_bound`` among the methods that planned at the common horizon
(a bound at one horizon says nothing about another); each row's gap is
``(cost - best) / cost``. With an energy column, each plan's energy
``sum ||p(t+1) - p(t)||^2`` is reported next to the QP relaxation's energy
bound (:func:`formulations.qp_bound.energy_bound`, imported only when asked
for). Orchestration layer: it runs methods through the front door; the figure
is :func:`dpcopt.plotting.compare.plot_gaps`.

Examples
--------
>>> from dpcopt.scenario import Agent, GridMap, Scenario
>>> s = Scenario(grid=GridMap.empty(3, 2), agents=(Agent("a", (0, 0), (2, 0)),
...     Agent("b", (2, 0), (0, 0))), moves=4, cost="time", horizon=4, separation=1.0)
>>> c = compare_methods(s, ["independent", "milp"])
>>> [(r.method, r.status, r.cost) for r in c.rows]
[('independent', 'unknown', 4.0), ('milp', 'optimal', 6.0)]
>>> c.best_bound, c.rows[1].gap_to_best
(6.0, 0.0)
"""

from __future__ import annotations

import html
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

from dpcopt.deadline import Deadline, TimeLimitReached
from dpcopt.errors import OptionError
from dpcopt.graph import default_horizon
from dpcopt.result import Result
from dpcopt.scenario import Scenario
from dpcopt.solve import METHODS, solve

__all__ = [
    "ComparisonRow",
    "Comparison",
    "compare_methods",
    "comparison_table",
    "parse_methods",
]


@dataclass(frozen=True)
class ComparisonRow:
    """One method's outcome: the contract's fields, its gap to the best bound, its energy.

    Attributes
    ----------
    method, status : str
        The method's name and the status of its :class:`~dpcopt.result.Result`.
    cost, lower_bound, gap : float or None
        As in the plan JSON.
    gap_to_best : float or None
        ``(cost - best_bound) / cost`` against the best bound any method proved at the
        common horizon; ``None`` without a valid plan or a bound.
    solve_time : float
        Seconds spent in the method.
    horizon : int or None
        The horizon the method planned at.
    message : str or None
        The result's message.
    energy : float or None
        The plan's energy ``sum ||p(t+1) - p(t)||^2``, when an energy column was asked for.

    Examples
    --------
    >>> ComparisonRow("dpc", "feasible", 10.0, 9.0, 0.1, 0.05, 0.01, 8).to_dict()["gap_to_best"]
    0.05
    """

    method: str
    status: str
    cost: float | None
    lower_bound: float | None
    gap: float | None
    gap_to_best: float | None
    solve_time: float
    horizon: int | None
    message: str | None = None
    energy: float | None = None

    def to_dict(self) -> dict[str, Any]:
        """The row as JSON-ready data (non-finite numbers become ``None``).

        Returns
        -------
        dict
        """
        return {k: _num(v) for k, v in self.__dict__.items()}


@dataclass(frozen=True)
class Comparison:
    """All rows, the best proved bound and which method proved it, and the energy bound.

    Attributes
    ----------
    scenario : str
        The scenario's name.
    horizon : int or None
        The common horizon (the scenario's, or the default one): bounds at other
        horizons are left out of ``best_bound``. ``None`` when the default one
        was not found within the time limit (a large map): no bound is compared.
    rows : tuple of ComparisonRow
        One per method, in the order they ran.
    best_bound : float or None
        The largest proved lower bound at ``horizon``; ``None`` when there is none or
        when a method proved the scenario infeasible (then no plan exists to bound).
    best_bound_method : str or None
        The method that proved ``best_bound``.
    energy_bound : float or None
        The QP relaxation's bound on every plan's energy, when asked for.
    notes : tuple of str
        What the table cannot show (horizons that differ, infeasibility proofs).

    Examples
    --------
    >>> Comparison("s", 4, (), None, None).to_dict()["rows"]
    []
    """

    scenario: str
    horizon: int | None
    rows: tuple[ComparisonRow, ...]
    best_bound: float | None
    best_bound_method: str | None
    energy_bound: float | None = None
    notes: tuple[str, ...] = field(default_factory=tuple)

    def to_dict(self) -> dict[str, Any]:
        """The comparison as JSON-ready data (``dpcopt compare --json``).

        Returns
        -------
        dict
        """
        return {
            "scenario": self.scenario,
            "horizon": self.horizon,
            "best_bound": _num(self.best_bound),
            "best_bound_method": self.best_bound_method,
            "energy_bound": _num(self.energy_bound),
            "rows": [r.to_dict() for r in self.rows],
            "notes": list(self.notes),
        }

    def __repr__(self) -> str:
        """The table of :func:`comparison_table` under a title line (one row per method).

        Examples
        --------
        >>> row = ComparisonRow("milp", "optimal", 10.0, 10.0, 0.0, 0.0, 0.5, 6)
        >>> Comparison("demo", 6, (row,), 10.0, "milp", notes=("a note",))
        Comparison of 'demo' at horizon 6:
        method  status   cost     lower bound  gap    gap to best  time (s)
        milp    optimal  10.0000  10.0000      0.00%  0.00%        0.50
        best proved bound at horizon 6: 10.0000 (milp)
        note: a note
        """
        return f"Comparison of {self.scenario!r} at {_at(self.horizon)}:\n" + comparison_table(self)

    def _repr_html_(self) -> str:
        """The same table as HTML for Jupyter: a caption, a header row, the bound and notes below."""
        head, body, footer = _table_parts(self)

        def row(cells: list[str], tag: str) -> str:
            return (
                "<tr>"
                + "".join(f"<{tag} style='text-align:left'>{html.escape(x)}</{tag}>" for x in cells)
                + "</tr>"
            )

        caption = html.escape(f"dpcopt.Comparison: {self.scenario} at {_at(self.horizon)}")
        rows = row(head, "th") + "".join(row(cells, "td") for cells in body)
        below = "".join(f"<li>{html.escape(line)}</li>" for line in footer)
        return f"<table><caption>{caption}</caption>{rows}</table><ul>{below}</ul>"


def _at(horizon: int | None) -> str:
    return "an unknown horizon" if horizon is None else f"horizon {horizon}"


def _num(x: Any) -> Any:
    if isinstance(x, float) and not math.isfinite(x):
        return None
    return x


def parse_methods(text: str) -> list[str]:
    """``"dpc,milp"`` -> ``["dpc", "milp"]``; unknown or repeated names raise :class:`OptionError`.

    Parameters
    ----------
    text : str
        Method names separated by commas.

    Returns
    -------
    list of str

    Raises
    ------
    OptionError
        For an empty list, an unknown method or a method listed twice.

    Examples
    --------
    >>> parse_methods("independent, milp")
    ['independent', 'milp']
    """
    names = [m.strip() for m in text.split(",") if m.strip()]
    if not names:
        raise OptionError("expected a comma-separated list of methods", key="--methods", value=text)
    for name in names:
        if name not in METHODS:
            raise OptionError(
                f"unknown method (expected {', '.join(METHODS)})", key="--methods", value=name
            )
    if len(set(names)) != len(names):
        raise OptionError("a method is listed twice", key="--methods", value=text)
    return names


def _energy_bound(scenario: Scenario, horizon: int, time_limit: float | None) -> float | None:
    """The QP relaxation's proved bound on every plan's squared-step energy, or None."""
    from formulations.qp_bound import energy_bound

    result = energy_bound(scenario, horizon=horizon, time_limit=time_limit)
    return float(result.bound) if result.status == "bound" else None


def compare_methods(
    scenario: Scenario,
    methods: Sequence[str],
    *,
    time_limit: float | None = None,
    energy: bool = False,
    options: dict[str, dict[str, Any]] | None = None,
    notify: Callable[[str], None] | None = None,
) -> Comparison:
    """Run ``methods`` (their default options, plus ``options[method]``) and compare them.

    Parameters
    ----------
    scenario : Scenario
    methods : sequence of str
        Method names of :data:`dpcopt.METHODS`, run in this order.
    time_limit : float, optional
        Seconds for each method (a method's own ``time_limit`` option wins).
    energy : bool
        Add the energy column and the QP energy bound (also when ``"qp"`` is a method).
    options : dict, optional
        ``{method: {option: value}}``, handed to :func:`dpcopt.solve`.
    notify : callable, optional
        ``notify(name)`` is called before each method runs (the CLI prints it).

    Returns
    -------
    Comparison

    Examples
    --------
    >>> from dpcopt.scenario import Agent, GridMap, Scenario
    >>> s = Scenario(grid=GridMap.empty(3, 1), agents=(Agent("a", (0, 0), (2, 0)),))
    >>> compare_methods(s, ["independent"]).rows[0].status
    'optimal'
    """
    options = options or {}
    horizon: int | None = None
    late = None
    try:  # the searches are cached for the methods; on a large map they keep the limit too
        horizon = default_horizon(scenario, deadline=Deadline(time_limit))
    except TimeLimitReached as stop:
        late = str(stop)
    results: list[Result] = []
    for name in methods:
        if notify is not None:
            notify(name)
        kwargs = dict(options.get(name, {}))
        if time_limit is not None:
            kwargs.setdefault("time_limit", time_limit)
        results.append(solve(scenario, method=name, **kwargs))
    notes: list[str] = []
    if late is not None:
        notes.append(f"no common horizon ({late}): no bound is compared")
    same = [r for r in results if horizon is not None and r.horizon == horizon]
    for r in results:
        if horizon is not None and r.horizon != horizon:
            notes.append(
                f"{r.method} planned at horizon {r.horizon}, not {horizon}: its bound is left out"
            )
    bounded = [r for r in same if r.lower_bound is not None and r.status != "infeasible"]
    best = max(bounded, key=lambda r: (r.lower_bound, r.status == "optimal")) if bounded else None
    best_bound = None if best is None else float(best.lower_bound)
    infeasible = [r.method for r in same if r.status == "infeasible"]
    if infeasible:
        # A proof that no plan exists leaves nothing to bound: no "best proved bound".
        best, best_bound = None, None
        notes.append(f"proved infeasible at horizon {horizon} by {', '.join(infeasible)}")
    plan_energy = energy_bound = None
    if energy or "qp" in methods:
        from formulations.qp import plan_energy

        if horizon is not None:
            energy_bound = _energy_bound(scenario, horizon, time_limit)
    rows = []
    for r in results:
        to_best = None
        if best_bound is not None and r.cost is not None and r.horizon == horizon and r.success:
            to_best = 0.0 if r.cost == 0 else max(0.0, (r.cost - best_bound) / r.cost)
        e = (
            plan_energy(scenario, r.paths)
            if plan_energy is not None and r.paths is not None
            else None
        )
        rows.append(
            ComparisonRow(
                method=r.method,
                status=r.status,
                cost=r.cost,
                lower_bound=r.lower_bound,
                gap=r.gap,
                gap_to_best=to_best,
                solve_time=float(r.solve_time),
                horizon=r.horizon,
                message=r.message,
                energy=e,
            )
        )
    return Comparison(
        scenario=scenario.name or "",
        horizon=horizon,
        rows=tuple(rows),
        best_bound=best_bound,
        best_bound_method=None if best is None else best.method,
        energy_bound=energy_bound,
        notes=tuple(notes),
    )


def comparison_table(c: Comparison) -> str:
    """The rows as aligned text, then the best bound and the notes.

    Parameters
    ----------
    c : Comparison

    Returns
    -------
    str

    Examples
    --------
    >>> print(comparison_table(Comparison("s", 4, (), None, None)))
    method  status  cost  lower bound  gap  gap to best  time (s)
    best proved bound at horizon 4: -
    """
    head, body, footer = _table_parts(c)
    lines = [head, *body]
    widths = [max(len(row[i]) for row in lines) for i in range(len(head))]
    text = ["  ".join(cell.ljust(w) for cell, w in zip(row, widths)).rstrip() for row in lines]
    return "\n".join(text + footer)


def _table_parts(c: Comparison) -> tuple[list[str], list[list[str]], list[str]]:
    """Header, one row of cells per method, and the lines below (bound, energy, notes)."""
    energy = any(r.energy is not None for r in c.rows) or c.energy_bound is not None
    head = ["method", "status", "cost", "lower bound", "gap", "gap to best", "time (s)"]
    if energy:
        head.append("energy")
    body = []
    for r in c.rows:
        cells = [
            r.method,
            r.status,
            _f(r.cost),
            _f(r.lower_bound),
            _pct(r.gap),
            _pct(r.gap_to_best),
            f"{r.solve_time:.2f}",
        ]
        if energy:
            cells.append(_f(r.energy))
        body.append(cells)
    footer = []
    where = f" ({c.best_bound_method})" if c.best_bound_method else ""
    if any(n.startswith("proved infeasible") for n in c.notes):
        footer.append(f"no plan exists at {_at(c.horizon)}: nothing to bound")
    else:
        footer.append(f"best proved bound at {_at(c.horizon)}: {_f(c.best_bound)}{where}")
    if c.energy_bound is not None:
        footer.append(f"energy bound (qp): {_f(c.energy_bound)}")
    footer.extend(f"note: {n}" for n in c.notes)
    return head, body, footer


def _f(x: float | None) -> str:
    return "-" if x is None else f"{x:.4f}"


def _pct(x: float | None) -> str:
    return "-" if x is None else f"{100 * x:.2f}%"
