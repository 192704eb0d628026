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

    Parameters
    ----------
    status_val : int
        OSQP's numeric status (``result.info.status_val``).

    Returns
    -------
    (str, str)
        The meaning of one QP's answer in contract words (``"optimal"``,
        ``"feasible"``, ``"infeasible"`` or ``"unknown"``; see
        :data:`OSQP_STATUS`) and a short name for messages. A status OSQP does
        not define gives ``("unknown", "OSQP status <n>")``.

    Examples
    --------
    >>> osqp_status(int(osqp.SolverStatus.OSQP_SOLVED))
    ('optimal', 'solved')
    >>> osqp_status(12345)
    ('unknown', 'OSQP status 12345')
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
    """The variables ``x``: waypoints ``1..tau-1`` of a ``(K, tau + 1, 2)`` trajectory.

    Parameters
    ----------
    trajectory : (K, tau + 1, 2) array-like
        Waypoints in cell units, in agent order.

    Returns
    -------
    (K * (tau - 1) * 2,) float ndarray
        The free waypoints flattened agent by agent, then step, then ``x, y``.

    Examples
    --------
    >>> free_part([[[0, 0], [1, 0], [1, 1], [2, 1]]]).tolist()
    [1.0, 0.0, 1.0, 1.0]
    """
    return np.ascontiguousarray(np.asarray(trajectory, dtype=float)[:, 1:-1]).ravel()


def full_trajectory(x: np.ndarray, starts: np.ndarray, goals: np.ndarray) -> np.ndarray:
    """The ``(K, tau + 1, 2)`` trajectory with free waypoints ``x``.

    The inverse of :func:`free_part`, given the fixed ends.

    Parameters
    ----------
    x : (K * (tau - 1) * 2,) array-like
        The free waypoints in the layout of :func:`free_part`.
    starts, goals : (K, 2) array-like
        Waypoints 0 and ``tau`` of each agent.

    Returns
    -------
    (K, tau + 1, 2) float ndarray

    Examples
    --------
    >>> full_trajectory([1.0, 0.0], [[0, 0]], [[2, 0]]).tolist()
    [[[0.0, 0.0], [1.0, 0.0], [2.0, 0.0]]]
    """
    k = len(starts)
    inner = np.asarray(x, dtype=float).reshape(k, -1, 2)
    return np.concatenate(
        [np.asarray(starts, float)[:, None], inner, np.asarray(goals, float)[:, None]], axis=1
    )


@dataclass(frozen=True, eq=False)
class Objective:
    """``f(x) = x'Px / 2 + q'x + constant`` with ``P`` positive definite (sparse, full).

    Attributes
    ----------
    P : (n, n) scipy.sparse.csc_matrix
        The Hessian, both triangles stored (OSQP is given its upper triangle).
    q : (n,) float ndarray
        The linear term.
    constant : float
        The part of the objective that does not depend on ``x`` (from the fixed
        waypoints), so that :meth:`value` is the objective itself.

    Examples
    --------
    >>> import numpy as np, scipy.sparse as sp
    >>> f = Objective(sp.csc_matrix(2 * np.eye(1)), np.array([-2.0]), 1.0)  # (x - 1)^2
    >>> f.value(np.array([3.0]))
    4.0
    """

    P: sp.csc_matrix
    q: np.ndarray
    constant: float

    def value(self, x: np.ndarray) -> float:
        """The objective at ``x``.

        Parameters
        ----------
        x : (n,) float ndarray
            The variables, in the layout of :func:`free_part`.

        Returns
        -------
        float
            ``x'Px / 2 + q'x + constant``.

        Examples
        --------
        >>> import numpy as np, scipy.sparse as sp
        >>> Objective(sp.csc_matrix(np.eye(2)), np.zeros(2), 0.5).value(np.array([1.0, 1.0]))
        1.5
        """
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

    Parameters
    ----------
    starts, goals : (K, 2) array-like
        The fixed first and last waypoint of each agent, in cell units.
    horizon : int
        ``tau`` (>= 2): each agent has ``tau - 1`` free waypoints.
    length_weight : float
        Weight of the squared step lengths.
    smooth_weight : float
        Weight of the squared second differences; 0 leaves them out.

    Returns
    -------
    Objective
        Over ``x`` of size ``K * (tau - 1) * 2`` (:func:`free_part`'s layout);
        its value equals :func:`objective_value` of the full trajectory.

    Raises
    ------
    ValueError
        When ``horizon < 2``.

    Examples
    --------
    >>> import numpy as np
    >>> f = quadratic_objective([[0, 0]], [[3, 0]], horizon=3, length_weight=1.0, smooth_weight=0.5)
    >>> x = np.array([1.0, 0.0, 2.0, 0.0])
    >>> f.value(x) == objective_value(full_trajectory(x, [[0, 0]], [[3, 0]]), 1.0, 0.5)
    True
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
    """The same objective evaluated directly on a ``(K, tau + 1, 2)`` trajectory.

    Parameters
    ----------
    trajectory : (K, tau + 1, 2) array-like
        Waypoints in cell units, ends included.
    length_weight, smooth_weight : float
        As in :func:`quadratic_objective`.

    Returns
    -------
    float
        ``length_weight * sum ||p(t+1) - p(t)||^2 + smooth_weight * sum ||p(t+1) - 2p(t) + p(t-1)||^2``.

    Examples
    --------
    >>> objective_value([[[0, 0], [1, 0], [1, 1]]], 1.0, 0.5)  # 2 unit steps, one turn
    3.0
    """
    x = np.asarray(trajectory, dtype=float)
    first = np.diff(x, axis=1)
    second = np.diff(x, n=2, axis=1)
    return float(length_weight * np.square(first).sum() + smooth_weight * np.square(second).sum())


class Pattern:
    """A constraint matrix whose sparsity is fixed once and whose values change.

    Rows are added with their column indices; :meth:`matrix` builds the CSC
    matrix once, and :meth:`values` turns values given in the order the
    entries were added into OSQP's ``Ax`` order for ``update(Ax=...)``.

    Parameters
    ----------
    num_cols : int
        The number of variables (columns of the matrix).

    Examples
    --------
    >>> p = Pattern(3)
    >>> p.add([[0, 2], [1, 2]]).tolist()  # two rows, two entries each
    [0, 1]
    >>> p.matrix().toarray().tolist()
    [[1.0, 0.0, 1.0], [0.0, 1.0, 1.0]]
    >>> p.values([10, 20, 30, 40]).tolist()  # CSC (column-major) order
    [10.0, 30.0, 20.0, 40.0]
    """

    def __init__(self, num_cols: int) -> None:
        self.num_cols = num_cols
        self.num_rows = 0
        self._rows: list[np.ndarray] = []
        self._cols: list[np.ndarray] = []
        self._order: np.ndarray | None = None

    def add(self, cols: np.ndarray) -> np.ndarray:
        """Add ``len(cols)`` rows with ``cols.shape[1]`` entries each; returns the row indices.

        Call before :meth:`matrix`.

        Parameters
        ----------
        cols : (n, m) int array-like
            The columns of each new row's entries (a 1-D array is one row).

        Returns
        -------
        (n,) int ndarray
            The indices of the new rows.

        Examples
        --------
        >>> p = Pattern(2)
        >>> p.add([0, 1]).tolist(), p.add([[0], [1]]).tolist(), p.num_rows
        ([0], [1, 2], 3)
        """
        cols = np.atleast_2d(np.asarray(cols, dtype=np.int64))
        rows = self.num_rows + np.arange(len(cols))
        self._rows.append(np.repeat(rows, cols.shape[1]))
        self._cols.append(cols.ravel())
        self.num_rows += len(cols)
        return rows

    def matrix(self) -> sp.csc_matrix:
        """The CSC matrix of the rows added so far, every entry 1.

        Also fixes the permutation that :meth:`values` applies.

        Returns
        -------
        (num_rows, num_cols) scipy.sparse.csc_matrix
            Sorted indices, so OSQP's ``Ax`` follows its ``data``.

        Raises
        ------
        ValueError
            When two entries share a row and a column.

        Examples
        --------
        >>> p = Pattern(2)
        >>> _ = p.add([[1, 0]])
        >>> p.matrix().nnz
        2
        >>> _ = p.add([[1, 1]])
        >>> p.matrix()
        Traceback (most recent call last):
        ...
        ValueError: duplicate (row, column) entries in a constraint pattern
        """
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
        """``Ax`` from values in insertion order.

        Parameters
        ----------
        entries : (nnz,) array-like
            One value per entry, in the order :meth:`add` received them (row by
            row, each row's columns in the order given).

        Returns
        -------
        (nnz,) float ndarray
            The same values in the CSC order of :meth:`matrix`.

        Raises
        ------
        RuntimeError
            When :meth:`matrix` has not been called yet.

        Examples
        --------
        >>> p = Pattern(2)
        >>> _ = p.add([[1, 0]])
        >>> _ = p.matrix()
        >>> p.values([5.0, 7.0]).tolist()
        [7.0, 5.0]
        """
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
    """An OSQP solver set up once (polishing on, quiet); update it between solves.

    Minimises ``objective`` subject to ``l <= A x <= u``.

    Parameters
    ----------
    objective : Objective
        Its ``P`` and ``q`` (the constant does not matter to the solver).
    A : (m, n) scipy.sparse.csc_matrix
        The constraint matrix (e.g. :meth:`Pattern.matrix`).
    l, u : (m,) float ndarray
        Lower and upper bounds; ``-inf``/``inf`` for a free side.
    time_limit : float, optional
        OSQP's own time limit in seconds (setup included); ``None``: none.
    eps : float, default 1e-7
        Absolute and relative tolerances (``eps_abs``, ``eps_rel``);
        infeasibility tolerances are fixed at 1e-9.
    max_iter : int, default 20000
        OSQP's ADMM iteration limit.

    Returns
    -------
    osqp.OSQP
        Set up with warm starting, ready for :func:`solve_quietly`.

    Examples
    --------
    >>> import numpy as np, scipy.sparse as sp
    >>> f = Objective(sp.csc_matrix(2 * np.eye(1)), np.array([-2.0]), 1.0)  # (x - 1)^2
    >>> A, l, u = sp.csc_matrix([[1.0]]), np.array([-np.inf]), np.array([0.5])  # x <= 0.5
    >>> r = solve_quietly(osqp_solver(f, A, l, u))
    >>> osqp_status(r.info.status_val), r.x.round(6).tolist()
    (('optimal', 'solved'), [0.5])
    """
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
    """``solver.solve()`` without OSQP's notes on stdout (they would corrupt ``--json``).

    Parameters
    ----------
    solver : osqp.OSQP
        A set-up solver (:func:`osqp_solver`).

    Returns
    -------
    SimpleNamespace
        OSQP's result: ``x``, ``y`` (multipliers), ``info`` (``status_val``,
        ``iter``, ``obj_val``...), ``prim_inf_cert``. OSQP errors are not raised:
        read ``info.status_val`` (:func:`osqp_status`).

    Examples
    --------
    >>> import numpy as np, scipy.sparse as sp
    >>> f = Objective(sp.csc_matrix(np.eye(1)), np.zeros(1), 0.0)
    >>> r = solve_quietly(osqp_solver(f, sp.csc_matrix([[1.0]]), np.array([1.0]), np.array([2.0])))
    >>> round(float(r.x[0]), 6)
    1.0
    """
    with contextlib.redirect_stdout(io.StringIO()):
        return solver.solve(raise_error=False)


def dual_bound(
    objective: Objective, A: sp.csc_matrix, l: np.ndarray, u: np.ndarray, y: np.ndarray
) -> float:
    """The Lagrange dual function at ``y``: a lower bound on the QP's optimum for any ``y``.

    Weak duality: for feasible ``x``, ``y+'(Ax - u) <= 0`` and ``y-'(Ax - l)
    <= 0`` (``y+ = max(y, 0)``, ``y- = min(y, 0)``, OSQP's sign convention), so
    ``f(x) >= min_x [f(x) + y'Ax] - u'y+ - l'y-``, and with ``P`` positive
    definite the minimum over ``x`` is closed-form. Multipliers on infinite
    sides are dropped (they would give ``-inf``).

    Parameters
    ----------
    objective : Objective
        ``P`` must be positive definite (it is factorised).
    A : (m, n) sparse matrix
    l, u : (m,) float ndarray
        The QP's constraints ``l <= A x <= u``.
    y : (m,) array-like
        Any multipliers, e.g. OSQP's ``result.y`` (need not be optimal or even
        accurate: the bound is valid for every ``y``).

    Returns
    -------
    float
        A lower bound on the QP's optimal value, ``objective.constant`` included.

    Examples
    --------
    >>> import numpy as np, scipy.sparse as sp
    >>> f = Objective(sp.csc_matrix(2 * np.eye(1)), np.array([-2.0]), 1.0)  # (x - 1)^2
    >>> A, l, u = sp.csc_matrix([[1.0]]), np.array([-np.inf]), np.array([0.5])  # x <= 0.5
    >>> round(dual_bound(f, A, l, u, np.array([1.0])), 12)  # the optimum, 0.25
    0.25
    >>> dual_bound(f, A, l, u, np.array([0.0]))  # a weaker bound
    0.0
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

    Parameters
    ----------
    A : (m, n) sparse matrix
    l, u : (m,) float ndarray
        The constraints ``l <= A x <= u``.
    y : (m,) array-like
        A candidate certificate, e.g. OSQP's ``prim_inf_cert`` (rescaled here).
    radius : (n,) array-like
        A bound on each ``|x_j|`` that every feasible point satisfies.

    Returns
    -------
    bool
        True only when ``y`` proves infeasibility; ``False`` for a zero,
        non-finite or insufficient ``y``.

    Examples
    --------
    >>> import numpy as np, scipy.sparse as sp
    >>> A = sp.csc_matrix([[1.0], [1.0]])  # x >= 1 and x <= 0
    >>> l, u = np.array([1.0, -np.inf]), np.array([np.inf, 0.0])
    >>> certifies_infeasibility(A, l, u, np.array([-1.0, 1.0]), np.array([10.0]))
    True
    >>> certifies_infeasibility(A, l, u, np.array([0.0, 1.0]), np.array([10.0]))
    False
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
