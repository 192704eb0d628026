"""The validator's verdict: typed violations and the plan check that holds them."""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

__all__ = ["KINDS", "Violation", "PlanCheck", "ALONG_MOTION"]

ALONG_MOTION = "along motion"
"""``detail`` of a separation violation found along the motion from ``step`` to ``step + 1``."""

KINDS = (
    "malformed",
    "length",
    "start",
    "goal",
    "off_map",
    "blocked",
    "move",
    "corner",
    "separation",
    "swap",
    "communication",
    "missing_agent",
    "unknown_agent",
)
"""Every kind of violation, in the order :func:`dpcopt.validate.validate_plan` reports them."""


def _optional_float(value: Any, what: str) -> float | None:
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise TypeError(f"Violation.{what}: expected a number or None, got {value!r}")
    return float(value)


@dataclass(frozen=True)
class Violation:
    """One broken rule of SCENARIO.md "What a valid plan is".

    Parameters
    ----------
    kind : str
        One of :data:`KINDS`.
    agents : tuple of str
        The agent (one name) or pair (two names, in scenario order) at fault;
        empty for a plan-wide fault such as a horizon mismatch.
    step : int or None
        The step ``t``; for motion between ``t`` and ``t + 1`` (moves, corner
        cutting, separation along motion, swaps) it is ``t``.
    value, bound : float or None
        What was measured and the limit it broke (e.g. a distance and ``r``).
    detail : str
        Human-readable specifics (cells, etc.) for :meth:`__str__`; not part of
        equality or of :meth:`to_dict`.

    Examples
    --------
    >>> v = Violation("separation", ("a", "b"), 3, 0.5, 1.0)
    >>> v.to_dict()
    {'kind': 'separation', 'agents': ['a', 'b'], 'step': 3, 'value': 0.5, 'bound': 1.0}
    >>> print(v)
    separation: a, b at t=3: distance 0.5 < 1
    """

    kind: str
    agents: tuple[str, ...]
    step: int | None = None
    value: float | None = None
    bound: float | None = None
    detail: str = field(default="", compare=False, repr=False)

    def __post_init__(self) -> None:
        if self.kind not in KINDS:
            raise ValueError(
                f"Violation.kind: expected one of {', '.join(KINDS)}, got {self.kind!r}"
            )
        if isinstance(self.agents, str):
            raise TypeError(
                f"Violation.agents: expected a tuple of names, got the string {self.agents!r}"
            )
        agents = tuple(self.agents)
        if not all(isinstance(a, str) for a in agents):
            raise TypeError(f"Violation.agents: expected names (str), got {agents!r}")
        object.__setattr__(self, "agents", agents)
        if self.step is not None:
            if isinstance(self.step, bool) or not isinstance(self.step, (int, np.integer)):
                raise TypeError(f"Violation.step: expected an integer or None, got {self.step!r}")
            object.__setattr__(self, "step", int(self.step))
        object.__setattr__(self, "value", _optional_float(self.value, "value"))
        object.__setattr__(self, "bound", _optional_float(self.bound, "bound"))

    @classmethod
    def _trusted(
        cls,
        kind: str,
        agents: tuple[str, ...],
        step: int | None,
        value: float | None,
        bound: float | None,
        detail: str = "",
    ) -> Violation:
        """Build without the checks of ``__post_init__``, for the validator's kernels.

        A badly broken plan has tens of thousands of violations; the kernels
        already hand over Python ints, floats and name tuples.
        """
        v = object.__new__(cls)
        v.__dict__.update(
            kind=kind, agents=agents, step=step, value=value, bound=bound, detail=detail
        )
        return v

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready: ``{"kind", "agents", "step", "value", "bound"}`` (non-finite -> None).

        Returns
        -------
        dict
            ``agents`` as a list; ``detail`` is left out.

        Examples
        --------
        >>> Violation("length", (), None, 3, float("inf")).to_dict()
        {'kind': 'length', 'agents': [], 'step': None, 'value': 3.0, 'bound': None}
        """

        def clean(x: float | None) -> float | None:
            return x if x is not None and math.isfinite(x) else None

        return {
            "kind": self.kind,
            "agents": list(self.agents),
            "step": self.step,
            "value": clean(self.value),
            "bound": clean(self.bound),
        }

    def __str__(self) -> str:
        who = ", ".join(self.agents) if self.agents else "plan"
        where = f" at t={self.step}" if self.step is not None else ""
        if self.kind == "separation" and self.value is not None and self.bound is not None:
            if self.detail == ALONG_MOTION and self.step is not None:
                span = f" between t={self.step} and t={self.step + 1}"
                return f"separation: {who}{span}: closest {self.value:.6g} < {self.bound:g}"
            return f"separation: {who}{where}: distance {self.value:.6g} < {self.bound:g}"
        if self.detail:
            return f"{self.kind}: {who}{where}: {self.detail}"
        if self.kind == "communication" and self.value is not None and self.bound is not None:
            return f"communication: {who}{where}: distance {self.value:.6g} > {self.bound:g}"
        measured = ""
        if self.value is not None:
            measured = f": {self.value:.10g}"
            if self.bound is not None:
                measured += f" (bound {self.bound:.10g})"
        return f"{self.kind}: {who}{where}{measured}"


@dataclass(frozen=True)
class PlanCheck:
    """What :func:`dpcopt.validate.validate_plan` found.

    Parameters
    ----------
    violations : tuple of Violation
        Empty for a valid plan.
    horizon : int or None
        The horizon ``tau`` the paths were checked against (None if there was
        nothing to infer it from).
    cost : float or None
        The plan's cost by the scenario's rule; None when the paths are
        unusable (an agent missing, a malformed cell or a wrong length).
    cost_distance, cost_time : float or None
        The cost under each rule; ``cost_time`` is also None when an agent does
        not end at its goal.

    Examples
    --------
    >>> check = PlanCheck(violations=(), horizon=2, cost=2.0, cost_distance=2.0, cost_time=2.0)
    >>> check.valid, check.to_dict()["violations"]
    (True, [])
    """

    violations: tuple[Violation, ...]
    horizon: int | None
    cost: float | None
    cost_distance: float | None
    cost_time: float | None

    def __post_init__(self) -> None:
        violations = tuple(self.violations)
        for v in violations:
            if not isinstance(v, Violation):
                raise TypeError(f"PlanCheck.violations: expected Violation objects, got {v!r}")
        object.__setattr__(self, "violations", violations)
        for what in ("cost", "cost_distance", "cost_time"):
            object.__setattr__(self, what, _optional_float(getattr(self, what), what))

    @property
    def valid(self) -> bool:
        """True when no rule is broken."""
        return not self.violations

    def of_kind(self, kind: str) -> tuple[Violation, ...]:
        """The violations of one kind (``kind`` must be one of :data:`KINDS`).

        Parameters
        ----------
        kind : str
            One of :data:`KINDS`.

        Returns
        -------
        tuple of Violation
            In the check's order; empty when there are none of that kind.

        Raises
        ------
        ValueError
            If ``kind`` is not one of :data:`KINDS`.

        Examples
        --------
        >>> check = PlanCheck((Violation("goal", ("a",), 2, 1.0, 0.0),), 2, None, None, None)
        >>> len(check.of_kind("goal")), check.of_kind("swap")
        (1, ())
        """
        if kind not in KINDS:
            raise ValueError(f"expected one of {', '.join(KINDS)}, got {kind!r}")
        return tuple(v for v in self.violations if v.kind == kind)

    def kinds(self) -> set[str]:
        """The set of kinds present.

        Returns
        -------
        set of str
            Empty for a valid plan.

        Examples
        --------
        >>> PlanCheck((Violation("goal", ("a",), 2, 1.0, 0.0),), 2, None, None, None).kinds()
        {'goal'}
        """
        return {v.kind for v in self.violations}

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready summary: valid, horizon, the three costs and the violations.

        Returns
        -------
        dict
            Keys ``valid``, ``horizon``, ``cost``, ``cost_distance``,
            ``cost_time`` and ``violations`` (a list of :meth:`Violation.to_dict`).

        Examples
        --------
        >>> check = PlanCheck((Violation("goal", ("a",), 2, 1.0, 0.0),), 2, None, 3.0, None)
        >>> d = check.to_dict()
        >>> d["valid"], d["cost_distance"], d["violations"][0]["kind"]
        (False, 3.0, 'goal')
        """
        return {
            "valid": self.valid,
            "horizon": self.horizon,
            "cost": self.cost,
            "cost_distance": self.cost_distance,
            "cost_time": self.cost_time,
            "violations": [v.to_dict() for v in self.violations],
        }


def sorted_violations(violations: Iterable[Violation]) -> tuple[Violation, ...]:
    """Stable order: by kind (as in :data:`KINDS`); within a kind, as found."""
    groups: dict[str, list[Violation]] = {k: [] for k in KINDS}
    for v in violations:
        groups[v.kind].append(v)
    return tuple(v for k in KINDS for v in groups[k])
