"""Smooth a grid plan in the plane by sequential convex programming (SCP) with OSQP.

Objective (the weights are options, defaults in :class:`RefineSettings`)::

    length_weight * sum_k sum_t ||p_k(t+1) - p_k(t)||^2            (path length proxy)
  + smooth_weight * sum_k sum_t ||p_k(t+1) - 2 p_k(t) + p_k(t-1)||^2 (smoothness)

with ``p_k(0)``, ``p_k(tau)`` fixed. Constraints, each built so that the
current iterate satisfies it (so every convex subproblem is feasible and the
objective never increases) and so that whatever satisfies it obeys the
true rule (so every iterate is a valid trajectory):

- free space: both ends of step ``t`` in one free box around the step's
  cells (:mod:`formulations.free_regions`), shrunk by ``clearance``;
- separation ``||p_k - p_l|| >= r`` as a half-plane ``n . (p_k - p_l) >= r``
  around the current iterate. Rule ``motion``: one normal per step, at the
  current closest approach ``c`` along the straight-line motion, imposed at
  both ends: then ``n . d >= r`` along the whole segment by linearity, and
  ``c`` satisfies it because it is the point of the segment nearest the
  origin. Rule ``steps``: one half-plane per step at the current offset.
  Pairs whose boxes are ``>= r`` apart cannot conflict and get no rows;
- communication ``||p_k - p_l|| <= pi`` in an *inner* polygon of the disc,
  rotated so that a vertex points at the current offset (which is then
  inside it).

Where the current iterate has room, separation and communication keep a
margin of 1e-6 beyond ``r`` and within ``pi`` so that OSQP's tolerance
cannot cross the contract's 1e-9. The constraint matrix's sparsity is fixed
once; each iteration only updates its values and bounds
(``OSQP.update(Ax=..., l=..., u=...)``). An iterate is accepted only if it
passes :func:`dpcopt.continuous.validate_trajectory` and does not raise the
objective; SCP stops when the waypoints move less than ``tolerance``.
"""

from __future__ import annotations

import math
import sys
import time
from dataclasses import dataclass, field

import numpy as np

from dpcopt.continuous import validate_trajectory
from dpcopt.scenario import Scenario
from formulations.free_regions import check_clearance, segment_regions, waypoint_regions
from formulations.polygons import inner_offset, polygon_normals
from formulations.qp_problem import (
    Pattern,
    free_part,
    full_trajectory,
    objective_value,
    osqp_solver,
    osqp_status,
    quadratic_objective,
    solve_quietly,
)

__all__ = ["RefineSettings", "Refinement", "refine_trajectory", "MARGIN"]

MARGIN = 1e-6
"""Distance kept beyond ``r`` and within ``pi`` where the current iterate allows it."""
OSQP_EPS = 1e-7


@dataclass(frozen=True)
class RefineSettings:
    """Weights and limits of the refinement (see the module docstring).

    Attributes
    ----------
    length_weight : float, default 1.0
        Weight of the squared step lengths (finite, > 0).
    smooth_weight : float, default 0.5
        Weight of the squared second differences (finite, >= 0; 0 turns
        smoothing off).
    region_radius : int, default 2
        How many cells a free box may grow beyond a step's cells (>= 0).
    clearance : float, default 0.05
        Distance (cell units) kept from blocked squares and the map's edge, in
        ``(0, 0.5)`` (:data:`formulations.free_regions.CLEARANCE_RANGE`).
    sides : int, default 16
        Sides of the inner polygon that replaces each communication disc (>= 3).
    max_iterations : int, default 50
        Most SCP iterations (OSQP solves); 0 returns the grid plan unchanged.
    tolerance : float, default 1e-4
        SCP stops (converged) when no waypoint coordinate moves more than this
        (cell units) between iterations (finite, >= 0).

    Raises
    ------
    ValueError
        A value out of its range, naming the field first (``"sides: ..."``).

    Examples
    --------
    >>> RefineSettings(smooth_weight=0.0).length_weight
    1.0
    >>> RefineSettings(clearance=0.5)
    Traceback (most recent call last):
    ...
    ValueError: clearance: expected a number in (0, 0.5), got 0.5
    """

    length_weight: float = 1.0
    smooth_weight: float = 0.5
    region_radius: int = 2
    clearance: float = 0.05
    sides: int = 16
    max_iterations: int = 50
    tolerance: float = 1e-4

    def __post_init__(self) -> None:
        for name in ("length_weight", "smooth_weight", "tolerance"):
            v = getattr(self, name)
            if (
                isinstance(v, bool)
                or not isinstance(v, (int, float))
                or not math.isfinite(v)
                or v < 0
            ):
                raise ValueError(f"{name}: expected a finite number >= 0, got {v!r}")
        if self.length_weight <= 0:
            raise ValueError(f"length_weight: expected > 0, got {self.length_weight!r}")
        for name, low in (("region_radius", 0), ("sides", 3), ("max_iterations", 0)):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int) or v < low:
                raise ValueError(f"{name}: expected an integer >= {low}, got {v!r}")
        check_clearance(self.clearance)  # the bound segment_regions applies


@dataclass(frozen=True)
class Refinement:
    """The refined trajectory and how SCP got there.

    Attributes
    ----------
    trajectory : (K, tau + 1, 2) float ndarray
        The last accepted iterate (the grid plan itself if none was), a valid
        trajectory by :func:`dpcopt.continuous.validate_trajectory`.
    grid_objective : float
        The objective (:func:`~formulations.qp_problem.objective_value` with the
        settings' weights) of the grid plan.
    objective : float
        The objective of ``trajectory``, never above ``grid_objective``.
    iterations : int
        OSQP solves made (a rejected last iterate included).
    converged : bool
        True when the waypoints moved less than ``tolerance`` (or there was
        nothing to refine: ``tau < 2`` or ``max_iterations == 0``).
    message : str
        How SCP stopped: ``"converged after n iterations"``, ``"iteration
        limit"``, ``"time limit"``, ``"OSQP: <status>"``, ``"stopped: iterate n
        rejected (...)"`` or ``"nothing to refine"``.
    history : tuple of dict
        One entry per iteration: ``iteration``, ``osqp_status``,
        ``osqp_iterations``, ``accepted`` and, when OSQP solved it,
        ``objective`` and ``step`` (the largest waypoint move).

    Examples
    --------
    >>> import numpy as np
    >>> from dpcopt.scenario import Agent, GridMap, Scenario
    >>> s = Scenario(grid=GridMap.empty(2, 1), agents=(Agent("a", (0, 0), (1, 0)),))
    >>> refine_trajectory(s, np.array([[[0, 0], [1, 0]]])).message
    'nothing to refine'
    """

    trajectory: np.ndarray
    grid_objective: float
    objective: float
    iterations: int
    converged: bool
    message: str
    history: tuple[dict, ...] = field(default=(), repr=False)


class _Model:
    """The fixed constraint pattern and how to fill it from an iterate."""

    def __init__(self, scenario: Scenario, paths: np.ndarray, settings: RefineSettings) -> None:
        k, t1, _ = paths.shape
        self.k, self.tau = k, t1 - 1
        self.settings = settings
        self.r = scenario.separation
        self.motion = scenario.separation_check == "motion"
        tau = self.tau
        n = k * (tau - 1) * 2
        self.col = np.arange(n).reshape(k, tau - 1, 2)
        regions = np.stack(
            [
                segment_regions(
                    scenario.grid,
                    paths[a],
                    radius=settings.region_radius,
                    clearance=settings.clearance,
                )
                for a in range(k)
            ]
        )  # (K, T, 2, 2)
        points = np.stack([waypoint_regions(regions[a]) for a in range(k)])  # (K, T + 1, 2, 2)
        self.pattern = Pattern(n)
        self.pattern.add(np.arange(n)[:, None])
        self.box_low = points[:, 1:tau, 0].ravel()
        self.box_high = points[:, 1:tau, 1].ravel()
        self._separation_rows(regions, points)
        self._communication_rows(scenario)
        self.A = self.pattern.matrix()

    def _separation_rows(self, regions: np.ndarray, points: np.ndarray) -> None:
        """Rows ``(pair, step, endpoint)`` that may bind; others are proved slack by the boxes."""
        tau, k, r = self.tau, self.k, self.r
        self.sep = np.zeros((0, 4), dtype=np.int64)  # (k, l, t of the linearisation, t of the row)
        if r <= 0 or k < 2:
            return
        a, b = np.triu_indices(k, 1)
        items = []
        if self.motion:
            gap = _box_gap(regions[a], regions[b])  # (P, T)
            for p, t in zip(*np.nonzero(gap < r + MARGIN), strict=True):
                for end in (t, t + 1):
                    if 0 < end < tau:
                        items.append((a[p], b[p], t, end))
        else:
            gap = _box_gap(points[a, 1:tau], points[b, 1:tau])
            for p, t in zip(*np.nonzero(gap < r + MARGIN), strict=True):
                items.append((a[p], b[p], t + 1, t + 1))
        if items:
            self.sep = np.array(items, dtype=np.int64)
            cols = np.concatenate(
                [
                    self.col[self.sep[:, 0], self.sep[:, 3] - 1],
                    self.col[self.sep[:, 1], self.sep[:, 3] - 1],
                ],
                axis=1,
            )
            self.pattern.add(cols)

    def _communication_rows(self, scenario: Scenario) -> None:
        tau, m = self.tau, self.settings.sides
        rows = [(t, k, l, pi) for t, k, l, pi in scenario.communication_pairs(tau) if 0 < t < tau]
        self.comm = np.array([(t, k, l) for t, k, l, _ in rows], dtype=np.int64).reshape(-1, 3)
        self.comm_pi = np.array([pi for *_, pi in rows], dtype=float)
        if len(rows):
            t, k, l = self.comm.T
            cols = np.concatenate([self.col[k, t - 1], self.col[l, t - 1]], axis=1)  # (C, 4)
            self.pattern.add(np.repeat(cols, m, axis=0))

    def linearise(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(Ax, l, u)`` of the convex subproblem around trajectory ``x`` ``(K, T + 1, 2)``."""
        vals = [np.ones(len(self.box_low))]
        low = [self.box_low]
        high = [self.box_high]
        if len(self.sep):
            k, l, t, _ = self.sep.T
            d0 = x[k, t] - x[l, t]
            if self.motion:
                c = _closest_point(d0, x[k, t + 1] - x[l, t + 1])
            else:
                c = d0
            norm = np.linalg.norm(c, axis=1)
            safe = norm > 0
            normal = np.where(safe[:, None], c / np.where(safe, norm, 1.0)[:, None], [1.0, 0.0])
            # n . c = |c|: the current iterate meets the row; add the margin where it can.
            rhs = np.minimum(
                self.r + MARGIN, np.where(safe, norm, np.einsum("ij,ij->i", normal, c))
            )
            vals.append(np.concatenate([normal, -normal], axis=1).ravel())
            low.append(rhs)
            high.append(np.full(len(rhs), np.inf))
        if len(self.comm):
            m = self.settings.sides
            t, k, l = self.comm.T
            d = x[k, t] - x[l, t]
            dist = np.linalg.norm(d, axis=1)
            radius = np.where(dist <= self.comm_pi - MARGIN, self.comm_pi - MARGIN, dist)
            angle = np.arctan2(d[:, 1], d[:, 0]) + math.pi / m
            normals = polygon_normals(angle, m)  # (C, m, 2), a vertex at the current offset
            vals.append(np.concatenate([normals, -normals], axis=2).ravel())
            low.append(np.full(len(t) * m, -np.inf))
            high.append(np.repeat(inner_offset(radius, m), m))
        return self.pattern.values(np.concatenate(vals)), np.concatenate(low), np.concatenate(high)


def _box_gap(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Euclidean distance between boxes ``[..., [lo, hi], xy]``."""
    gap = np.maximum(0.0, np.maximum(a[..., 0, :] - b[..., 1, :], b[..., 0, :] - a[..., 1, :]))
    return np.linalg.norm(gap, axis=-1)


def _closest_point(d0: np.ndarray, d1: np.ndarray) -> np.ndarray:
    """The point of each segment ``d0 -> d1`` nearest the origin."""
    e = d1 - d0
    ee = np.einsum("ij,ij->i", e, e)
    s = np.clip(
        np.divide(-np.einsum("ij,ij->i", d0, e), ee, out=np.zeros_like(ee), where=ee > 0), 0, 1
    )
    return d0 + s[:, None] * e


def refine_trajectory(
    scenario: Scenario,
    paths: np.ndarray,
    *,
    settings: RefineSettings | None = None,
    time_limit: float | None = None,
    progress: bool = False,
) -> Refinement:
    """Refine a valid grid plan ``paths`` ``(K, tau + 1, 2)`` into continuous waypoints.

    Sequential convex programming (see the module docstring): every accepted
    iterate passes the continuous validator and does not raise the objective.

    Parameters
    ----------
    scenario : Scenario
        The rules (map, separation, communication) the waypoints must obey.
    paths : (K, tau + 1, 2) int array-like
        A valid grid plan in agent order; its horizon is the trajectory's.
    settings : RefineSettings, optional
        Weights and limits; default ``RefineSettings()``.
    time_limit : float, optional
        Seconds for the whole refinement (OSQP's own limit is set to what is
        left before each solve); at the limit the last accepted iterate is
        returned. ``None``: no limit.
    progress : bool, default False
        A bar over the SCP iterations on stderr.

    Returns
    -------
    Refinement

    Raises
    ------
    ValueError
        If ``paths`` fails the continuous rules (a valid grid plan never does),
        or is not waypoints for the scenario's agents.

    Examples
    --------
    >>> import numpy as np
    >>> from dpcopt.scenario import Agent, GridMap, Scenario
    >>> s = Scenario(grid=GridMap.empty(4, 4), agents=(Agent("a", (0, 0), (3, 1)),))
    >>> grid = np.array([[[0, 0], [1, 0], [2, 0], [3, 1]]])
    >>> ref = refine_trajectory(s, grid)
    >>> ref.converged, ref.objective < ref.grid_objective
    (True, True)
    """
    settings = settings or RefineSettings()
    start_time = time.perf_counter()
    grid = np.asarray(paths, dtype=float)
    check = validate_trajectory(scenario, grid, horizon=grid.shape[1] - 1)
    if not check.valid:
        raise ValueError(f"expected a valid starting plan, got: {check.violations[0].message}")
    w1, w2 = settings.length_weight, settings.smooth_weight
    f_grid = objective_value(grid, w1, w2)
    tau = grid.shape[1] - 1
    if tau < 2 or settings.max_iterations == 0:
        return Refinement(grid, f_grid, f_grid, 0, True, "nothing to refine")
    starts, goals = grid[:, 0], grid[:, -1]
    model = _Model(scenario, grid.astype(int), settings)
    objective = quadratic_objective(starts, goals, horizon=tau, length_weight=w1, smooth_weight=w2)
    ax, low, high = model.linearise(grid)
    model.A.data = ax
    solver = osqp_solver(objective, model.A, low, high, time_limit=time_limit, eps=OSQP_EPS)
    solver.warm_start(x=free_part(grid))

    current, f_current = grid, f_grid
    history: list[dict] = []
    converged, message = False, "iteration limit"
    bar = _progress(settings.max_iterations, progress)
    for it in range(settings.max_iterations):
        if it:
            ax, low, high = model.linearise(current)
            solver.update(Ax=ax, l=low, u=high)
        if time_limit is not None:
            left = time_limit - (time.perf_counter() - start_time)
            if left <= 0:
                message = "time limit"
                break
            solver.update_settings(time_limit=left)
        res = solve_quietly(solver)
        word, name = osqp_status(res.info.status_val)
        entry = {"iteration": it, "osqp_status": name, "osqp_iterations": int(res.info.iter)}
        history.append(entry)
        bar.update(1)
        if word not in ("optimal", "feasible"):
            message = f"OSQP: {name}"
            entry["accepted"] = False
            break
        candidate = full_trajectory(res.x, starts, goals)
        f_candidate = objective_value(candidate, w1, w2)
        step = float(np.abs(candidate - current).max())
        entry.update(objective=f_candidate, step=step)
        ok = validate_trajectory(scenario, candidate, horizon=tau)
        if not ok.valid or f_candidate > f_current + 1e-9 * (1 + abs(f_current)):
            entry["accepted"] = False
            why = ok.violations[0].message if not ok.valid else "the objective rose"
            message = f"stopped: iterate {it} rejected ({why})"
            break
        entry["accepted"] = True
        current, f_current = candidate, f_candidate
        if step < settings.tolerance:
            converged, message = True, f"converged after {it + 1} iterations"
            break
    bar.close()
    return Refinement(current, f_grid, f_current, len(history), converged, message, tuple(history))


def _progress(total: int, enabled: bool):
    from tqdm import tqdm

    return tqdm(total=total, disable=not enabled, desc="qp refine", file=sys.stderr, leave=False)
