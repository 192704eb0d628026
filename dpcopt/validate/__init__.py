"""The independent plan validator: the test oracle of every planner.

Written from ``shared/spec/SCENARIO.md`` ("What a valid plan is") alone: it
shares no code with the planners or with :mod:`dpcopt.graph`, and checks
moves, corners, separation and communication directly from the map and the
contract. Every broken rule is reported as a typed :class:`Violation`.

Examples
--------
>>> from dpcopt.scenario import Agent, GridMap, Scenario
>>> s = Scenario(grid=GridMap.empty(3, 2), agents=(Agent("a", (0, 0), (2, 0)),
...     Agent("b", (2, 0), (0, 0))), separation=1.0, horizon=2)
>>> check = validate_plan(s, {"a": [[0, 0], [1, 0], [2, 0]], "b": [[2, 0], [1, 0], [0, 0]]})
>>> # head-on: they meet mid-way through motion steps 0 -> 1 and 1 -> 2
>>> check.valid, check.cost_distance, check.horizon
(False, 4.0, 2)
>>> for v in check.violations:
...     print(v)
separation: a, b between t=0 and t=1: closest 0 < 1
separation: a, b between t=1 and t=2: closest 0 < 1
"""

from __future__ import annotations

from collections import Counter
from typing import Any

import numpy as np

from dpcopt.scenario import Scenario
from dpcopt.validate.checks import (
    cell_violations,
    communication_limits,
    communication_violations,
    distance_cost,
    separation_violations,
    time_cost,
)
from dpcopt.validate.plan_cells import parse_paths
from dpcopt.validate.violations import KINDS, PlanCheck, Violation, sorted_violations

__all__ = ["KINDS", "Violation", "PlanCheck", "validate_plan", "plan_cost"]

COST_RULES = ("distance", "time")


def validate_plan(scenario: Scenario, paths: Any, *, horizon: int | None = None) -> PlanCheck:
    """Check a plan against every rule of the contract and compute its cost.

    Parameters
    ----------
    scenario : Scenario
        The problem the plan claims to solve.
    paths : mapping or array_like
        ``name -> sequence of [x, y]``, or an int array ``(K, T+1, 2)`` (or a
        list of paths) in agent order. Malformed paths are violations, not errors.
    horizon : int, optional
        The plan's stated ``tau``. None: the scenario's horizon, else the most
        common path length minus one. A stated horizon that differs from the
        scenario's is a ``length`` violation (agents ``()``), and the paths are
        then checked against the scenario's.

    Returns
    -------
    PlanCheck
        Every violation (one per agent per step, or per pair per step), in the
        order of :data:`KINDS`, and the plan's cost under both rules.

    Notes
    -----
    An agent whose path is malformed is reported cell by cell and not checked
    further; one with a wrong length is checked on its own (start, goal at its
    last cell, cells, moves) but left out of the pairwise rules, which need
    paths aligned in time.

    Raises
    ------
    TypeError
        If ``scenario`` is not a :class:`Scenario` or ``horizon`` is not an
        integer.
    ValueError
        If ``horizon`` is negative.

    Examples
    --------
    >>> from dpcopt.scenario import Agent, GridMap, Scenario
    >>> s = Scenario(grid=GridMap.from_rows(["..", ".@"]), agents=(Agent("a", (0, 1), (1, 0)),))
    >>> check = validate_plan(s, {"a": [[0, 1], [1, 0]]})
    >>> check.valid, [str(v) for v in check.violations]
    (False, ['corner: a at t=0: (0, 1) -> (1, 0) cuts the blocked corner (1, 1)'])
    >>> validate_plan(s, {"a": [[0, 1], [0, 0], [1, 0]]}).cost
    2.0
    """
    if not isinstance(scenario, Scenario):
        raise TypeError(f"scenario: expected a Scenario, got {type(scenario).__name__}")
    if horizon is not None:
        horizon = _check_horizon(horizon)
    cells, found = parse_paths(scenario, paths)
    names = list(scenario.agent_names)

    tau = scenario.horizon
    if tau is not None and horizon is not None and horizon != tau:
        detail = f"plan horizon {horizon}, scenario horizon {tau}"
        found.append(Violation("length", (), None, horizon, tau, detail=detail))
    if tau is None:
        tau = horizon if horizon is not None else _common_horizon(cells)

    usable = [k for k, c in enumerate(cells) if c is not None]
    aligned = []
    for k in usable:
        n = len(cells[k])
        if tau is not None and n != tau + 1:
            detail = f"{n} cells, expected {tau + 1} (horizon {tau})"
            found.append(Violation("length", (names[k],), None, n, tau + 1, detail=detail))
        else:
            aligned.append(k)
    found.extend(cell_violations(scenario, [names[k] for k in usable], [cells[k] for k in usable]))

    if tau is not None and aligned:
        sub = [names[k] for k in aligned]
        stacked = np.stack([cells[k] for k in aligned])
        found.extend(separation_violations(scenario, sub, stacked))
        if scenario.communication:
            limits = communication_limits(scenario, tau)
            if len(aligned) < len(names):
                limits = limits[:, aligned][:, :, aligned]
            found.extend(communication_violations(sub, stacked, limits))

    cost_d = cost_t = None
    if tau is not None and len(aligned) == len(names):
        cost_d = distance_cost(cells)
        cost_t = time_cost(cells, scenario.goals)
    cost = cost_d if scenario.cost == "distance" else cost_t
    return PlanCheck(
        violations=sorted_violations(found),
        horizon=tau,
        cost=cost,
        cost_distance=cost_d,
        cost_time=cost_t,
    )


def plan_cost(scenario: Scenario, paths: Any, rule: str | None = None) -> float:
    """The cost of ``paths`` by ``rule`` (default: the scenario's), from the paths alone.

    ``distance``: sum over agents of the Euclidean length travelled (a diagonal
    step costs sqrt(2), waiting is free). ``time``: sum over agents of the
    smallest T with p(t) = goal for all t >= T (waits at the goal before a later
    departure count).

    Parameters
    ----------
    scenario : Scenario
        The problem (its agents, goals and default rule).
    paths : mapping or array_like
        As for :func:`validate_plan`; no rule of the contract is checked, and
        unknown agents are ignored.
    rule : {"distance", "time"} or None
        The cost rule; ``None``: ``scenario.cost``.

    Returns
    -------
    float
        Cells travelled (``distance``) or steps (``time``), summed over agents.

    Raises
    ------
    TypeError
        If ``scenario`` is not a :class:`Scenario`.
    ValueError
        An unknown rule, an agent missing or malformed, or (``time``) a path
        that does not end at its goal.

    Examples
    --------
    >>> from dpcopt.scenario import Agent, GridMap, Scenario
    >>> s = Scenario(grid=GridMap.empty(3, 3), agents=(Agent("a", (0, 0), (2, 2)),))
    >>> p = {"a": [[0, 0], [1, 1], [2, 2]]}
    >>> round(plan_cost(s, p), 12), plan_cost(s, p, "time")
    (2.828427124746, 2.0)
    """
    if not isinstance(scenario, Scenario):
        raise TypeError(f"scenario: expected a Scenario, got {type(scenario).__name__}")
    rule = scenario.cost if rule is None else rule
    if rule not in COST_RULES:
        raise ValueError(f"rule: expected one of {', '.join(COST_RULES)}, got {rule!r}")
    cells, found = parse_paths(scenario, paths)
    broken = [v for v in found if v.kind != "unknown_agent"]
    if broken:
        raise ValueError(f"paths: cannot compute a cost: {broken[0]}")
    if rule == "distance":
        return distance_cost(cells)
    total = time_cost(cells, scenario.goals)
    if total is None:
        late = [
            a.name
            for a, c in zip(scenario.agents, cells, strict=True)
            if len(c) == 0 or tuple(c[-1]) != a.goal
        ]
        raise ValueError(f"paths: time cost undefined, agent {late[0]!r} does not end at its goal")
    return total


def _check_horizon(horizon: Any) -> int:
    if isinstance(horizon, bool) or not isinstance(horizon, (int, np.integer)):
        raise TypeError(f"horizon: expected an integer or None, got {horizon!r}")
    if horizon < 0:
        raise ValueError(f"horizon: expected >= 0, got {horizon}")
    return int(horizon)


def _common_horizon(cells: list[np.ndarray | None]) -> int | None:
    """The most common path length minus one (ties: the longest); None without paths."""
    counts = Counter(len(c) for c in cells if c is not None and len(c) > 0)
    if not counts:
        return None
    n = max(counts, key=lambda length: (counts[length], length))
    return n - 1
