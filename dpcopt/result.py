"""One result type for every method, serialised exactly as the plan contract.

Statuses (SCENARIO.md): ``optimal`` (proved), ``feasible`` (valid plan,
optimality not proved), ``infeasible`` (proved that no valid plan exists at
this horizon), ``unknown`` (no valid plan and nothing proved).

Methods do not build a :class:`Result` themselves: they return an
:class:`Outcome`, and :func:`dpcopt.solve` validates its paths with the
independent validator, prices them, and makes the result honest.
"""

from __future__ import annotations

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
    """

    status: str
    paths: np.ndarray | None = None
    lower_bound: float | None = None
    horizon: int | None = None
    message: str | None = None
    extra: Mapping[str, Any] = field(default_factory=dict)
    bound_source: str | None = None

    def __post_init__(self) -> None:
        if self.status not in STATUSES:
            raise ValueError(f"status must be one of {', '.join(STATUSES)}, got {self.status!r}")


def relative_gap(cost: float | None, lower_bound: float | None) -> float | None:
    """``(cost - lower_bound) / cost``; 0 when both are 0; ``None`` if either is missing.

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

    ``to_dict()`` gives exactly the contract's plan JSON (plus ``message``
    when there is one); ``extra`` holds method-specific data and is left out
    of the JSON unless asked for.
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

    def __post_init__(self) -> None:
        if self.status not in STATUSES:
            raise ValueError(f"status must be one of {', '.join(STATUSES)}, got {self.status!r}")
        object.__setattr__(self, "extra", MappingProxyType(dict(self.extra)))
        if self.paths is not None:
            frozen = {k: tuple((int(x), int(y)) for x, y in p) for k, p in self.paths.items()}
            object.__setattr__(self, "paths", MappingProxyType(frozen))

    @property
    def success(self) -> bool:
        """True when a valid plan was returned (``optimal`` or ``feasible``)."""
        return self.status in SUCCESS

    @property
    def exit_code(self) -> int:
        """0 for a valid plan, 1 otherwise (SCENARIO.md)."""
        return 0 if self.success else 1

    def path_array(self) -> np.ndarray | None:
        """``(K, tau + 1, 2)`` cells in agent order, or ``None`` without a plan."""
        if self.paths is None:
            return None
        return np.array(list(self.paths.values()), dtype=int)

    def to_dict(self, *, extra: bool = False) -> dict[str, Any]:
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
        if self.message:
            d["message"] = self.message
        if "messages" in self.extra:  # distributed DPC's traffic (docs/dpc.md)
            d["messages"] = jsonable(self.extra["messages"])
        if extra:
            d["extra"] = jsonable(dict(self.extra))
        return d

    def to_json(self, *, indent: int | None = None, extra: bool = False) -> str:
        return json.dumps(self.to_dict(extra=extra), indent=indent)

    def __repr__(self) -> str:
        cost = "None" if self.cost is None else f"{self.cost:.6g}"
        return f"Result(status={self.status!r}, method={self.method!r}, cost={cost}, horizon={self.horizon})"


def _num(x: float | None) -> float | None:
    if x is None or not math.isfinite(x):
        return None
    return float(x)


def jsonable(value: Any) -> Any:
    """``value`` as strict JSON data: numpy scalars and arrays to Python, non-finite floats to None.

    Mappings, lists and tuples are converted item by item, objects with a
    ``to_dict`` by it; anything else JSON cannot hold becomes its ``repr``.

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
