"""Readable text for a :class:`~dpcopt.result.Result`: what ``dpcopt solve`` prints."""

from __future__ import annotations

import numpy as np

from dpcopt.result import Result
from dpcopt.scenario import Scenario

__all__ = ["summarize", "agent_table"]


def _fmt(x: float | None, spec: str = ".4f") -> str:
    return "-" if x is None else format(x, spec)


def agent_table(scenario: Scenario, result: Result) -> list[tuple[str, float, int]]:
    """Per agent: name, distance travelled, step of its last arrival at the goal.

    Parameters
    ----------
    scenario : Scenario
        Gives the agents (in order) and their goals.
    result : Result
        A solve result; its ``paths`` map each agent name to its cells.

    Returns
    -------
    list of (str, float, int)
        One row per agent: name, the Euclidean length of its grid path (in cells,
        whatever the cost rule), and the first step from which it stays at its goal
        (0 if it starts there). Empty when the result has no plan.

    Examples
    --------
    >>> from dpcopt import solve
    >>> from dpcopt.scenario import Agent, GridMap, Scenario
    >>> s = Scenario(grid=GridMap.empty(3, 1), agents=(Agent("a", (0, 0), (2, 0)),), horizon=4)
    >>> agent_table(s, solve(s, method="independent"))
    [('a', 2.0, 2)]
    """
    rows = []
    if result.paths is None:
        return rows
    for a in scenario.agents:
        p = np.asarray(result.paths[a.name], dtype=float)
        length = float(np.hypot(*np.diff(p, axis=0).T).sum()) if len(p) > 1 else 0.0
        away = np.flatnonzero((p != np.asarray(a.goal)).any(axis=1))
        arrival = int(away[-1] + 1) if len(away) else 0
        rows.append((a.name, length, arrival))
    return rows


def summarize(scenario: Scenario, result: Result) -> str:
    """A few lines: status, cost, bound, gap, time, horizon, per-agent lengths.

    Parameters
    ----------
    scenario : Scenario
        The scenario solved (its name, grid size, moves and cost rule head the text).
    result : Result
        What the method returned. A message, a continuous trajectory's length,
        up to ten violations and the :func:`agent_table` are added when present.

    Returns
    -------
    str
        Newline-separated lines, without a trailing newline.

    Examples
    --------
    >>> from dpcopt import solve
    >>> from dpcopt.scenario import Agent, GridMap, Scenario
    >>> s = Scenario(grid=GridMap.empty(3, 1), agents=(Agent("a", (0, 0), (2, 0)),), horizon=2)
    >>> print(summarize(s, solve(s, method="independent")).splitlines()[1])
    status    optimal
    """
    g = scenario.grid
    head = scenario.name or (scenario.source or "scenario")
    lines = [
        f"scenario  {head} ({scenario.num_agents} agent{'s' if scenario.num_agents != 1 else ''}, "
        f"{g.width}x{g.height}, "
        f"moves {scenario.moves}, cost {scenario.cost})",
        f"status    {result.status}",
        f"method    {result.method}",
        f"cost      {_fmt(result.cost)}",
        f"bound     {_fmt(result.lower_bound)}"
        + (
            f" ({result.bound_source})"
            if result.bound_source and result.lower_bound is not None
            else ""
        ),
        f"gap       {'-' if result.gap is None else f'{100 * result.gap:.2f} %'}",
        f"horizon   {result.horizon}",
        f"time      {result.solve_time:.3f} s",
    ]
    if result.message:
        lines.append(f"message   {result.message}")
    if result.trajectory is not None and result.trajectory_cost is not None:
        # the grid plan's length, not its cost: under the time rule the two differ
        grid = sum(length for _, length, _ in agent_table(scenario, result))
        smooth = result.trajectory_cost
        bound = result.trajectory_lower_bound
        lines.append(
            f"trajectory length {smooth:.3f} (grid plan {grid:.3f}, "
            f"{100 * (grid - smooth) / grid if grid else 0:.1f} % shorter"
            + (f"; bound {bound:.3f})" if bound is not None else ")")
        )
    if result.violations:
        lines.append(f"violations ({len(result.violations)}):")
        lines += [f"  {v}" for v in result.violations[:10]]
        if len(result.violations) > 10:
            lines.append(f"  ... and {len(result.violations) - 10} more (see --json)")
    rows = agent_table(scenario, result)
    if rows:
        width = max(5, *(len(r[0]) for r in rows))
        lines.append(f"{'agent':<{width}}  {'length':>8}  {'arrival':>7}")
        lines += [f"{n:<{width}}  {length:8.3f}  {arr:7d}" for n, length, arr in rows]
    return "\n".join(lines)
