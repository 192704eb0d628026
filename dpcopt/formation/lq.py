"""The energy cost J of eq. (11) on a finite horizon, and the optimum J* it is measured against.

``J = 1/2 sum_k int_0^tf ( e_k^T Q e_k + T_k^T F T_k ) dt`` with
``e_k = eta_kd - eta_hat_k`` and the applied thrust ``T_k`` (PAPER_NOTES
section 4), from a sampled trajectory. Both numbers are computed with CasADi.

**J** (:func:`lq_cost`): the integrand is a CasADi function mapped over the
samples; ``rule="linear"`` (default) is the exact integral of the piecewise
linear interpolation of the samples (Simpson on each interval, with the
midpoint of the interpolant), ``"trapezoid"`` and ``"simpson"`` (composite,
uniform grid, even number of intervals) integrate the samples.

**J*** (:func:`lq_optimal`): the least cost of any thrust history for the
same initial state, horizon and dynamics. Per agent, ``d2 eta_hat_k / dt2 =
T_k + w_k(t)`` where ``w_k`` is the derivative of the estimator's correction
``-l0 [(L x I) (eta_hat - eta)]_k``; by eq. (15) the estimation error evolves
on its own, whatever the thrust, so ``w_k`` is a signal independent of the
control, like the reference ``eta_kd(t)``. Changing the thrust from the
simulated ``T_k`` to ``T_k + dT_k`` therefore changes the error to
``e_k + delta_k`` with ``delta_k'' = -dT_k``, ``delta_k(0) = delta_k'(0) = 0``,
and J* is an LQ tracking problem in ``delta`` driven by the sampled ``e_k``
and ``T_k`` (linearly interpolated) alone: no derivative of the data is
needed, and the simulated law is a feasible point, so ``J* <= J`` (with
``rule="linear"``) holds by construction, up to the solver's tolerance. The
optimum is centralized and knows the future reference: a lower bound for any
law, distributed or not. Saturation and avoidance do not enter it.

``method="riccati"`` (default) integrates the finite-horizon Riccati equation
and its affine terms backwards, as one CasADi function (RK4 steps aligned
with the samples, mapped over the intervals with ``mapaccum``; the steps are
doubled until J* settles to ``rtol``): ``J* = q(0)`` for the value
``V(x, t) = x'Px/2 + s'x + q`` at ``x = 0``, where, per agent, with ``x =
(delta, delta')``, ``A = [[0, I], [0, 0]]``, ``B = [0; -I]``, ``C = [I, 0]``,
``c = (0, T_k)`` and ``G = B F^-1 B'``::

    -P' = C'QC - PGP + PA + A'P          P(t_f) = 0   (the same for every agent)
    -s' = (A - GP)' s + P c + C'Q e_k     s(t_f) = 0
    -q' = e_k'Q e_k / 2 - s'G s / 2 + s'c q(t_f) = 0  (summed over the agents)

``method="opti"`` solves the same
problem as a QP with CasADi Opti and IPOPT (thrust piecewise linear on the
sample grid, cost integrated exactly: an upper bound on J*; slow, for checking:
the tests require the two to agree).

Examples
--------
A single agent at rest one metre from its goal, held still for 1 s, pays only
the error term; the optimum moves it:

>>> import numpy as np
>>> t = np.linspace(0.0, 1.0, 11)
>>> e, T = np.ones((11, 1, 1)), np.zeros((11, 1, 1))
>>> round(lq_cost(t, e, T), 6)
0.5
>>> bool(lq_optimal(t, e, T) < lq_cost(t, e, T))
True
"""

from __future__ import annotations

import math
from typing import Any, Literal

import casadi as ca
import numpy as np

from dpcopt.errors import InputError

__all__ = ["lq_cost", "lq_optimal", "lq_summary", "weight_matrix"]

Rule = Literal["linear", "trapezoid", "simpson"]
Method = Literal["riccati", "opti"]


def weight_matrix(value: Any, d: int, *, name: str, definite: bool) -> np.ndarray:
    """``None`` -> identity; a number -> that times I; ``(d,)`` -> diagonal; ``(d, d)`` as is.

    Checked symmetric and positive definite (``definite``) or semidefinite.

    Parameters
    ----------
    value : None, float, array_like of shape (d,) or (d, d)
        The weight as given.
    d : int
        The dimension.
    name : str
        Its name (``"Q"`` or ``"F"``), the key of errors.
    definite : bool
        Require positive definite (else semidefinite).

    Returns
    -------
    numpy.ndarray
        The symmetrized matrix ``(m + m.T) / 2``, shape ``(d, d)``.

    Raises
    ------
    InputError
        A wrong shape, a non-finite or non-symmetric matrix, or one that is not
        positive (semi)definite.

    Examples
    --------
    >>> weight_matrix(2.0, 2, name="Q", definite=True).tolist()
    [[2.0, 0.0], [0.0, 2.0]]
    """
    if value is None:
        return np.eye(d)
    m = np.asarray(value, dtype=float)
    if m.ndim == 0:
        m = float(m) * np.eye(d)
    elif m.ndim == 1 and m.shape == (d,):
        m = np.diag(m)
    if m.shape != (d, d):
        raise InputError(
            f"expected a number, ({d},) or ({d}, {d})", key=name, value=np.shape(value)
        )
    if not np.all(np.isfinite(m)) or not np.allclose(m, m.T, rtol=1e-12, atol=0.0):
        raise InputError("expected a finite symmetric matrix", key=name, value=m.tolist())
    low = float(np.linalg.eigvalsh(0.5 * (m + m.T)).min())
    if low < 0 or (definite and low <= 0):
        what = "positive definite" if definite else "positive semidefinite"
        raise InputError(f"expected a {what} matrix", key=name, value=m.tolist())
    return 0.5 * (m + m.T)


def _check_samples(t: Any, error: Any, control: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    t = np.asarray(t, dtype=float)
    e = np.asarray(error, dtype=float)
    u = np.asarray(control, dtype=float)
    if t.ndim != 1 or t.size < 2:
        raise InputError("expected at least two sample times", key="t", value=t.shape)
    if not np.all(np.isfinite(t)) or np.any(np.diff(t) <= 0):
        raise InputError(
            "expected finite, strictly increasing times", key="t", value=t[:5].tolist()
        )
    for name, a in (("error", e), ("control", u)):
        if a.ndim != 3 or a.shape[0] != t.size:
            raise InputError(f"expected shape ({t.size}, K, d)", key=name, value=a.shape)
        if not np.all(np.isfinite(a)):
            raise InputError("expected finite values", key=name, value="nan or inf")
    if e.shape != u.shape:
        raise InputError(f"expected the shape of error {e.shape}", key="control", value=u.shape)
    return t, e, u


def _integrand(d: int, Q: np.ndarray, F: np.ndarray) -> ca.Function:
    e, u = ca.SX.sym("e", d), ca.SX.sym("u", d)
    value = 0.5 * (ca.bilin(ca.DM(Q), e, e) + ca.bilin(ca.DM(F), u, u))
    return ca.Function("lq_integrand", [e, u], [value])


def _weights(t: np.ndarray, rule: str) -> np.ndarray:
    h = np.diff(t)
    if rule == "trapezoid":
        w = np.zeros(t.size)
        w[:-1] += h / 2
        w[1:] += h / 2
        return w
    n = t.size - 1
    if n % 2 or not np.allclose(h, h[0], rtol=1e-9, atol=0.0):
        raise InputError(
            "simpson needs a uniform grid with an even number of intervals",
            key="rule",
            value=f"{n} intervals",
        )
    w = np.full(t.size, 2.0)
    w[1::2] = 4.0
    w[0] = w[-1] = 1.0
    return w * h[0] / 3


def lq_cost(
    t: Any,
    error: Any,
    control: Any,
    *,
    Q: Any = None,
    F: Any = None,
    rule: Rule = "linear",
) -> float:
    """J of eq. (11) over ``[t[0], t[-1]]`` from samples ``(n, K, d)`` of ``e_k`` and ``T_k``.

    Parameters
    ----------
    t : array_like
        Sample times (s), ``(n,)``, ``n >= 2``, finite and strictly increasing.
    error : array_like
        ``e_k`` at the samples (m), ``(n, K, d)``.
    control : array_like
        ``T_k`` at the samples (m/s^2), the shape of ``error``.
    Q : None, float or array_like, default None
        The error weight (see :func:`weight_matrix`; semidefinite); None: ``I``.
    F : None, float or array_like, default None
        The thrust weight (semidefinite); None: ``I``.
    rule : {"linear", "trapezoid", "simpson"}, default "linear"
        The quadrature (see the module docstring).

    Returns
    -------
    float
        ``J``, summed over the agents.

    Raises
    ------
    InputError
        Bad samples or weights, an unknown rule, or ``"simpson"`` on a
        non-uniform grid or an odd number of intervals.

    Examples
    --------
    >>> import numpy as np
    >>> t = np.array([0.0, 1.0])
    >>> e = np.array([[[0.0]], [[1.0]]])  # e(t) = t
    >>> lq_cost(t, e, np.zeros_like(e)), lq_cost(t, e, np.zeros_like(e), rule="trapezoid")
    (0.16666666666666666, 0.25)
    """
    t, e, u = _check_samples(t, error, control)
    n, k, d = e.shape
    Q = weight_matrix(Q, d, name="Q", definite=False)
    F = weight_matrix(F, d, name="F", definite=False)
    f = _integrand(d, Q, F).map(n * k)
    at_samples = np.asarray(f(e.reshape(-1, d).T, u.reshape(-1, d).T)).reshape(n, k).sum(axis=1)
    if rule == "linear":
        fm = _integrand(d, Q, F).map((n - 1) * k)
        em = 0.5 * (e[1:] + e[:-1]).reshape(-1, d).T
        um = 0.5 * (u[1:] + u[:-1]).reshape(-1, d).T
        mid = np.asarray(fm(em, um)).reshape(n - 1, k).sum(axis=1)
        h = np.diff(t)
        # Simpson is exact for the quadratic of a linear interpolant on each interval
        return float(np.sum(h / 6 * (at_samples[:-1] + 4 * mid + at_samples[1:])))
    if rule not in ("trapezoid", "simpson"):
        raise InputError("expected linear, trapezoid or simpson", key="rule", value=rule)
    return float(ca.dot(ca.DM(_weights(t, rule)), ca.DM(at_samples)))


def _deviation_dynamics(d: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``A``, ``B``, ``C`` of ``x = (delta, delta')``, ``x' = A x + B dT``, ``delta = C x``."""
    z, i = np.zeros((d, d)), np.eye(d)
    return np.block([[z, i], [z, z]]), np.vstack([z, -i]), np.hstack([i, z])


def _riccati_sweep(d: int, k: int, n: int, Q: np.ndarray, F: np.ndarray, steps: int) -> ca.Function:
    """CasADi function: the backward sweep over ``n - 1`` intervals, ``steps`` RK4 steps each.

    RK4 steps never straddle a sample, where the interpolated data have kinks
    (adaptive solvers crawl over those); inside an interval the data are
    linear in time, so each stage sees them exactly.
    """
    A, B, C = _deviation_dynamics(d)
    A, C, G, Qd = ca.DM(A), ca.DM(C), ca.DM(B @ np.linalg.solve(F, B.T)), ca.DM(Q)
    size = 4 * d * d + 2 * d * k + 1
    x, E, U = ca.SX.sym("x", size), ca.SX.sym("E", d, k), ca.SX.sym("U", d, k)
    P = ca.reshape(x[: 4 * d * d], 2 * d, 2 * d)
    S = ca.reshape(x[4 * d * d : -1], 2 * d, k)  # one affine term per agent (decoupled)
    c = ca.vertcat(ca.SX.zeros(d, k), U)
    # the backward equations in reversed time tau = t_f - t (module docstring)
    dP = C.T @ Qd @ C - P @ G @ P + P @ A + A.T @ P
    dS = (A - G @ P).T @ S + P @ c + C.T @ Qd @ E
    dq = 0.5 * ca.sum1(ca.sum2(E * (Qd @ E))) - 0.5 * ca.sum1(ca.sum2(S * (G @ S)))
    dq += ca.sum1(ca.sum2(S * c))
    rhs = ca.Function("lq_rhs", [x, E, U], [ca.vertcat(ca.vec(dP), ca.vec(dS), dq)])

    x0, H = ca.MX.sym("x", size), ca.MX.sym("h")
    E0, E1, U0, U1 = (ca.MX.sym(name, d, k) for name in ("E0", "E1", "U0", "U1"))
    dt, X = H / steps, x0
    for j in range(steps):
        at = [(j + f) / steps for f in (0.0, 0.5, 1.0)]  # 0 at the interval's start, 1 at its end
        Es = [E0 + a * (E1 - E0) for a in at]
        Us = [U0 + a * (U1 - U0) for a in at]
        k1 = rhs(X, Es[0], Us[0])
        k2 = rhs(X + dt / 2 * k1, Es[1], Us[1])
        k3 = rhs(X + dt / 2 * k2, Es[1], Us[1])
        k4 = rhs(X + dt * k3, Es[2], Us[2])
        X = X + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    step = ca.Function("lq_step", [x0, H, E0, E1, U0, U1], [X]).expand()  # SX: faster VM
    return step.mapaccum("lq_sweep", n - 1)


def _riccati_optimum(
    t: np.ndarray, e: np.ndarray, u: np.ndarray, Q, F, rtol: float
) -> tuple[float, int]:
    n, k, d = e.shape
    h = np.diff(t)
    A, _, C = _deviation_dynamics(d)
    g = np.zeros((2 * d, 2 * d))
    g[d:, d:] = np.linalg.inv(F)
    rho = float(np.abs(np.linalg.eigvals(np.block([[A, -g], [-C.T @ Q @ C, -A.T]]))).max())
    # interval i of the sweep runs in reversed time from sample n-1-i to n-2-i
    er, ur = e[::-1].transpose(2, 0, 1), u[::-1].transpose(2, 0, 1)  # (d, n, k)
    args = [h[::-1][None, :]] + [
        a[:, lo : lo + n - 1, :].reshape(d, -1) for a in (er, ur) for lo in (0, 1)
    ]

    # start at h * rho <= 0.05 and double the steps until two answers agree: rough data
    # (jumps in the thrust) need more steps than the dynamics alone
    steps = max(1, math.ceil(float(h.max()) * rho / 0.05))
    previous = None
    while True:
        sweep = _riccati_sweep(d, k, n, Q, F, steps)
        value = float(np.asarray(sweep(np.zeros(sweep.size1_in(0)), *args))[-1, -1])
        # RK4: the error of the finer answer is about 1/15 of the difference
        if previous is not None and abs(value - previous) <= 15 * rtol * abs(value) + 1e-300:
            return value, steps
        if steps >= 256:
            raise ArithmeticError(f"J* did not settle to rtol {rtol} with 256 RK4 steps per sample")
        previous, steps = value, 2 * steps


def _opti_optimum(t: np.ndarray, e: np.ndarray, u: np.ndarray, Q, F) -> float:
    n, k, d = e.shape
    h = np.diff(t)
    # 4-point Gauss-Legendre on [0, 1]: exact for the degree-6 error term below
    nodes, weights = np.polynomial.legendre.leggauss(4)
    nodes, weights = (nodes + 1) / 2, weights / 2
    Qd, Fd = ca.DM(Q), ca.DM(F)
    opti = ca.Opti()
    total = 0
    for agent in range(k):
        thrust = opti.variable(d, n)  # piecewise linear on the sample grid
        p = opti.variable(d, n)
        v = opti.variable(d, n)
        acc = ca.DM(u[:, agent].T) - thrust  # delta'' = T_sim - T, linear in each interval
        opti.subject_to([p[:, 0] == 0, v[:, 0] == 0])
        for i in range(n - 1):
            a0, a1, hi = acc[:, i], acc[:, i + 1], h[i]
            opti.subject_to(v[:, i + 1] == v[:, i] + hi / 2 * (a0 + a1))
            opti.subject_to(p[:, i + 1] == p[:, i] + hi * v[:, i] + hi**2 / 6 * (2 * a0 + a1))
            for x, w in zip(nodes, weights, strict=True):
                s = x * hi
                delta = p[:, i] + v[:, i] * s + a0 * s**2 / 2 + (a1 - a0) * s**3 / (6 * hi)
                err = (1 - x) * e[i, agent] + x * e[i + 1, agent] + delta
                push = (1 - x) * thrust[:, i] + x * thrust[:, i + 1]
                total += 0.5 * hi * w * (ca.bilin(Qd, err, err) + ca.bilin(Fd, push, push))
    opti.minimize(total)
    opti.solver("ipopt", {"print_time": False}, {"print_level": 0, "sb": "yes", "tol": 1e-12})
    return float(opti.solve().value(total))


def lq_optimal(
    t: Any,
    error: Any,
    control: Any,
    *,
    Q: Any = None,
    F: Any = None,
    method: Method = "riccati",
    rtol: float = 1e-9,
) -> float:
    """J*: the least J of any thrust for the same initial state, horizon and dynamics.

    ``error`` and ``control`` are the simulated ``e_k`` and ``T_k``, ``(n, K,
    d)``; see the module docstring for the problem solved. ``rtol``
    (Riccati): the RK4 steps, aligned with the samples, are doubled until two
    successive values of J* agree to ``rtol``.

    Parameters
    ----------
    t : array_like
        Sample times (s), ``(n,)``, ``n >= 2``, finite and strictly increasing.
    error : array_like
        The simulated ``e_k`` (m), ``(n, K, d)``.
    control : array_like
        The simulated ``T_k`` (m/s^2), the shape of ``error``.
    Q : None, float or array_like, default None
        The error weight (semidefinite); None: ``I``.
    F : None, float or array_like, default None
        The thrust weight (positive definite); None: ``I``.
    method : {"riccati", "opti"}, default "riccati"
        How J* is computed (see the module docstring).
    rtol : float, default 1e-9
        The Riccati sweep's tolerance, in ``[1e-15, 1)``; unused by ``"opti"``.

    Returns
    -------
    float
        ``J*``, summed over the agents.

    Raises
    ------
    InputError
        Bad samples, weights, ``method`` or ``rtol``.
    ArithmeticError
        When the Riccati sweep does not settle with 256 RK4 steps per sample.

    Examples
    --------
    >>> import numpy as np
    >>> t = np.linspace(0.0, 2.0, 5)
    >>> e, T = np.zeros((5, 2, 2)), np.ones((5, 2, 2))  # exact tracking of a reference at 1 m/s2
    >>> J, J_star = lq_cost(t, e, T), lq_optimal(t, e, T)
    >>> round(J, 6), bool(0 < J_star < J)  # the optimum lags a little to save thrust
    (4.0, True)
    """
    t, e, u = _check_samples(t, error, control)
    d = e.shape[2]
    Q = weight_matrix(Q, d, name="Q", definite=False)
    F = weight_matrix(F, d, name="F", definite=True)
    if method == "riccati":
        if not (isinstance(rtol, (int, float)) and 1e-15 <= rtol < 1):
            raise InputError("expected a number in [1e-15, 1)", key="rtol", value=rtol)
        return _riccati_optimum(t, e, u, Q, F, float(rtol))[0]
    if method == "opti":
        return _opti_optimum(t, e, u, Q, F)
    raise InputError("expected riccati or opti", key="method", value=method)


def lq_summary(sim: Any, *, Q: Any = None, F: Any = None) -> dict[str, float | None]:
    """``lq_cost``, ``lq_optimal``, ``lq_ratio`` = J / J* and ``lq_horizon`` = t_f of a simulation.

    ``sim`` has ``t`` ``(n,)`` and ``estimate`` (eta_hat), ``desired``
    (eta_kd(t)) and ``control`` (the applied T_k), each ``(n, K, d)``.
    ``lq_ratio`` is None when J* is 0 and J is not (1 when both are).

    Parameters
    ----------
    sim : SimulationResult or alike
        Anything with those four arrays.
    Q : None, float or array_like, default None
        The error weight; None: ``I``.
    F : None, float or array_like, default None
        The thrust weight (positive definite); None: ``I``.

    Returns
    -------
    dict of str to float or None
        ``lq_cost`` (J, rule ``"linear"``), ``lq_optimal`` (J*, Riccati),
        ``lq_ratio`` and ``lq_horizon`` (s).

    Raises
    ------
    InputError
        Bad arrays or weights (see :func:`lq_cost` and :func:`lq_optimal`).

    Examples
    --------
    >>> import numpy as np
    >>> from types import SimpleNamespace
    >>> n = 21; t = np.linspace(0.0, 2.0, n)
    >>> sim = SimpleNamespace(t=t, estimate=np.zeros((n, 1, 2)), desired=np.ones((n, 1, 2)),
    ...                       control=np.zeros((n, 1, 2)))
    >>> s = lq_summary(sim)
    >>> s["lq_cost"], s["lq_horizon"], s["lq_ratio"] > 1
    (2.0, 2.0, True)
    """
    t = np.asarray(sim.t, dtype=float)
    error = np.asarray(sim.desired, dtype=float) - np.asarray(sim.estimate, dtype=float)
    control = np.asarray(sim.control, dtype=float)
    cost = lq_cost(t, error, control, Q=Q, F=F)
    optimum = lq_optimal(t, error, control, Q=Q, F=F)
    if optimum > 0:
        ratio: float | None = cost / optimum
    else:
        ratio = 1.0 if cost == 0 else None
    return {
        "lq_cost": cost,
        "lq_optimal": optimum,
        "lq_ratio": ratio,
        "lq_horizon": float(t[-1] - t[0]),
    }
