"""LQ cost of eq. (11): J against closed forms, J* against CARE, IPOPT and simulated laws."""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.linalg import expm, solve_continuous_are

from dpcopt.errors import InputError
from dpcopt.formation.lq import lq_cost, lq_optimal, lq_summary, weight_matrix


def _free_response(a: np.ndarray, x0: np.ndarray, t: np.ndarray) -> np.ndarray:
    """``expm(a t) x0`` on a uniform grid, one exact step at a time."""
    step = expm(a * (t[1] - t[0]))
    out = np.empty((t.size, x0.size))
    out[0] = x0
    for i in range(1, t.size):
        out[i] = step @ out[i - 1]
    return out


def pd_run(k1: float, k2: float, p0: float, v0: float, tf: float, n: int):
    """A double integrator under T = -k1 p - k2 v, goal at 0: samples of t, e = -p and T."""
    t = np.linspace(0.0, tf, n)
    states = _free_response(np.array([[0.0, 1.0], [-k1, -k2]]), np.array([p0, v0]), t)
    thrust = -k1 * states[:, 0] - k2 * states[:, 1]
    return t, -states[:, 0][:, None, None], thrust[:, None, None]


def moment(n: int, tf: float) -> float:
    """int_0^tf t^n e^{-2t} dt in closed form."""
    tail = sum((2 * tf) ** j / math.factorial(j) for j in range(n + 1))
    return math.factorial(n) / 2 ** (n + 1) * (1 - math.exp(-2 * tf) * tail)


# -- J ------------------------------------------------------------------------


@pytest.mark.parametrize("tf", [1.0, 5.0])
@pytest.mark.parametrize("q, f", [(1.0, 1.0), (3.0, 0.5)])
def test_cost_of_a_critically_damped_double_integrator(tf, q, f):
    # k1 = 1, k2 = 2 from p0 = 1, v0 = 0: p = (1 + t) e^-t, T = (t - 1) e^-t
    t, e, thrust = pd_run(1.0, 2.0, 1.0, 0.0, tf, 401)
    i0, i1, i2 = (moment(k, tf) for k in range(3))
    exact = 0.5 * (q * (i0 + 2 * i1 + i2) + f * (i0 - 2 * i1 + i2))
    assert np.allclose(thrust[:, 0, 0], (t - 1) * np.exp(-t))
    assert lq_cost(t, e, thrust, Q=q, F=f, rule="simpson") == pytest.approx(exact, rel=1e-8)
    assert lq_cost(t, e, thrust, Q=q, F=f) == pytest.approx(exact, rel=1e-4)
    assert lq_cost(t, e, thrust, Q=q, F=f, rule="trapezoid") == pytest.approx(exact, rel=1e-4)


def test_cost_with_coupled_weights_in_two_dimensions():
    # e = (cos t, sin t), T = -e: e'Qe = 2 + sin 2t, T'FT = 1 + sin(2t) / 2
    tf, n = 4.0, 801
    t = np.linspace(0.0, tf, n)
    e = np.stack([np.cos(t), np.sin(t)], axis=1)[:, None, :]
    Q, F = [[2.0, 1.0], [1.0, 2.0]], [[1.0, 0.5], [0.5, 1.0]]
    exact = 0.5 * (3 * tf + 0.75 * (1 - math.cos(2 * tf)))
    assert lq_cost(t, e, -e, Q=Q, F=F, rule="simpson") == pytest.approx(exact, rel=1e-10)
    # two identical agents cost twice as much
    both = np.concatenate([e, e], axis=1)
    assert lq_cost(t, both, -both, Q=Q, F=F, rule="simpson") == pytest.approx(2 * exact, rel=1e-10)


def test_linear_rule_is_exact_for_piecewise_linear_data():
    t = np.array([0.0, 0.5, 2.0])
    e = np.array([0.0, 1.0, -1.0])[:, None, None]
    # int of the interpolant squared: 0.5 * 1/3 + 1.5 * (1 + 1 - 1) / 3
    assert lq_cost(t, e, np.zeros_like(e), Q=2.0) == pytest.approx(0.5 / 3 + 1.5 / 3, rel=1e-14)


def test_weights_and_samples_are_validated():
    t = np.linspace(0, 1, 3)
    e = np.zeros((3, 1, 2))
    assert weight_matrix([1.0, 2.0], 2, name="Q", definite=True).tolist() == [[1, 0], [0, 2]]
    for bad in ([[1, 2], [0, 1]], [[1, 0], [0, -1]], [1, 2, 3], math.nan):
        with pytest.raises(InputError):
            lq_cost(t, e, e, Q=bad)
    with pytest.raises(InputError, match="positive definite") as info:
        lq_optimal(t, e, e, F=[[1, 0], [0, 0]])
    assert info.value.key == "F"
    with pytest.raises(InputError, match="increasing"):
        lq_cost([0, 1, 1], e, e)
    with pytest.raises(InputError, match="shape"):
        lq_cost(t, e[:, 0], e[:, 0])
    with pytest.raises(InputError, match="shape"):
        lq_cost(t, e, np.zeros((3, 2, 2)))
    with pytest.raises(InputError, match="simpson"):
        lq_cost(np.linspace(0, 1, 4), np.zeros((4, 1, 1)), np.zeros((4, 1, 1)), rule="simpson")
    with pytest.raises(InputError, match="rule"):
        lq_cost(t, e, e, rule="midpoint")
    with pytest.raises(InputError, match="method"):
        lq_optimal(t, e, e, method="guess")


# -- J* -----------------------------------------------------------------------


def test_optimum_over_a_long_horizon_is_the_infinite_horizon_lqr_value():
    x0 = np.array([1.0, -0.5])
    a, b = np.array([[0.0, 1.0], [0.0, 0.0]]), np.array([[0.0], [1.0]])
    q, f = 2.0, 0.5
    p = solve_continuous_are(a, b, np.diag([q, 0.0]), np.array([[f]]))
    t, e, thrust = pd_run(1.0, 2.0, *x0, tf=30.0, n=3001)
    assert lq_optimal(t, e, thrust, Q=q, F=f) == pytest.approx(0.5 * x0 @ p @ x0, rel=1e-4)


def test_the_lqr_law_is_optimal_and_other_laws_are_not():
    a, b = np.array([[0.0, 1.0], [0.0, 0.0]]), np.array([[0.0], [1.0]])
    gains = (b.T @ solve_continuous_are(a, b, np.diag([1.0, 0.0]), np.eye(1))).ravel()
    t, e, thrust = pd_run(*gains, 1.0, 0.0, tf=25.0, n=2501)
    ratio = lq_cost(t, e, thrust) / lq_optimal(t, e, thrust)
    assert 1.0 <= ratio < 1.0 + 1e-6
    t, e, thrust = pd_run(4.0, 1.0, 1.0, 0.0, tf=25.0, n=2501)
    assert lq_cost(t, e, thrust) / lq_optimal(t, e, thrust) > 5.0


@settings(max_examples=15, deadline=None)
@given(
    st.floats(0.2, 6.0),
    st.floats(0.2, 6.0),
    st.floats(-2.0, 2.0),
    st.floats(-2.0, 2.0),
    st.floats(0.2, 5.0),
)
def test_optimum_never_exceeds_the_cost_of_a_simulated_pd_law(k1, k2, p0, v0, q):
    t, e, thrust = pd_run(k1, k2, p0, v0, tf=6.0, n=301)
    cost, best = lq_cost(t, e, thrust, Q=q), lq_optimal(t, e, thrust, Q=q)
    assert best <= cost * (1 + 1e-8) + 1e-12
    # J* depends on the initial state only, not on the law (up to the sampling)
    reference = lq_optimal(*pd_run(1.0, 1.0, p0, v0, tf=6.0, n=301), Q=q)
    assert best == pytest.approx(reference, rel=2e-3, abs=1e-6)


@settings(max_examples=15, deadline=None)
@given(st.integers(0, 2**31), st.integers(1, 3), st.sampled_from([1, 2, 3]))
def test_optimum_never_exceeds_the_cost_of_any_sampled_history(seed, k, d):
    # arbitrary smooth error and thrust histories stand for laws with switching, saturation ...
    rng = np.random.default_rng(seed)
    t = np.linspace(0.0, 3.0, 61)
    freq = rng.uniform(0.2, 3.0, size=(4, k, d))
    amp = rng.normal(size=(4, k, d))
    e = amp[0] * np.cos(freq[0] * t[:, None, None]) + amp[1] * np.sin(freq[1] * t[:, None, None])
    u = amp[2] * np.cos(freq[2] * t[:, None, None]) + amp[3] * np.sin(freq[3] * t[:, None, None])
    m = rng.normal(size=(d, d))
    Q, F = m @ m.T + 0.1 * np.eye(d), np.diag(rng.uniform(0.2, 2.0, d))
    cost, best = lq_cost(t, e, u, Q=Q, F=F), lq_optimal(t, e, u, Q=Q, F=F)
    assert 0 <= best <= cost * (1 + 1e-8)


def test_riccati_and_ipopt_agree():
    rng = np.random.default_rng(3)
    t = np.linspace(0.0, 2.0, 41)
    e = np.cumsum(rng.normal(size=(41, 2, 2)), axis=0) * 0.1
    u = rng.normal(size=(41, 2, 2))
    Q, F = [[2.0, 0.5], [0.5, 1.0]], [[1.0, 0.2], [0.2, 0.5]]
    riccati = lq_optimal(t, e, u, Q=Q, F=F, rtol=1e-11)
    opti = lq_optimal(t, e, u, Q=Q, F=F, method="opti")
    assert riccati <= opti * (1 + 1e-9)  # IPOPT's thrust is restricted: an upper bound
    assert riccati == pytest.approx(opti, rel=1e-6)
    assert riccati < lq_cost(t, e, u, Q=Q, F=F)


def test_optimum_is_zero_when_nothing_is_to_be_done():
    t = np.linspace(0.0, 1.0, 5)
    zero = np.zeros((5, 2, 2))
    assert lq_optimal(t, zero, zero) == 0.0
    assert (
        lq_summary(SimpleNamespace(t=t, estimate=zero, desired=zero, control=zero))["lq_ratio"]
        == 1.0
    )


# -- the simulate --lq interface ----------------------------------------------------


def test_summary_of_a_formation_tracking_a_circle():
    # three agents on a circle of radius 2, an estimator offset that has converged, PD tracking
    # with feed-forward of the reference acceleration: a law the optimum must beat
    n, tf, w = 1201, 12.0, 0.5
    t = np.linspace(0.0, tf, n)
    offsets = np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]])
    ref = 2.0 * np.stack([np.cos(w * t), np.sin(w * t)], axis=1)
    desired = ref[:, None, :] + offsets[None]
    acc = -(w**2) * ref
    # error dynamics e'' = -k1 e - k2 e' in closed form, e = desired - position, e(0) = (1, -1)
    k1, k2 = 2.0, 1.5
    a = np.array([[0.0, 1.0], [-k1, -k2]])
    z = _free_response(a, np.array([1.0, 0.0]), t)  # (e, e') per unit error
    err = z[:, 0][:, None, None] * np.array([1.0, -1.0])
    err_dot = z[:, 1][:, None, None] * np.array([1.0, -1.0])
    position = desired - err
    err_acc = -k1 * err - k2 * err_dot
    control = np.broadcast_to(acc[:, None, :] - err_acc, desired.shape)  # T = eta_d'' - e''
    estimate = position + np.array([0.3, -0.2])  # converged estimator: a common offset
    sim = SimpleNamespace(
        t=t, position=position, velocity=None, estimate=estimate, desired=desired, control=control
    )
    s = lq_summary(sim, Q=1.0, F=1.0)
    assert set(s) == {"lq_cost", "lq_optimal", "lq_ratio", "lq_horizon"}
    assert s["lq_horizon"] == tf
    assert s["lq_ratio"] > 1.0
    assert s["lq_cost"] == pytest.approx(s["lq_ratio"] * s["lq_optimal"])
    assert s["lq_cost"] == pytest.approx(lq_cost(t, desired - estimate, control))
