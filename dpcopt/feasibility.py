"""Cheap proofs of infeasibility, run before any method builds anything.

:func:`quick_infeasibility` looks only at the endpoints, the map's connected
components and, when the horizon is fixed, each agent's distance to its goal.
Each test is a necessary condition of the contract (SCENARIO.md "What a valid
plan is"), so a reason it returns proves that no valid plan exists; ``None``
proves nothing. The front door (:func:`dpcopt.solve`) calls it for every
method, so that two starts 999 cells apart with a communication distance of 5
are ``infeasible`` at once instead of after building 1000x1000 graphs.
"""

from __future__ import annotations

import math

import numpy as np

from dpcopt.deadline import Deadline
from dpcopt.graph import agent_moves, default_horizon, time_expanded_graphs
from dpcopt.memory import check_limit, check_memory
from dpcopt.scenario import Scenario

__all__ = [
    "quick_infeasibility",
    "endpoint_infeasibility",
    "reach_infeasibility",
    "step_length_bound",
    "preflight",
]

TOLERANCE = 1e-9  # the contract's tolerance on distances


def step_length_bound(moves: int) -> float:
    """The farthest one agent moves in one step (Euclidean): 1, or sqrt(2) with diagonals.

    Parameters
    ----------
    moves : {4, 8}
        The neighbourhood; any value but 8 reads as 4.

    Returns
    -------
    float
        In cells.

    Examples
    --------
    >>> step_length_bound(4), round(step_length_bound(8), 4)
    (1.0, 1.4142)
    """
    return math.sqrt(2.0) if moves == 8 else 1.0


def quick_infeasibility(scenario: Scenario, horizon: int | None = None) -> str | None:
    """Why no valid plan exists, in words, or ``None`` when these cheap tests find nothing.

    Parameters
    ----------
    scenario : Scenario
    horizon : int, optional
        The horizon the method will plan for. ``None`` (the method chooses, and
        may extend it) skips the tests that depend on it.

    Returns
    -------
    str or None
        The first reason found, in the order: separation at the starts and
        goals, communication at the steps each window opens and closes (agents
        move at most 1, or sqrt(2) with diagonals, per step), a goal in another
        connected part of the map, a horizon below an agent's fewest moves.

    Examples
    --------
    >>> from dpcopt.scenario import Agent, CommunicationWindow, GridMap, Scenario
    >>> s = Scenario(grid=GridMap.empty(1000, 1), agents=(Agent("a", (0, 0), (0, 0)),
    ...     Agent("b", (999, 0), (999, 0))), communication=(CommunicationWindow(0, None, ((0, 1),), 5.0),))
    >>> quick_infeasibility(s)
    "the starts of 'a' and 'b' are 999 apart at step 0, beyond the communication distance 5"
    >>> quick_infeasibility(Scenario(grid=GridMap.empty(9, 1), agents=(Agent("a", (0, 0), (8, 0)),)), 5)
    "horizon 5 is too short: agent 'a' needs at least 8 steps"
    """
    tau = scenario.horizon if horizon is None else int(horizon)
    return endpoint_infeasibility(scenario, tau) or reach_infeasibility(scenario, tau)


def endpoint_infeasibility(scenario: Scenario, horizon: int | None = None) -> str | None:
    """The tests of :func:`quick_infeasibility` that read only the endpoints (no search).

    Parameters
    ----------
    scenario : Scenario
        The problem.
    horizon : int or None
        The horizon planned for; ``None`` skips the tests that need it (the
        step-count bound on an open map, and the communication test at the end
        of a scheduled window). Unlike :func:`quick_infeasibility`, ``None``
        does not fall back to ``scenario.horizon``.

    Returns
    -------
    str or None
        The first reason found (separation at the starts and goals,
        communication, a horizon below the Chebyshev / Manhattan distance), or
        ``None``.

    Examples
    --------
    >>> from dpcopt.scenario import Agent, GridMap, Scenario
    >>> s = Scenario(grid=GridMap.empty(3, 1), agents=(Agent("a", (0, 0), (1, 0)),
    ...     Agent("b", (1, 0), (2, 0))), separation=1.5)
    >>> endpoint_infeasibility(s)
    "the starts of 'a' and 'b' are 1 apart (at step 0), closer than r = 1.5"
    """
    return (
        _separation(scenario)
        or _communication(scenario, horizon)
        or _too_short_on_open_map(scenario, horizon)
    )


def reach_infeasibility(
    scenario: Scenario, horizon: int | None = None, *, deadline: Deadline | None = None
) -> str | None:
    """A goal unreachable from its start, or farther than ``horizon`` moves.

    One search per start, the one every method needs for its graphs (cached
    in :mod:`dpcopt.graph`, so the method does not search again).

    Parameters
    ----------
    scenario : Scenario
        The problem.
    horizon : int or None
        The horizon planned for; ``None`` tests reachability only.
    deadline : Deadline or None
        Checked during the searches on large maps.

    Returns
    -------
    str or None
        The reason for the first agent found (unreachable goals before short
        horizons), or ``None``.

    Raises
    ------
    TimeLimitReached
        If ``deadline`` expires during the search.

    Examples
    --------
    >>> from dpcopt.scenario import Agent, GridMap, Scenario
    >>> s = Scenario(grid=GridMap.from_rows([".@."]), agents=(Agent("a", (0, 0), (2, 0)),))
    >>> reach_infeasibility(s)
    "the goal of agent 'a' is unreachable from its start"
    """
    need = agent_moves(scenario, deadline=deadline)
    names = scenario.agent_names
    for k in np.flatnonzero(~np.isfinite(need)):
        return f"the goal of agent {names[k]!r} is unreachable from its start"
    if horizon is not None:
        for k in np.flatnonzero(need > horizon):
            return (
                f"horizon {horizon} is too short: agent {names[k]!r} needs at least"
                f" {int(need[k])} steps"
            )
    return None


def _distances(cells: np.ndarray) -> np.ndarray:
    d = cells[:, None, :] - cells[None, :, :]
    return np.hypot(d[..., 0], d[..., 1])


def _separation(s: Scenario) -> str | None:
    r = s.separation
    if r <= 0 or s.num_agents < 2:
        return None
    names = s.agent_names
    for what, cells, step in (("starts", s.starts, "step 0"), ("goals", s.goals, "the last step")):
        d = _distances(cells)
        close = np.argwhere(np.triu(d < r - TOLERANCE, 1))
        if len(close):
            k, l = close[0]
            return (
                f"the {what} of {names[k]!r} and {names[l]!r} are {d[k, l]:.4g} apart"
                f" (at {step}), closer than r = {r:g}"
            )
    return None


def _communication(s: Scenario, tau: int | None) -> str | None:
    if not s.has_communication:
        return None
    names = s.agent_names
    d_start, d_goal = _distances(s.starts), _distances(s.goals)
    v2 = 2.0 * step_length_bound(s.moves)  # two agents close in at most this per step
    windows = s.communication
    for i, w in enumerate(windows):
        last_window = i == len(windows) - 1
        if tau is not None and w.first > tau:
            continue
        for k, l in w.pairs:
            pi = w.distance
            gap = d_start[k, l] - v2 * w.first
            if gap > pi + TOLERANCE:
                who = f"{names[k]!r} and {names[l]!r}"
                if w.first == 0:
                    return (
                        f"the starts of {who} are {d_start[k, l]:.4g} apart at step 0,"
                        f" beyond the communication distance {pi:g}"
                    )
                return (
                    f"the starts of {who} are {d_start[k, l]:.4g} apart: at {v2:.4g} per step"
                    f" they cannot close to the communication distance {pi:g} by step {w.first}"
                )
            # The last step this window is active: the goals bound the distance there.
            if tau is not None:
                end = tau if (w.last is None or last_window) else min(w.last, tau)
            elif w.last is None:  # an unscheduled window is active at every step
                end = None
            else:
                continue
            steps_left = 0 if end is None else tau - end
            if d_goal[k, l] - v2 * steps_left > pi + TOLERANCE:
                who = f"{names[k]!r} and {names[l]!r}"
                if steps_left == 0:
                    return (
                        f"the goals of {who} are {d_goal[k, l]:.4g} apart at the last step,"
                        f" beyond the communication distance {pi:g}"
                    )
                return (
                    f"the goals of {who} are {d_goal[k, l]:.4g} apart: at {v2:.4g} per step they"
                    f" cannot be within the communication distance {pi:g} at step {end}"
                )
    return None


def _too_short_on_open_map(s: Scenario, tau: int | None) -> str | None:
    if tau is None:
        return None
    d = np.abs(s.goals - s.starts)
    lower = d.max(axis=1) if s.moves == 8 else d.sum(axis=1)  # Chebyshev or Manhattan moves
    names = s.agent_names
    for k in np.flatnonzero(lower > tau):
        return (
            f"horizon {tau} is too short: agent {names[k]!r} needs at least {int(lower[k])} steps"
        )
    return None


def preflight(
    scenario: Scenario,
    method: str,
    *,
    memory_limit: float | None = None,
    deadline: Deadline | None = None,
    infeasibility: bool = True,
) -> str | None:
    """What the front door checks before any method runs.

    Returns the reason of the tests of :func:`quick_infeasibility` (at the
    scenario's horizon when it fixes one; the result is then ``infeasible``), or
    ``None`` (always ``None`` when ``infeasibility`` is False). Before the method
    allocates anything, the memory estimate of
    :func:`dpcopt.memory.check_memory` is checked twice: first at a horizon
    bound read off the endpoints (no search at all, so a hopeless 2000x2000
    solve is refused at once), then at the real horizon.

    Parameters
    ----------
    scenario : Scenario
        The problem.
    method : str
        The method's name (``dpc``, ``milp``, ``lp``, ...), which picks the
        memory model (see :func:`dpcopt.memory.estimate_memory`); for ``milp``
        and ``lp`` the time-expanded graphs are built to count their nodes.
    memory_limit : float or None
        The most memory the solve may need, in GB; ``None``: 4 GB.
    deadline : Deadline or None
        Checked during the searches on large maps.
    infeasibility : bool, default True
        Run the infeasibility tests; False checks memory only.

    Returns
    -------
    str or None
        The reason no valid plan exists, or ``None``. A fixed horizon shorter
        than some agent's fewest moves is such a reason.

    Raises
    ------
    InputError
        The solve would need more than ``memory_limit`` GB (default 4).
    TimeLimitReached
        ``deadline`` ran out while searching a large map (small maps are
        searched in one call that does not check it).

    Examples
    --------
    >>> from dpcopt.scenario import Agent, GridMap, Scenario
    >>> s = Scenario(grid=GridMap.empty(4, 1), agents=(Agent("a", (0, 0), (3, 0)),))
    >>> preflight(s, "dpc") is None
    True
    >>> preflight(Scenario(grid=GridMap.from_rows([".@."]), agents=(Agent("a", (0, 0), (2, 0)),)), "dpc")
    "the goal of agent 'a' is unreachable from its start"
    """
    if memory_limit is not None:
        check_limit(memory_limit)
    fixed = scenario.horizon  # a fixed horizon is part of the problem: check it too
    reason = endpoint_infeasibility(scenario, fixed) if infeasibility else None
    if reason is not None:
        return reason
    if scenario.horizon is not None:
        tau = scenario.horizon
    else:
        d = np.abs(scenario.goals - scenario.starts)
        h0 = int((d.max(axis=1) if scenario.moves == 8 else d.sum(axis=1)).max())
        tau = h0 + max(2, math.ceil(h0 / 4))  # default_horizon's rule, at a lower bound of H0
    check_memory(scenario, method, tau, limit_gb=memory_limit)
    reason = reach_infeasibility(scenario, fixed, deadline=deadline) if infeasibility else None
    if reason is not None:
        return reason
    if scenario.horizon is None:
        tau = default_horizon(scenario, deadline=deadline)
    nodes = None
    if method in ("milp", "lp"):
        nodes = sum(g.num_nodes for g in time_expanded_graphs(scenario, tau, deadline=deadline))
    check_memory(scenario, method, tau, limit_gb=memory_limit, graph_nodes=nodes)
    return None
