"""Shared pieces of the continuous formulation: variables, objective, OSQP glue.

Variables are the free waypoints ``p_k(t)``, ``t = 1..tau-1`` (start and goal
are fixed), laid out as ``x = P.ravel()`` for ``P`` of shape ``(K, tau - 1, 2)``.
Objectives are sums of squared linear residuals ``||D_free x + D_fixed z||^2``
of difference operators; OSQP minimises ``x'Px / 2 + q'x`` subject to
``l <= A x <= u``.

Examples
--------
>>> import numpy as np
>>> starts, goals = np.array([[0.0, 0.0]]), np.array([[2.0, 0.0]])
>>> obj = quadratic_objective(starts, goals, horizon=2, length_weight=1.0, smooth_weight=0.0)
>>> x = np.array([1.0, 0.0])  # the midpoint: two steps of length 1
>>> float(obj.value(x)), float(objective_value(np.array([[[0, 0], [1, 0], [2, 0]]]), 1.0, 0.0))
(2.0, 2.0)
"""

from __future__ import annotations

import contextlib
import io
from dataclasses import dataclass
from types import SimpleNamespace

import numpy as np
import osqp
import scipy.sparse as sp
from scipy.sparse.linalg import splu

__all__ = [
    "OSQP_STATUS",
    "osqp_status",
    "Objective",
    "quadratic_objective",
    "objective_value",
    "Pattern",
    "osqp_solver",
    "solve_quietly",
    "dual_bound",
    "certifies_infeasibility",
    "free_part",
    "full_trajectory",
]

_S = osqp.SolverStatus
# OSQP's status -> (what it means for one QP in contract words, short name).
# "optimal": solved to tolerance; "feasible": solved inaccurately (the point is
# usable, its optimality is not proved); "infeasible": OSQP found a primal
# infeasibility certificate (still to be verified before anything is claimed);
# "unknown": limits, interruption, or an impossible answer for a convex QP.
OSQP_STATUS: dict[_S, tuple[str, str]] = {
    _S.OSQP_SOLVED: ("optimal", "solved"),
    _S.OSQP_SOLVED_INACCURATE: ("feasible", "solved inaccurate"),
    _S.OSQP_PRIMAL_INFEASIBLE: ("infeasible", "primal infeasible"),
    _S.OSQP_PRIMAL_INFEASIBLE_INACCURATE: ("unknown", "primal infeasible inaccurate"),
    _S.OSQP_DUAL_INFEASIBLE: ("unknown", "dual infeasible"),
    _S.OSQP_DUAL_INFEASIBLE_INACCURATE: ("unknown", "dual infeasible inaccurate"),
    _S.OSQP_MAX_ITER_REACHED: ("unknown", "iteration limit"),
    _S.OSQP_TIME_LIMIT_REACHED: ("unknown", "time limit"),
    _S.OSQP_NON_CVX: ("unknown", "non-convex"),
    _S.OSQP_SIGINT: ("unknown", "interrupted"),
    _S.OSQP_UNSOLVED: ("unknown", "unsolved"),
}


def osqp_status(status_val: int) -> tuple[str, str]:
    """``(contract word, OSQP name)`` for an OSQP ``info.status_val``.

    Examples
    --------
    >>> osqp_status(int(osqp.SolverStatus.OSQP_SOLVED))
    ('optimal', 'solved')
    """
    try:
        return OSQP_STATUS[_S(status_val)]
    except ValueError:
        return ("unknown", f"OSQP status {status_val}")


def _differences(steps: int, order: int) -> sp.csr_matrix:
    """``(steps + 1 - order, steps + 1)`` forward differences of ``order`` 1 or 2."""
    n = steps + 1
    if order == 1:
        return sp.diags([-np.ones(n - 1), np.ones(n - 1)], [0, 1], shape=(n - 1, n), format="csr")
    m = max(n - 2, 0)
    return sp.diags(
        [np.ones(m), -2 * np.ones(m), np.ones(m)], [0, 1, 2], shape=(m, n), format="csr"
    )


def free_part(trajectory: np.ndarray) -> np.ndarray:
    """The variables ``x``: waypoints ``1..tau-1`` of a ``(K, tau + 1, 2)`` trajectory."""
    return np.ascontiguousarray(np.asarray(trajectory, dtype=float)[:, 1:-1]).ravel()


def full_trajectory(x: np.ndarray, starts: np.ndarray, goals: np.ndarray) -> np.ndarray:
    """The ``(K, tau + 1, 2)`` trajectory with free waypoints ``x``."""
    k = len(starts)
    inner = np.asarray(x, dtype=float).reshape(k, -1, 2)
    return np.concatenate(
        [np.asarray(starts, float)[:, None], inner, np.asarray(goals, float)[:, None]], axis=1
    )


@dataclass(frozen=True, eq=False)
class Objective:
    """``f(x) = x'Px / 2 + q'x + constant`` with ``P`` positive definite (sparse, full)."""

    P: sp.csc_matrix
    q: np.ndarray
    constant: float

    def value(self, x: np.ndarray) -> float:
        return float(0.5 * x @ (self.P @ x) + self.q @ x + self.constant)


def quadratic_objective(
    starts: np.ndarray,
    goals: np.ndarray,
    *,
    horizon: int,
    length_weight: float,
    smooth_weight: float,
) -> Objective:
    """The refinement's (or, with ``smooth_weight=0``, the bound's) quadratic objective.

    ``length_weight * sum ||p(t+1) - p(t)||^2 + smooth_weight * sum ||p(t+1) - 2p(t) + p(t-1)||^2``.

    Sums run over agents and every step (second differences over
    ``t = 1..tau-1``), with ``p(0)`` and ``p(tau)`` fixed at ``starts`` and
    ``goals``. Needs ``horizon >= 2`` (at least one free waypoint).
    """
    if horizon < 2:
        raise ValueError(f"expected a horizon >= 2 (free waypoints), got {horizon}")
    k = len(starts)
    fixed_cols = np.array([0, horizon])
    free_cols = np.arange(1, horizon)
    z = np.stack([np.asarray(starts, float), np.asarray(goals, float)], axis=1)  # (K, 2, 2)
    P = sp.csr_matrix((k * (horizon - 1) * 2,) * 2)
    q = np.zeros(P.shape[0])
    constant = 0.0
    for weight, order in ((length_weight, 1), (smooth_weight, 2)):
        if weight == 0:
            continue
        d = _differences(horizon, order).tocsc()
        df, dc = d[:, free_cols], d[:, fixed_cols]
        # Per agent and coordinate the same operator: kron over agents, and
        # over the two coordinates, matching the (K, tau - 1, 2) layout.
        big_f = sp.kron(sp.identity(k), sp.kron(df, sp.identity(2)), format="csr")
        big_c = sp.kron(sp.identity(k), sp.kron(dc, sp.identity(2)), format="csr")
        offset = big_c @ z.ravel()
        P = P + 2 * weight * (big_f.T @ big_f)
        q = q + 2 * weight * (big_f.T @ offset)
        constant += weight * float(offset @ offset)
    return Objective(sp.csc_matrix(P), np.asarray(q), constant)


def objective_value(trajectory: np.ndarray, length_weight: float, smooth_weight: float) -> float:
    """The same objective evaluated directly on a ``(K, tau + 1, 2)`` trajectory."""
    x = np.asarray(trajectory, dtype=float)
    first = np.diff(x, axis=1)
    second = np.diff(x, n=2, axis=1)
    return float(length_weight * np.square(first).sum() + smooth_weight * np.square(second).sum())


class Pattern:
    """A constraint matrix whose sparsity is fixed once and whose values change.

    Rows are added with their column indices; :meth:`matrix` builds the CSC
    matrix once, and :meth:`values` turns values given in the order the
    entries were added into OSQP's ``Ax`` order for ``update(Ax=...)``.
    """

    def __init__(self, num_cols: int) -> None:
        self.num_cols = num_cols
        self.num_rows = 0
        self._rows: list[np.ndarray] = []
        self._cols: list[np.ndarray] = []
        self._order: np.ndarray | None = None

    def add(self, cols: np.ndarray) -> np.ndarray:
        """Add ``len(cols)`` rows with ``cols.shape[1]`` entries each; returns the row indices."""
        cols = np.atleast_2d(np.asarray(cols, dtype=np.int64))
        rows = self.num_rows + np.arange(len(cols))
        self._rows.append(np.repeat(rows, cols.shape[1]))
        self._cols.append(cols.ravel())
        self.num_rows += len(cols)
        return rows

    def matrix(self) -> sp.csc_matrix:
        rows = np.concatenate(self._rows) if self._rows else np.zeros(0, np.int64)
        cols = np.concatenate(self._cols) if self._cols else np.zeros(0, np.int64)
        # Entry i carries i + 1 so that the CSC data reveals the permutation;
        # all ones would also keep explicit structure, but lose the order.
        m = sp.csc_matrix(
            (np.arange(1, len(rows) + 1, dtype=float), (rows, cols)),
            shape=(self.num_rows, self.num_cols),
        )
        m.sort_indices()
        if m.nnz != len(rows):
            raise ValueError("duplicate (row, column) entries in a constraint pattern")
        self._order = m.data.astype(np.int64) - 1
        return sp.csc_matrix((np.ones(m.nnz), m.indices, m.indptr), shape=m.shape)

    def values(self, entries: np.ndarray) -> np.ndarray:
        """``Ax`` from values in insertion order."""
        if self._order is None:
            raise RuntimeError("call matrix() first")
        return np.asarray(entries, dtype=float)[self._order]


def osqp_solver(
    objective: Objective,
    A: sp.csc_matrix,
    l: np.ndarray,
    u: np.ndarray,
    *,
    time_limit: float | None = None,
    eps: float = 1e-7,
    max_iter: int = 20000,
) -> osqp.OSQP:
    """An OSQP solver set up once (polishing on, quiet); update it between solves."""
    solver = osqp.OSQP()
    settings = dict(
        verbose=False,
        eps_abs=eps,
        eps_rel=eps,
        eps_prim_inf=1e-9,
        eps_dual_inf=1e-9,
        max_iter=max_iter,
        polishing=True,
        polish_refine_iter=10,
        warm_starting=True,
    )
    if time_limit is not None:
        settings["time_limit"] = float(time_limit)
    solver.setup(sp.triu(objective.P, format="csc"), objective.q, A, l, u, **settings)
    return solver


def solve_quietly(solver: osqp.OSQP) -> SimpleNamespace:
    """``solver.solve()`` without OSQP's notes on stdout (they would corrupt ``--json``)."""
    with contextlib.redirect_stdout(io.StringIO()):
        return solver.solve(raise_error=False)


def dual_bound(
    objective: Objective, A: sp.csc_matrix, l: np.ndarray, u: np.ndarray, y: np.ndarray
) -> float:
    """The Lagrange dual function at ``y``: a lower bound on the QP's optimum for any ``y``.

    Weak duality: for feasible ``x``, ``y+ (Ax - u) <= 0`` and ``y- (l - Ax)
    <= 0``, so ``f(x) >= min_x f(x) + y'Ax - u'y+ + l'y-``, and with ``P``
    positive definite the minimum over ``x`` is closed-form. Multipliers on
    infinite sides are dropped (they would give ``-inf``).
    """
    y = np.asarray(y, dtype=float)
    y_up = np.where(np.isfinite(u), np.maximum(y, 0.0), 0.0)
    y_lo = np.where(np.isfinite(l), np.minimum(y, 0.0), 0.0)
    yy = y_up + y_lo
    g = objective.q + A.T @ yy
    w = splu(sp.csc_matrix(objective.P)).solve(g)
    ub = np.where(y_up > 0, u, 0.0)
    lb = np.where(y_lo < 0, l, 0.0)
    return float(objective.constant - 0.5 * g @ w - ub @ y_up - lb @ y_lo)


def certifies_infeasibility(
    A: sp.csc_matrix, l: np.ndarray, u: np.ndarray, y: np.ndarray, radius: np.ndarray
) -> bool:
    """Whether ``y`` proves ``{x : l <= Ax <= u, |x_j| <= radius_j}`` empty.

    Farkas with a bounded feasible set: every feasible ``x`` has ``(A'y)'x =
    y'Ax <= u'y+ + l'y-`` and ``(A'y)'x >= -sum_j |A'y|_j radius_j``; if the
    second bound exceeds the first, there is no feasible ``x``. The check is
    made with a margin of 1e-9 relative to the magnitudes involved.
    """
    y = np.asarray(y, dtype=float)
    if not np.all(np.isfinite(y)) or not np.any(y):
        return False
    y = y / np.abs(y).max()
    y_up = np.where(np.isfinite(u), np.maximum(y, 0.0), 0.0)
    y_lo = np.where(np.isfinite(l), np.minimum(y, 0.0), 0.0)
    yy = y_up + y_lo
    support = float(np.where(y_up > 0, u, 0.0) @ y_up + np.where(y_lo < 0, l, 0.0) @ y_lo)
    slack = float(np.abs(A.T @ yy) @ np.asarray(radius, dtype=float))
    scale = (
        1.0
        + float(np.abs(np.where(y_up > 0, u, 0.0) @ y_up))
        + float(np.abs(np.where(y_lo < 0, l, 0.0) @ y_lo))
    )
    return support + slack < -1e-9 * scale
