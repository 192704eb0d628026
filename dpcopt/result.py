"""One result type for every method, serialised exactly as the plan contract.

Statuses (SCENARIO.md): ``optimal`` (proved), ``feasible`` (valid plan,
optimality not proved), ``infeasible`` (proved that no valid plan exists at
this horizon), ``unknown`` (no valid plan and nothing proved).

Methods do not build a :class:`Result` themselves: they return an
:class:`Outcome`, and :func:`dpcopt.solve` validates its paths with the
independent validator, prices them, and makes the result honest.
"""

from __future__ import annotations

import html
import json
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

import numpy as np

__all__ = ["STATUSES", "Outcome", "Result", "relative_gap", "jsonable"]

STATUSES = ("optimal", "feasible", "infeasible", "unknown")
SUCCESS = ("optimal", "feasible")


@dataclass(frozen=True)
class Outcome:
    """What a method hands back to the front door.

    Attributes
    ----------
    status : str
        The method's own claim, one of :data:`STATUSES`; the front door turns
        ``optimal``/``feasible`` into ``unknown`` if the validator rejects the plan.
    paths : (K, tau + 1, 2) int array or None
        Cells ``(x, y)`` per agent and step, in the scenario's agent order.
    lower_bound : float or None
        A proved lower bound on the optimal cost at ``horizon``.
    horizon : int or None
    message : str or None
        Why, in words (for ``infeasible``/``unknown``, or the raw backend status).
    extra : mapping
        Method-specific data (history, model size, trajectories...).
    bound_source : str or None
        Which bound ``lower_bound`` is (``independent``, ``lp``, ``milp``, ``pairwise``...).
    trajectory : (K, tau + 1, 2) float array or None
        Continuous methods: waypoints in cell units, straight-line motion between them.
    trajectory_lower_bound : float or None
        Continuous methods: a proved lower bound on the length of any valid trajectory.

    Raises
    ------
    ValueError
        When ``status`` is not one of :data:`STATUSES`.

    Examples
    --------
    >>> import numpy as np
    >>> Outcome("feasible", paths=np.zeros((2, 4, 2), dtype=int), horizon=3).status
    'feasible'
    >>> Outcome("solved")
    Traceback (most recent call last):
    ...
    ValueError: status must be one of optimal, feasible, infeasible, unknown, got 'solved'
    """

    status: str
    paths: np.ndarray | None = None
    lower_bound: float | None = None
    horizon: int | None = None
    message: str | None = None
    extra: Mapping[str, Any] = field(default_factory=dict)
    bound_source: str | None = None
    trajectory: np.ndarray | None = None
    trajectory_lower_bound: float | None = None

    def __post_init__(self) -> None:
        if self.status not in STATUSES:
            raise ValueError(f"status must be one of {', '.join(STATUSES)}, got {self.status!r}")


def relative_gap(cost: float | None, lower_bound: float | None) -> float | None:
    """``(cost - lower_bound) / cost``; 0 when both are 0; ``None`` if either is missing.

    Parameters
    ----------
    cost : float or None
        A plan's cost.
    lower_bound : float or None
        A proved lower bound on the optimal cost.

    Returns
    -------
    float or None
        The relative gap, clipped below at 0; ``0.0`` when ``cost`` is 0; ``None``
        when either is ``None`` or ``cost`` is not finite.

    Examples
    --------
    >>> relative_gap(10.0, 8.0)
    0.2
    >>> relative_gap(0.0, 0.0), relative_gap(None, 1.0)
    (0.0, None)
    """
    if cost is None or lower_bound is None or not math.isfinite(cost):
        return None
    if cost == 0:
        return 0.0
    return max(0.0, (cost - lower_bound) / cost)


@dataclass(frozen=True)
class Result:
    """The result of :func:`dpcopt.solve`, whatever the method.

    ``to_dict()`` gives exactly the contract's plan JSON (SCENARIO.md, plus
    ``message`` when there is one); ``extra`` holds method-specific data and is
    left out of the JSON unless asked for. In a notebook the result shows as
    a small table led by status, message, cost, bound and gap.

    Attributes
    ----------
    status : {"optimal", "feasible", "infeasible", "unknown"}
        ``optimal``: proved; ``feasible``: a valid plan, optimality not proved;
        ``infeasible``: proved that no valid plan exists at ``horizon``;
        ``unknown``: no valid plan and nothing proved.
    method : str
        The method that ran (a key of :data:`dpcopt.solve.METHODS`).
    cost : float or None
        The plan's cost by the scenario's rule, priced by the validator.
    lower_bound : float or None
        A proved lower bound on the optimal cost at ``horizon``.
    gap : float or None
        ``(cost - lower_bound) / cost``.
    solve_time : float
        Wall seconds spent in the method (a chained start included), not loading.
    horizon : int or None
        ``tau``: each path has ``tau + 1`` cells.
    paths : mapping name -> tuple of (x, y) cells, or None
        Every agent's plan, read-only.
    violations : tuple of Violation
        What the independent validator found in ``paths`` (empty for a valid plan).
    message : str or None
        Why, in words (infeasible, unknown, a time limit, the backend's status).
    extra : mapping
        Method-specific data (history, model size, warm-start notes...), read-only.
    bound_source : str or None
        Which bound ``lower_bound`` is (``independent``, ``lp``, ``milp``...).
    trajectory : (K, tau + 1, 2) float ndarray or None
        Continuous methods (``qp``): every agent's waypoints, read-only.
    trajectory_cost : float or None
        The trajectory's length summed over agents (computed by the continuous validator).
    trajectory_lower_bound : float or None
        A proved lower bound on the length of any valid continuous trajectory.

    Raises
    ------
    ValueError
        When ``status`` is not one of :data:`STATUSES`, or ``trajectory`` is not
        of shape ``(K, tau + 1, 2)``.

    Examples
    --------
    >>> r = Result("optimal", "independent", 2.0, 2.0, 0.0, 0.01, 2, {"a": [(0, 0), (1, 0), (2, 0)]})
    >>> r.success, r.paths["a"]
    (True, ((0, 0), (1, 0), (2, 0)))
    >>> r.paths["a"] = ()  # read-only
    Traceback (most recent call last):
    ...
    TypeError: 'mappingproxy' object does not support item assignment
    """

    status: str
    method: str
    cost: float | None
    lower_bound: float | None
    gap: float | None
    solve_time: float
    horizon: int | None
    paths: Mapping[str, tuple[tuple[int, int], ...]] | None
    violations: tuple = ()
    message: str | None = None
    extra: Mapping[str, Any] = field(default_factory=dict)
    bound_source: str | None = None
    trajectory: np.ndarray | None = field(default=None, repr=False)
    trajectory_cost: float | None = None
    trajectory_lower_bound: float | None = None

    def __post_init__(self) -> None:
        if self.status not in STATUSES:
            raise ValueError(f"status must be one of {', '.join(STATUSES)}, got {self.status!r}")
        object.__setattr__(self, "extra", MappingProxyType(dict(self.extra)))
        if self.paths is not None:
            frozen = {k: tuple((int(x), int(y)) for x, y in p) for k, p in self.paths.items()}
            object.__setattr__(self, "paths", MappingProxyType(frozen))
        if self.trajectory is not None:
            traj = np.array(self.trajectory, dtype=float)
            if traj.ndim != 3 or traj.shape[2] != 2:
                raise ValueError(f"trajectory must be (K, tau + 1, 2), got shape {traj.shape}")
            traj.setflags(write=False)
            object.__setattr__(self, "trajectory", traj)

    @property
    def success(self) -> bool:
        """True when a valid plan was returned (``optimal`` or ``feasible``)."""
        return self.status in SUCCESS

    def path_array(self) -> np.ndarray | None:
        """``(K, tau + 1, 2)`` cells in agent order, or ``None`` without a plan.

        Returns
        -------
        ndarray of int, shape (K, tau + 1, 2), or None
            A new array: cell ``(x, y)`` of agent ``k`` at step ``t``, in the
            order of ``paths``.

        Examples
        --------
        >>> r = Result("feasible", "dpc", 1.0, None, None, 0.0, 1, {"a": [(0, 0), (1, 0)]})
        >>> r.path_array().tolist()
        [[[0, 0], [1, 0]]]
        >>> Result("unknown", "dpc", None, None, None, 0.0, None, None).path_array() is None
        True
        """
        if self.paths is None:
            return None
        return np.array(list(self.paths.values()), dtype=int)

    def to_dict(self, *, extra: bool = False) -> dict[str, Any]:
        """The plan JSON of SCENARIO.md as Python data (optional keys only when set).

        Parameters
        ----------
        extra : bool, default False
            Also include ``"extra"``, the method-specific data made JSON-safe by
            :func:`jsonable`.

        Returns
        -------
        dict
            Always ``status``, ``method``, ``cost``, ``lower_bound``, ``gap``
            (non-finite numbers as ``None``), ``solve_time`` (rounded to 1 us),
            ``horizon``, ``paths`` (``{name: [[x, y], ...]}`` or ``None``) and
            ``violations``; ``bound_source`` when there is a bound; ``trajectory``,
            ``trajectory_cost`` and (if known) ``trajectory_lower_bound`` for a
            continuous result; ``message`` when there is one.

        Examples
        --------
        >>> r = Result("infeasible", "milp", None, None, None, 0.5, 3, None, message="too short")
        >>> r.to_dict()
        {'status': 'infeasible', 'method': 'milp', 'cost': None, 'lower_bound': None, 'gap': None, 'solve_time': 0.5, 'horizon': 3, 'paths': None, 'violations': [], 'message': 'too short'}
        """
        d: dict[str, Any] = {
            "status": self.status,
            "method": self.method,
            "cost": _num(self.cost),
            "lower_bound": _num(self.lower_bound),
            "gap": _num(self.gap),
            "solve_time": round(float(self.solve_time), 6),
            "horizon": self.horizon,
            "paths": None
            if self.paths is None
            else {k: [list(c) for c in p] for k, p in self.paths.items()},
            "violations": [v.to_dict() for v in self.violations],
        }
        if self.bound_source is not None and self.lower_bound is not None:
            d["bound_source"] = self.bound_source
        if self.trajectory is not None:
            names = list(self.paths) if self.paths is not None else range(len(self.trajectory))
            d["trajectory"] = {str(n): self.trajectory[k].tolist() for k, n in enumerate(names)}
            d["trajectory_cost"] = _num(self.trajectory_cost)
            if self.trajectory_lower_bound is not None:
                d["trajectory_lower_bound"] = _num(self.trajectory_lower_bound)
        if self.message:
            d["message"] = self.message
        if "messages" in self.extra:  # distributed DPC's traffic (docs/dpc.md)
            d["messages"] = jsonable(self.extra["messages"])
        if extra:
            d["extra"] = jsonable(dict(self.extra))
        return d

    def to_json(self, *, indent: int | None = None, extra: bool = False) -> str:
        """:meth:`to_dict` as strict JSON text.

        Parameters
        ----------
        indent : int, optional
            Passed to :func:`json.dumps`; ``None`` (default) gives one line.
        extra : bool, default False
            As in :meth:`to_dict`.

        Returns
        -------
        str

        Examples
        --------
        >>> r = Result("optimal", "dpc", 1.0, 1.0, 0.0, 0.0, 1, {"a": [(0, 0), (1, 0)]})
        >>> r.to_json()[:55]
        '{"status": "optimal", "method": "dpc", "cost": 1.0, "lo'
        """
        return json.dumps(self.to_dict(extra=extra), indent=indent)

    def plot(self, scenario: Any, *, ax: Any = None, **kw: Any) -> Any:
        """Draw this plan on ``scenario``'s map; returns the matplotlib Axes.

        A convenience for notebooks: forwards to ``dpcopt.plotting.plot_plan``
        (the faces layer, imported only here and only when called).

        Parameters
        ----------
        scenario : Scenario
            The scenario this result plans (its map, starts and goals are drawn).
        ax : matplotlib Axes, optional
            Where to draw; ``None`` makes a new figure with ``matplotlib.pyplot``.
        **kw
            Passed on to ``plot_plan``; ``trajectory`` defaults to this result's
            continuous trajectory (``None`` for a grid-only result).

        Returns
        -------
        matplotlib.axes.Axes

        Examples
        --------
        Skipped in the doctest run (importing matplotlib takes seconds):

        >>> from dpcopt import solve
        >>> from dpcopt.scenario import Agent, GridMap, Scenario
        >>> s = Scenario(grid=GridMap.empty(3, 1), agents=(Agent("a", (0, 0), (2, 0)),), horizon=2)
        >>> ax = solve(s, method="independent").plot(s)  # doctest: +SKIP
        >>> ax.get_title()  # doctest: +SKIP
        '3x1 map, 1 agent'
        """
        from dpcopt.plotting import plot_plan

        kw.setdefault("trajectory", self.trajectory)
        return plot_plan(scenario, self, ax=ax, **kw)

    def _headline(self) -> list[tuple[str, str]]:
        rows = [("status", self.status), ("method", self.method)]
        if self.message:
            rows.append(("message", self.message))
        rows.append(("cost", _fmt(self.cost)))
        bound = _fmt(self.lower_bound)
        if self.bound_source is not None and self.lower_bound is not None:
            bound += f" ({self.bound_source})"
        rows.append(("lower bound", bound))
        rows.append(("gap", "-" if self.gap is None else f"{100 * self.gap:.2f}%"))
        if self.trajectory is not None:
            rows.append(("trajectory cost", _fmt(self.trajectory_cost)))
            if self.trajectory_lower_bound is not None:
                rows.append(("trajectory bound", _fmt(self.trajectory_lower_bound)))
        agents = "-" if self.paths is None else str(len(self.paths))
        rows += [
            ("horizon", "-" if self.horizon is None else str(self.horizon)),
            ("agents", agents),
            ("violations", str(len(self.violations))),
            ("solve time", f"{self.solve_time:.3f} s"),
        ]
        return rows

    def __repr__(self) -> str:
        """Status first, then the numbers a reader looks for.

        Examples
        --------
        >>> Result("feasible", "dpc", 10.0, 8.0, 0.2, 0.5, 4, None, bound_source="independent")
        Result(status='feasible', method='dpc', cost=10, lower_bound=8 (independent), gap=20.00%, horizon=4)
        """
        parts = [f"status={self.status!r}", f"method={self.method!r}"]
        if self.message:
            parts.append(f"message={self.message!r}")
        bound = _fmt(self.lower_bound, ".6g")
        if self.bound_source is not None and self.lower_bound is not None:
            bound += f" ({self.bound_source})"
        parts += [
            f"cost={_fmt(self.cost, '.6g')}",
            f"lower_bound={bound}",
            f"gap={'None' if self.gap is None else f'{100 * self.gap:.2f}%'}",
        ]
        if self.trajectory is not None:
            parts.append(f"trajectory_cost={_fmt(self.trajectory_cost, '.6g')}")
        parts.append(f"horizon={self.horizon}")
        return f"Result({', '.join(parts)})"

    def _repr_html_(self) -> str:
        """A two-column table for Jupyter."""
        cells = "".join(
            f"<tr><th style='text-align:left'>{html.escape(k)}</th>"
            f"<td style='text-align:left'>{html.escape(v)}</td></tr>"
            for k, v in self._headline()
        )
        return f"<table><caption>dpcopt.Result</caption>{cells}</table>"


def _fmt(x: float | None, spec: str = ".4f") -> str:
    return "None" if x is None else format(x, spec)


def _num(x: float | None) -> float | None:
    if x is None or not math.isfinite(x):
        return None
    return float(x)


def jsonable(value: Any) -> Any:
    """``value`` as strict JSON data: numpy scalars and arrays to Python, non-finite floats to None.

    Mappings, lists and tuples are converted item by item, objects with a
    ``to_dict`` by it; anything else JSON cannot hold becomes its ``repr``.

    Parameters
    ----------
    value : object
        Any data, typically a result's ``extra``.

    Returns
    -------
    object
        Nested dicts (string keys), lists, ``str``, ``int``, ``float``, ``bool``
        and ``None`` only.

    Examples
    --------
    >>> import numpy as np
    >>> jsonable({"a": np.float64(1.5), "b": [np.inf, 2], "c": np.arange(2), "d": np.bool_(True)})
    {'a': 1.5, 'b': [None, 2], 'c': [0, 1], 'd': True}
    """
    if isinstance(value, Mapping):
        return {str(k): jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return jsonable(value.tolist())
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        v = float(value)
        return v if math.isfinite(v) else None
    if hasattr(value, "to_dict"):
        return jsonable(value.to_dict())
    if isinstance(value, str) or value is None:
        return value
    return repr(value)
