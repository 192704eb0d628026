"""Numerical kernels of the validator: each rule of SCENARIO.md over whole arrays.

Pure functions, no I/O. Every kernel works on all agents, pairs and steps at
once with numpy (plans of 50 agents x 70 steps are checked on every solve), and
reports every violation: one per agent per step, or one per pair per step.
"""

from __future__ import annotations

import numpy as np

from dpcopt.geometry import closest_approach, closest_approach_sq
from dpcopt.scenario import Scenario
from dpcopt.validate.violations import ALONG_MOTION, Violation

__all__ = [
    "TOL",
    "cell_violations",
    "separation_violations",
    "communication_violations",
    "communication_limits",
    "distance_cost",
    "time_cost",
    "motion_min_distance",
]

TOL = 1e-9
"""Tolerance of the distance rules (SCENARIO.md)."""

# Bounds memory: pairs x steps handled per chunk by the pairwise kernels.
_CHUNK = 1 << 18


_V = Violation._trusted


def _xy(c: np.ndarray) -> tuple[int, int]:
    return int(c[0]), int(c[1])


def cell_violations(
    scenario: Scenario, names: list[str], cells: list[np.ndarray]
) -> list[Violation]:
    """Rules 1-2 for each agent on its own: start, goal, free cells, legal moves, corners.

    ``cells[i]`` is the ``(n_i, 2)`` path of agent ``names[i]``; lengths may
    differ (a wrong length is reported elsewhere, the other rules still apply).
    ``start``/``goal`` violations measure the distance to the required cell.

    Parameters
    ----------
    scenario : Scenario
        The map, moves and each agent's start and goal.
    names : list of str
        Agents of the scenario (any subset, any order).
    cells : list of (n_i, 2) int arrays
        ``cells[i]``: the cells ``(x, y)`` of agent ``names[i]`` per step.

    Returns
    -------
    list of Violation
        ``start``, ``goal``, ``off_map``, ``blocked``, ``move`` and ``corner``
        violations (grouped by kind in that order, by agent and step within a
        kind); empty paths are skipped.

    Examples
    --------
    >>> from dpcopt.scenario import Agent, GridMap, Scenario
    >>> s = Scenario(grid=GridMap.from_rows(["...", ".@."]), agents=(Agent("a", (0, 0), (2, 0)),),
    ...     moves=4)
    >>> [str(v) for v in cell_violations(s, ["a"], [np.array([[0, 0], [1, 1], [2, 1]])])]
    ['goal: a at t=2: at (2, 1), expected its goal (2, 0)', 'blocked: a at t=1: cell (1, 1) is blocked', 'move: a at t=0: (0, 0) -> (1, 1) is not a wait or a 4-neighbour move']
    """
    index = {a.name: k for k, a in enumerate(scenario.agents)}
    free = scenario.grid.free
    height, width = free.shape
    lens = np.array([len(c) for c in cells], dtype=np.int64)
    out: list[Violation] = []
    if lens.sum() == 0:
        return out
    flat = np.concatenate([c for c in cells if len(c)]).astype(np.int64)
    owner = np.repeat(np.arange(len(cells)), lens)
    offsets = np.concatenate([[0], np.cumsum(lens)])
    step = np.arange(len(flat)) - offsets[owner]

    has = np.nonzero(lens > 0)[0]
    rows = np.array([index[names[i]] for i in has], dtype=np.int64)
    for kind, at, want in (
        ("start", offsets[has], scenario.starts[rows]),
        ("goal", offsets[has + 1] - 1, scenario.goals[rows]),
    ):
        gap = np.hypot(*(flat[at] - want).T.astype(float))
        for i in np.nonzero(gap > 0)[0].tolist():
            detail = f"at {_xy(flat[at[i]])}, expected its {kind} {_xy(want[i])}"
            t = int(step[at[i]])
            out.append(_V(kind, (names[has[i]],), t, float(gap[i]), 0.0, detail))

    x, y = flat[:, 0], flat[:, 1]
    inside = (x >= 0) & (x < width) & (y >= 0) & (y < height)
    for i in np.nonzero(~inside)[0].tolist():
        detail = f"cell {_xy(flat[i])} is off the {width}x{height} map"
        out.append(_V("off_map", (names[owner[i]],), int(step[i]), None, None, detail))
    blocked = inside & ~free[np.clip(y, 0, height - 1), np.clip(x, 0, width - 1)]
    for i in np.nonzero(blocked)[0].tolist():
        detail = f"cell {_xy(flat[i])} is blocked"
        out.append(_V("blocked", (names[owner[i]],), int(step[i]), None, None, detail))

    same = owner[:-1] == owner[1:]  # consecutive cells of one agent are its moves
    delta = flat[1:] - flat[:-1]
    adx, ady = np.abs(delta[:, 0]), np.abs(delta[:, 1])
    legal = np.maximum(adx, ady) <= 1
    if scenario.moves == 4:
        legal &= adx + ady <= 1
    longest = 1.0 if scenario.moves == 4 else float(np.sqrt(2.0))
    for i in np.nonzero(same & ~legal)[0].tolist():
        length = float(np.hypot(delta[i, 0], delta[i, 1]))
        move = f"{_xy(flat[i])} -> {_xy(flat[i + 1])}"
        detail = f"{move} is not a wait or a {scenario.moves}-neighbour move"
        out.append(_V("move", (names[owner[i]],), int(step[i]), length, longest, detail))

    if scenario.moves == 8:
        both_inside = inside[:-1] & inside[1:]
        diagonal = same & both_inside & (adx == 1) & (ady == 1)
        # The two orthogonal neighbours lie inside the map whenever both ends do.
        ax, ay = x[:-1] + delta[:, 0], y[:-1]
        bx, by = x[:-1], y[:-1] + delta[:, 1]
        a_blocked = np.zeros(len(delta), dtype=bool)
        b_blocked = np.zeros(len(delta), dtype=bool)
        d = np.nonzero(diagonal)[0]
        a_blocked[d] = ~free[ay[d], ax[d]]
        b_blocked[d] = ~free[by[d], bx[d]]
        for i in np.nonzero(diagonal & (a_blocked | b_blocked))[0].tolist():
            both = (((ax[i], ay[i]), a_blocked[i]), ((bx[i], by[i]), b_blocked[i]))
            shown = " and ".join(str((int(cx), int(cy))) for (cx, cy), hit in both if hit)
            detail = f"{_xy(flat[i])} -> {_xy(flat[i + 1])} cuts the blocked corner {shown}"
            out.append(_V("corner", (names[owner[i]],), int(step[i]), None, None, detail))
    return out


# The closest approach along motion has one kernel, in the model layer (shared with the
# continuous validator and DPC); the test oracle keeps an independent copy.
motion_min_distance = closest_approach
_motion_min_sq = closest_approach_sq


def separation_violations(
    scenario: Scenario, names: list[str], paths: np.ndarray
) -> list[Violation]:
    """Rule 3 over every pair: ``paths`` is ``(K, T+1, 2)`` for ``names`` (all one length).

    ``motion``: one ``separation`` violation per pair and motion step ``t``
    (``t -> t+1``) whose closest approach is below ``r``; with a horizon of 0,
    the single step itself. ``steps``: one ``separation`` per pair and step
    closer than ``r``, one ``swap`` per pair and step ``t`` where they trade cells.

    Parameters
    ----------
    scenario : Scenario
        Supplies ``separation`` (``r``) and ``separation_check``.
    names : list of str
        The agents of ``paths``, in order.
    paths : (K, T+1, 2) int array
        Cells ``(x, y)`` per agent and step.

    Returns
    -------
    list of Violation
        ``separation`` violations by step then pair (``value`` the distance or
        closest approach, ``bound`` ``r``), then ``swap`` violations; empty when
        ``r`` is 0 (within :data:`TOL`) or there are fewer than two agents.

    Examples
    --------
    >>> from dpcopt.scenario import Agent, GridMap, Scenario
    >>> s = Scenario(grid=GridMap.empty(2, 1), agents=(Agent("a", (0, 0), (1, 0)),
    ...     Agent("b", (1, 0), (0, 0))), separation=1.0, separation_check="steps")
    >>> [str(v) for v in separation_violations(s, ["a", "b"], np.array([[[0, 0], [1, 0]], [[1, 0], [0, 0]]]))]
    ['swap: a, b at t=0: swap cells (0, 0) <-> (1, 0) between t=0 and t=1']
    """
    r = scenario.separation
    k, n = paths.shape[0], paths.shape[1]
    if r <= TOL or k < 2 or n == 0:  # within tolerance of 0: nothing can be closer
        return []
    first, second = np.triu_indices(k, 1)
    motion = scenario.separation_check == "motion" and n > 1
    found_sep: list[tuple[np.ndarray, np.ndarray, np.ndarray]] = []
    found_swap: list[tuple[np.ndarray, np.ndarray]] = []
    # x and y as separate (K, n) planes: cheaper than a trailing axis of 2
    xs, ys = paths[..., 0], paths[..., 1]
    xf, yf = xs.astype(float), ys.astype(float)
    limit_sq = (r - TOL) ** 2
    per_chunk = max(1, _CHUNK // n)
    for lo in range(0, len(first), per_chunk):
        a, b = first[lo : lo + per_chunk], second[lo : lo + per_chunk]
        dx, dy = xf[a] - xf[b], yf[a] - yf[b]  # (pairs, n)
        if motion:
            dist_sq = _motion_min_sq(dx[:, :-1], dy[:, :-1], dx[:, 1:], dy[:, 1:])
        else:
            dist_sq = dx * dx + dy * dy
        p, t = np.nonzero(dist_sq < limit_sq)
        found_sep.append((p + lo, t, np.sqrt(dist_sq[p, t])))
        if not motion and n > 1:
            xa, xb, ya, yb = xs[a], xs[b], ys[a], ys[b]
            traded = (xa[:, :-1] == xb[:, 1:]) & (ya[:, :-1] == yb[:, 1:])
            traded &= (xb[:, :-1] == xa[:, 1:]) & (yb[:, :-1] == ya[:, 1:])
            # not two agents idling on one cell (that is a shared cell, found above)
            traded &= (xa[:, :-1] != xb[:, :-1]) | (ya[:, :-1] != yb[:, :-1])
            p, t = np.nonzero(traded)
            found_swap.append((p + lo, t))
    pair, t, dist = (np.concatenate(x) for x in zip(*found_sep, strict=True))
    order = np.lexsort((pair, t))
    # Separation and communication violations can number tens of thousands in a plan
    # that ignores the others: no per-violation detail text, __str__ derives it.
    pairs = list(
        zip([names[i] for i in first.tolist()], [names[i] for i in second.tolist()], strict=True)
    )
    how = ALONG_MOTION if motion else ""
    out = [
        _V("separation", pairs[p], s, d, r, how)
        for p, s, d in zip(
            pair[order].tolist(), t[order].tolist(), dist[order].tolist(), strict=True
        )
    ]
    if found_swap:
        pair, t = (np.concatenate(x) for x in zip(*found_swap, strict=True))
        order = np.lexsort((pair, t))
        for p, s in zip(pair[order].tolist(), t[order].tolist(), strict=True):
            ka, kb = first[p], second[p]
            detail = (
                f"swap cells {_xy(paths[ka, s])} <-> {_xy(paths[kb, s])}"
                f" between t={s} and t={s + 1}"
            )
            out.append(_V("swap", (names[ka], names[kb]), s, None, None, detail))
    return out


def communication_limits(scenario: Scenario, horizon: int) -> np.ndarray:
    """``(horizon + 1, K, K)`` pi_kl(t) from the scenario's windows; ``inf`` where unconstrained.

    Re-derived from the contract, not shared with the planners: a window is
    active on steps ``first..last`` inclusive, ``last = None`` means to the
    horizon, and the last window of a schedule stays active past its end when
    the plan's horizon runs beyond it.

    Parameters
    ----------
    scenario : Scenario
        Supplies the agents and communication windows.
    horizon : int
        ``tau``: the limits cover steps ``0..horizon``.

    Returns
    -------
    (horizon + 1, K, K) float array
        ``limits[t, k, l]``: the distance ``pi`` agents ``k`` and ``l`` must keep
        within at step ``t`` (symmetric), ``inf`` where no window applies.

    Examples
    --------
    >>> from dpcopt.scenario import Agent, CommunicationWindow, GridMap, Scenario
    >>> s = Scenario(grid=GridMap.empty(3, 1), agents=(Agent("a", (0, 0), (0, 0)),
    ...     Agent("b", (2, 0), (2, 0))), communication=(CommunicationWindow(0, 0, ((0, 1),), 2.0),
    ...     CommunicationWindow(1, 1, (), 2.0)), horizon=1)
    >>> communication_limits(s, 2)[:, 0, 1].tolist()
    [2.0, inf, inf]
    """
    k = scenario.num_agents
    limits = np.full((horizon + 1, k, k), np.inf)
    windows = scenario.communication
    for i, w in enumerate(windows):
        if w.first > horizon or not w.pairs:
            continue
        last = horizon if (w.last is None or i == len(windows) - 1) else min(w.last, horizon)
        a = np.array([p[0] for p in w.pairs])
        b = np.array([p[1] for p in w.pairs])
        limits[w.first : last + 1, a, b] = w.distance
        limits[w.first : last + 1, b, a] = w.distance
    return limits


def communication_violations(
    names: list[str], paths: np.ndarray, limits: np.ndarray
) -> list[Violation]:
    """Rule 4: one violation per active pair and step farther apart than pi(t) + TOL.

    ``limits`` is ``(T+1, K, K)`` for the agents of ``paths`` (``(K, T+1, 2)``).

    Parameters
    ----------
    names : list of str
        The agents of ``paths``, in order.
    paths : (K, T+1, 2) int array
        Cells ``(x, y)`` per agent and step.
    limits : (T+1, K, K) float array
        ``pi_kl(t)``, ``inf`` where unconstrained (:func:`communication_limits`);
        only the upper triangle ``k < l`` is read.

    Returns
    -------
    list of Violation
        ``communication`` violations by step then pair, ``value`` the distance
        and ``bound`` ``pi``.

    Examples
    --------
    >>> limits = np.full((2, 2, 2), 1.5)
    >>> paths = np.array([[[0, 0], [0, 0]], [[1, 0], [2, 0]]])
    >>> [str(v) for v in communication_violations(["a", "b"], paths, limits)]
    ['communication: a, b at t=1: distance 2 > 1.5']
    """
    first, second = np.triu_indices(paths.shape[0], 1)
    bound = limits[:, first, second]  # (T+1, pairs)
    active = np.nonzero(np.isfinite(bound).any(axis=0))[0]
    if len(active) == 0:
        return []
    first, second, bound = first[active], second[active], bound[:, active]
    xf, yf = paths[..., 0].T.astype(float), paths[..., 1].T.astype(float)  # (T+1, K)
    dx, dy = xf[:, first] - xf[:, second], yf[:, first] - yf[:, second]  # (T+1, pairs)
    dist = np.sqrt(dx * dx + dy * dy)
    t, p = np.nonzero(dist > bound + TOL)  # inf bounds never trip
    return [
        _V("communication", (names[ka], names[kb]), s, d, pi)
        for s, ka, kb, d, pi in zip(
            t.tolist(),
            first[p].tolist(),
            second[p].tolist(),
            dist[t, p].tolist(),
            bound[t, p].tolist(),
            strict=True,
        )
    ]


def distance_cost(cells: list[np.ndarray]) -> float:
    """Sum over agents of the Euclidean length travelled (waiting is free).

    Parameters
    ----------
    cells : list of (n_i, 2) int arrays
        Each agent's cells per step (lengths may differ).

    Returns
    -------
    float
        In cells; 0.0 when no path has two cells.

    Examples
    --------
    >>> distance_cost([np.array([[0, 0], [1, 1], [1, 1]]), np.array([[3, 0], [3, 1]])])
    2.414213562373095
    """
    moving = [c for c in cells if len(c) > 1]
    if not moving:
        return 0.0
    flat = np.concatenate(moving).astype(float)
    step = np.diff(flat, axis=0)
    inside = np.ones(len(step), dtype=bool)
    inside[np.cumsum([len(c) for c in moving])[:-1] - 1] = (
        False  # no step from one agent to the next
    )
    return float(np.sum(np.hypot(step[inside, 0], step[inside, 1])))


def time_cost(cells: list[np.ndarray], goals: np.ndarray) -> float | None:
    """MAPF sum of costs: per agent the smallest T with p(t) = goal for all t >= T.

    None when some agent's path does not end at its goal (or is empty).

    Parameters
    ----------
    cells : list of (n_i, 2) int arrays
        Each agent's cells per step (lengths may differ); at least one agent.
    goals : (K, 2) int array
        Agent ``k``'s goal ``goals[k]``.

    Returns
    -------
    float or None
        Steps, summed over agents; an agent that never leaves its goal pays 0.

    Examples
    --------
    >>> goals = np.array([[1, 0], [2, 0]])
    >>> time_cost([np.array([[1, 0], [0, 0], [1, 0]]), np.array([[2, 0], [2, 0], [2, 0]])], goals)
    2.0
    >>> time_cost([np.array([[0, 0]]), np.array([[2, 0]])], goals) is None
    True
    """
    if any(len(c) == 0 for c in cells):
        return None
    lens = [len(c) for c in cells]
    flat = np.concatenate(cells)
    owner = np.repeat(np.arange(len(cells)), lens)
    away = np.any(flat != goals[owner], axis=1)
    ends = np.cumsum(lens) - 1
    if np.any(away[ends]):
        return None
    # the last step away from the goal, + 1; agents never away pay 0
    step = np.arange(len(flat)) - np.repeat(ends - np.array(lens) + 1, lens)
    paid = np.zeros(len(cells), dtype=np.int64)
    np.maximum.at(paid, owner[away], step[away] + 1)
    return float(paid.sum())
