"""From pair extra costs to a bound on the team: the weighted dependency graph (WDG).

Let ``L_k`` be agent ``k``'s optimum alone and ``Delta_kl = J*_kl - L_k - L_l``
the extra cost pair ``(k, l)`` must pay (:mod:`dpcopt.bounds.pair`). In every
team plan, the extras ``e_k = cost_k - L_k`` satisfy

    e_k >= 0   and   e_k + e_l >= Delta_kl   for every pair computed,

because the plan restricted to ``k`` and ``l`` is a plan of the pair. Hence

    OPT - sum_k L_k  >=  min { sum_k e_k : e >= 0, e_k + e_l >= Delta_kl }

(validity: the true extras are feasible for the minimisation). This is the
edge-weighted minimum vertex cover of Li et al. (IJCAI 2019, WDG). Any
relaxation of it is also a valid bound; we solve

- its LP relaxation (always valid; by LP duality it equals the best
  *fractional matching* ``max sum y_kl Delta_kl`` with ``sum_l y_kl <= 1``,
  the other combination named in the issue, so one LP covers both);
- under the ``time`` rule, where costs and so extras are integers, the
  integer programme itself (HiGHS via scipy, time-limited; if it does not
  finish, the LP value is used).

A pair that was skipped contributes no row (``Delta = 0``): still valid.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["vertex_cover_bound"]


def vertex_cover_bound(
    k_count: int,
    deltas: dict[tuple[int, int], float],
    *,
    integral: bool,
    time_limit: float | None = 5.0,
) -> float:
    """``min sum e`` s.t. ``e_k + e_l >= Delta_kl``, ``e >= 0`` (integer ``e`` if ``integral``).

    Returns ``inf`` when some ``Delta`` is infinite (a pair with no joint
    plan: no team plan either).

    Parameters
    ----------
    k_count : int
        The number of agents ``K``.
    deltas : dict
        ``{(k, l): Delta_kl}``: each computed pair's extra cost (pairs with
        ``Delta <= 1e-9`` add no row).
    integral : bool
        Also solve the integer programme (valid when costs are integers: ``time``).
    time_limit : float or None, default 5.0
        Seconds for the integer programme (``None``: no limit); when it does not finish,
        its dual bound or the LP value is used.

    Returns
    -------
    float
        A lower bound on the team's total extra, ``>= 0``: the LP value less ``1e-7``,
        or the integer programme's value when it is larger; ``0.0`` without rows,
        ``inf`` when some ``Delta`` is infinite.

    Examples
    --------
    >>> round(vertex_cover_bound(3, {(0, 1): 2.0, (1, 2): 2.0, (0, 2): 2.0}, integral=False), 6)
    3.0
    >>> vertex_cover_bound(3, {(0, 1): 1.0, (1, 2): 1.0, (0, 2): 1.0}, integral=True)
    2.0
    >>> vertex_cover_bound(2, {(0, 1): float("inf")}, integral=False)
    inf
    """
    rows = {p: d for p, d in deltas.items() if d > 1e-9}
    if any(math.isinf(d) for d in rows.values()):
        return math.inf
    if not rows:
        return 0.0
    from scipy.optimize import Bounds, LinearConstraint, linprog, milp
    from scipy.sparse import coo_matrix

    n = len(rows)
    r = np.repeat(np.arange(n), 2)
    c = np.array([i for p in rows for i in p])
    a = coo_matrix((np.ones(2 * n), (r, c)), shape=(n, k_count)).tocsr()
    rhs = np.array(list(rows.values()))
    lp = linprog(np.ones(k_count), A_ub=-a, b_ub=-rhs, bounds=(0, None), method="highs")
    best = float(lp.fun) - 1e-7 if lp.status == 0 else 0.0
    if integral:
        options = {} if time_limit is None else {"time_limit": float(time_limit)}
        ip = milp(
            np.ones(k_count),
            constraints=LinearConstraint(a, lb=np.ceil(rhs - 1e-6), ub=np.inf),
            integrality=np.ones(k_count),
            bounds=Bounds(0, np.inf),
            options=options,
        )
        if ip.status == 0:  # proved optimal
            best = max(best, float(ip.fun))
        elif getattr(ip, "mip_dual_bound", None) is not None:
            best = max(best, float(ip.mip_dual_bound))
    return max(best, 0.0)
