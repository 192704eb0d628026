"""The QP relaxation: a proved lower bound on the squared-step energy of any plan.

Every valid grid plan at horizon ``tau`` is a feasible point of this QP, so its
optimum bounds the plans' energy ``E = sum_k sum_t ||p_k(t+1) - p_k(t)||^2``
from below:

- waypoints ``p_k(1..tau-1)`` in the plane, start and goal fixed;
- communication in the *outer* polygon of each disc (it contains the disc);
  pairs at the fixed steps ``0`` and ``tau`` are checked exactly on the disc;
- no obstacles and no separation;
- with ``tighten=True`` (default) two more families that every grid plan
  also satisfies: each waypoint in the bounding box of the cells its agent
  can occupy at that step (the pruned time-expanded graph), and each step
  within one move (``|dx|, |dy| <= 1`` with 8 moves, ``|dx| + |dy| <= 1``
  with 4); with ``tighten=False`` only the map's bounding box.

The reported bound is the Lagrange dual function at OSQP's multipliers, a
valid lower bound whatever OSQP's accuracy (weak duality), and equal to the
optimum at convergence. An infeasible relaxation is claimed only when
OSQP's certificate passes an independent Farkas check.

A bound on the contract cost follows (:func:`cost_bound_from_energy`): a grid
move has length 1 or sqrt 2, so ``|d| >= |d|^2 / sqrt 2`` (``= |d|^2`` with 4
moves) and a plan's distance cost is ``>= E / sqrt 2`` (``>= E`` with 4
moves); its time cost counts at least every move, so it is ``>= E / 2``
(``>= E`` with 4 moves).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from dpcopt.deadline import Deadline, TimeLimitReached
from dpcopt.errors import OptionError
from dpcopt.graph import TimeExpandedGraph, default_horizon, time_expanded_graphs
from dpcopt.scenario import Scenario
from dpcopt.single import infeasibility_reason
from formulations.polygons import polygon_normals
from formulations.qp_problem import (
    Pattern,
    certifies_infeasibility,
    dual_bound,
    full_trajectory,
    osqp_solver,
    osqp_status,
    quadratic_objective,
    solve_quietly,
)

__all__ = ["EnergyBound", "energy_bound", "cost_bound_from_energy", "displacement_bound"]


@dataclass(frozen=True)
class EnergyBound:
    """What the relaxation proved.

    Attributes
    ----------
    status : {"bound", "infeasible", "unknown"}
        ``"bound"``: ``bound`` is a proved lower bound; ``"infeasible"``: proved
        that no valid plan exists at this horizon (``message`` says why);
        ``"unknown"``: nothing proved.
    horizon : int or None
        The horizon ``tau`` the relaxation was posed at; ``None`` when the
        default horizon was not found within the time limit.
    bound : float or None
        The proved lower bound on the squared-step energy (squared cell
        units) of every valid plan; ``None`` unless ``status == "bound"``.
    primal : float or None
        The relaxation's objective at OSQP's point (an approximate optimum, not
        a bound), when OSQP returned a finite point; for ``horizon < 2`` the
        energy of the only candidate, the straight step.
    osqp_status : str or None
        OSQP's status name (``None`` when OSQP was not run).
    iterations : int, default 0
        OSQP's ADMM iterations.
    message : str or None
        Why, in words: the infeasibility, or OSQP's status when it was not
        ``solved``.
    relaxed : (K, tau + 1, 2) float ndarray or None
        The relaxation's minimiser, when OSQP returned one (for ``horizon < 2``
        the fixed waypoints).

    Examples
    --------
    >>> from dpcopt.scenario import Agent, GridMap, Scenario
    >>> s = Scenario(grid=GridMap.empty(3, 1), agents=(Agent("a", (0, 0), (2, 0)),), horizon=1)
    >>> b = energy_bound(s)  # horizon too short: no QP to solve
    >>> b.status, b.message
    ('infeasible', "horizon 1 is too short: agent 'a' needs at least 2 steps")
    """

    status: str
    horizon: int | None
    bound: float | None = None
    primal: float | None = None
    osqp_status: str | None = None
    iterations: int = 0
    message: str | None = None
    relaxed: np.ndarray | None = field(default=None, repr=False)


def cost_bound_from_energy(scenario: Scenario, energy: float) -> float:
    """A lower bound on the contract cost of any plan whose energy is ``>= energy``.

    See the module docstring for why the ratios hold.

    Parameters
    ----------
    scenario : Scenario
        Supplies the moves (4 or 8) and the cost rule (``distance`` or ``time``).
    energy : float
        A lower bound on the plans' squared-step energy (e.g.
        :attr:`EnergyBound.bound` or :func:`displacement_bound`).

    Returns
    -------
    float
        ``energy`` with 4 moves; ``energy / sqrt 2`` (distance) or ``energy / 2``
        (time) with 8 moves.

    Examples
    --------
    >>> from dpcopt.scenario import Agent, GridMap, Scenario
    >>> s = Scenario(grid=GridMap.empty(3, 3), agents=(Agent("a", (0, 0), (2, 2)),))
    >>> round(cost_bound_from_energy(s, 4.0), 6)  # two diagonals: 2 sqrt 2, energy 4
    2.828427
    """
    if scenario.moves == 4:
        return float(energy)
    return float(energy) / (math.sqrt(2.0) if scenario.cost == "distance" else 2.0)


def displacement_bound(scenario: Scenario) -> float:
    """``sum_k ||goal_k - start_k||_1``: a closed-form energy bound for grid plans.

    On the grid ``dx, dy`` are in ``{-1, 0, 1}``, so ``dx^2 = |dx|`` and a
    plan's squared-step energy equals its L1 length, which is at least each
    agent's L1 displacement. It is often stronger than the QP relaxation,
    whose continuous steps may spread one move over several steps; the
    relaxation wins when communication forces detours.

    Parameters
    ----------
    scenario : Scenario
        Its starts and goals.

    Returns
    -------
    float
        The summed L1 distance from start to goal, in cells.

    Examples
    --------
    >>> from dpcopt.scenario import Agent, GridMap, Scenario
    >>> s = Scenario(grid=GridMap.empty(4, 4), agents=(Agent("a", (0, 0), (3, 2)),))
    >>> displacement_bound(s)
    5.0
    """
    return float(np.abs(scenario.goals - scenario.starts).sum())


def _fixed_step_reason(scenario: Scenario, horizon: int) -> str | None:
    """Communication broken at step 0 or tau, where every position is fixed."""
    ends = {0: scenario.starts, horizon: scenario.goals}
    names = scenario.agent_names
    for t, k, l, pi in scenario.communication_pairs(horizon):
        if t not in ends:
            continue
        d = float(np.linalg.norm(ends[t][k] - ends[t][l]))
        if d > pi + 1e-9:
            where = "start" if t == 0 else "goal"
            return (
                f"communication is impossible: agents {names[k]!r} and {names[l]!r} {where} "
                f"{d:.6g} apart at step {t}, beyond pi = {pi:g}"
            )
    return None


def _reach_boxes(tegs: tuple[TimeExpandedGraph, ...]) -> np.ndarray:
    """``(K, tau + 1, 2, 2)`` bounding boxes of the cells each agent can occupy at each step."""
    cells = tegs[0].graph.cells
    out = np.empty((len(tegs), tegs[0].horizon + 1, 2, 2))
    for k, teg in enumerate(tegs):
        for t in range(teg.horizon + 1):
            c = cells[teg.reach[t]]
            out[k, t, 0] = c.min(axis=0)
            out[k, t, 1] = c.max(axis=0)
    return out


def energy_bound(
    scenario: Scenario,
    *,
    horizon: int | None = None,
    sides: int = 16,
    tighten: bool = True,
    time_limit: float | None = None,
) -> EnergyBound:
    """A proved lower bound on the squared-step energy of every valid plan at ``horizon``.

    Solves the relaxation of the module docstring with OSQP.

    Parameters
    ----------
    scenario : Scenario
    horizon : int, optional
        Default: the scenario's, or :func:`dpcopt.graph.default_horizon`.
    sides : int
        Sides of the outer polygons that replace communication discs (>= 3).
    tighten : bool
        Add the reach boxes and one-move step limits (still valid for every plan).
    time_limit : float, optional
        Seconds for the whole call: the graph searches (``unknown`` when they
        do not end in time) and OSQP, whose bound found by then is still a
        proved bound.

    Returns
    -------
    EnergyBound
        ``bound`` (when ``status == "bound"``);
        :func:`cost_bound_from_energy` turns it into a bound on the contract cost.

    Raises
    ------
    OptionError
        A bad ``horizon``, ``sides`` or ``tighten``.

    Examples
    --------
    >>> from dpcopt.scenario import Agent, GridMap, Scenario
    >>> s = Scenario(grid=GridMap.empty(3, 1), agents=(Agent("a", (0, 0), (2, 0)),), horizon=4)
    >>> round(energy_bound(s).bound, 9)  # four steps of 1/2
    1.0
    """
    for key, value, low in (("horizon", horizon, 0), ("sides", sides, 3)):
        if value is not None and (
            isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < low
        ):
            raise OptionError(f"expected an integer >= {low}", key=key, value=value)
    if not isinstance(tighten, bool):
        raise OptionError("expected true or false", key="tighten", value=tighten)
    deadline = Deadline(time_limit)
    horizon = scenario.horizon if horizon is None else int(horizon)
    try:  # the searches on a large map keep the time limit too
        horizon = default_horizon(scenario, deadline=deadline) if horizon is None else horizon
        tegs = time_expanded_graphs(scenario, horizon, deadline=deadline)
    except TimeLimitReached as stop:
        return EnergyBound("unknown", horizon, message=str(stop))
    reason = infeasibility_reason(scenario, tegs) or _fixed_step_reason(scenario, horizon)
    if reason is not None:
        return EnergyBound("infeasible", horizon, message=reason)
    starts, goals = scenario.starts.astype(float), scenario.goals.astype(float)
    if horizon < 2:
        # No free waypoint: the only candidate is the straight step (or nothing).
        relaxed = np.stack([starts, goals], axis=1)[:, : horizon + 1]
        energy = float(np.square(np.diff(relaxed, axis=1)).sum())
        return EnergyBound("bound", horizon, bound=energy, primal=energy, relaxed=relaxed)
    k = scenario.num_agents
    n = k * (horizon - 1) * 2
    objective = quadratic_objective(
        starts, goals, horizon=horizon, length_weight=1.0, smooth_weight=0.0
    )
    pattern = Pattern(n)
    values: list[np.ndarray] = []
    lows: list[np.ndarray] = []
    highs: list[np.ndarray] = []
    col = np.arange(n).reshape(k, horizon - 1, 2)

    # Boxes: per waypoint and coordinate, from the reach masks or the map.
    if tighten:
        box = _reach_boxes(tegs)[:, 1:horizon]
    else:
        hi = np.array([scenario.grid.width - 1, scenario.grid.height - 1], dtype=float)
        box = np.broadcast_to(np.stack([np.zeros(2), hi]), (k, horizon - 1, 2, 2))
    pattern.add(np.arange(n)[:, None])
    values.append(np.ones(n))
    lows.append(box[:, :, 0].ravel())
    highs.append(box[:, :, 1].ravel())
    radius = np.maximum(np.abs(box[:, :, 0]), np.abs(box[:, :, 1])).ravel()

    if tighten:
        _add_step_rows(scenario, pattern, values, lows, highs, col, starts, goals, horizon)
    _add_communication_rows(scenario, pattern, values, lows, highs, col, horizon, sides)

    A = pattern.matrix()
    A.data = pattern.values(np.concatenate(values))
    l, u = np.concatenate(lows), np.concatenate(highs)
    left = deadline.remaining()  # never 0: OSQP still returns its bound so far
    left = None if left is None else max(left, 1e-3)
    solver = osqp_solver(objective, A, l, u, time_limit=left, eps=1e-6, max_iter=50000)
    res = solve_quietly(solver)
    word, name = osqp_status(res.info.status_val)
    iterations = int(res.info.iter)
    if word == "infeasible" or name == "primal infeasible inaccurate":
        cert = np.asarray(res.prim_inf_cert, dtype=float)
        if certifies_infeasibility(A, l, u, cert, radius):
            return EnergyBound(
                "infeasible",
                horizon,
                osqp_status=name,
                iterations=iterations,
                message=(
                    f"the QP relaxation is infeasible at horizon {horizon} (verified Farkas "
                    "certificate): communication cannot be kept, so no valid plan exists"
                ),
            )
        return EnergyBound(
            "unknown",
            horizon,
            osqp_status=name,
            iterations=iterations,
            message=f"OSQP reported {name} but its certificate did not verify",
        )
    y = np.asarray(res.y, dtype=float)
    if not np.all(np.isfinite(y)):
        return EnergyBound(
            "unknown",
            horizon,
            osqp_status=name,
            iterations=iterations,
            message=f"OSQP returned no usable multipliers ({name})",
        )
    bound = max(0.0, dual_bound(objective, A, l, u, y))
    x = np.asarray(res.x, dtype=float)
    relaxed = full_trajectory(x, starts, goals) if np.all(np.isfinite(x)) else None
    primal = objective.value(x) if relaxed is not None else None
    message = None if word == "optimal" else f"OSQP: {name}; the dual bound is still valid"
    return EnergyBound(
        "bound",
        horizon,
        bound=bound,
        primal=primal,
        osqp_status=name,
        iterations=iterations,
        message=message,
        relaxed=relaxed,
    )


def _add_step_rows(scenario, pattern, values, lows, highs, col, starts, goals, horizon) -> None:
    """Each step ``c . (p(t+1) - p(t))`` in ``[-1, 1]``; fixed ends move to the bounds."""
    if scenario.moves == 8:
        combos = np.array([[1.0, 0.0], [0.0, 1.0]])  # dx, dy
    else:
        combos = np.array([[1.0, 1.0], [1.0, -1.0]])  # dx + dy, dx - dy: the L1 ball
    for a in range(scenario.num_agents):
        for t in range(horizon):
            for c in combos:
                nz = np.flatnonzero(c)
                cols: list[np.ndarray] = []
                vals: list[np.ndarray] = []
                const = 0.0
                if t + 1 <= horizon - 1:
                    cols.append(col[a, t][nz])
                    vals.append(c[nz])
                else:
                    const += float(c @ goals[a])
                if t >= 1:
                    cols.append(col[a, t - 1][nz])
                    vals.append(-c[nz])
                else:
                    const -= float(c @ starts[a])
                pattern.add(np.concatenate(cols)[None, :])
                values.append(np.concatenate(vals))
                lows.append(np.array([-1.0 - const]))
                highs.append(np.array([1.0 - const]))


def _add_communication_rows(scenario, pattern, values, lows, highs, col, horizon, sides) -> None:
    """Outer polygon ``n_j . (p_k - p_l) <= pi`` at the free steps."""
    rows = [
        (t, k, l, pi) for t, k, l, pi in scenario.communication_pairs(horizon) if 0 < t < horizon
    ]
    if not rows:
        return
    normals = polygon_normals(np.zeros(1), sides)[0]  # (m, 2)
    for t, k, l, pi in rows:
        cols = np.concatenate([col[k, t - 1], col[l, t - 1]])
        pattern.add(np.broadcast_to(cols, (sides, 4)))
        values.append(np.concatenate([normals, -normals], axis=1).ravel())
        lows.append(np.full(sides, -np.inf))
        highs.append(np.full(sides, pi))
