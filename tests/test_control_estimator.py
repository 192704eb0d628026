"""The estimator of eq. (13): error dynamics (15) and the common offset of Lemma 4."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from dpcopt.control import ControlConfig, Desired, PiecewiseLinearReference, simulate
from dpcopt.control.estimator import (
    estimation_error,
    estimation_offset,
    estimator_rate,
    left_null_vector,
)
from dpcopt.control.metrics import run_metrics
from dpcopt.formation.topology import SwitchingTopology, Topology


def _spanning_digraph(k: int, rng: np.random.Generator) -> np.ndarray:
    """A random tree (each agent > 0 uses one earlier agent) plus random extra edges."""
    a = np.zeros((k, k))
    for i in range(1, k):
        a[i, rng.integers(0, i)] = rng.uniform(0.5, 1.5)
    extra = (rng.random((k, k)) < 0.3) & ~np.eye(k, dtype=bool)
    a[extra] = rng.uniform(0.2, 1.0, extra.sum())
    return a


def test_left_null_vector_of_a_rooted_star_is_the_root() -> None:
    lap = Topology(("r", "x", "y"), [[0, 0, 0], [1, 0, 0], [2, 0, 0]]).laplacian()
    np.testing.assert_allclose(left_null_vector(lap), [1.0, 0.0, 0.0])


def test_left_null_vector_closed_form_for_two_agents() -> None:
    # a_12 = p, a_21 = q: w = (q, p) / (p + q) solves w^T L = 0
    p, q = 0.3, 1.2
    lap = np.array([[p, -p], [-q, q]])
    np.testing.assert_allclose(left_null_vector(lap), [q / (p + q), p / (p + q)])


def test_no_spanning_tree_has_no_common_offset() -> None:
    lap = Topology(("a", "b", "c"), [[0, 0, 0], [0, 0, 0], [1, 0, 0]]).laplacian()
    with pytest.raises(ValueError, match="spanning tree"):
        left_null_vector(lap)


def test_rate_is_eq_13_term_by_term() -> None:
    rng = np.random.default_rng(0)
    a = _spanning_digraph(4, rng)
    lap = np.diag(a.sum(1)) - a
    eta, est, vel = rng.normal(size=(3, 4, 2))
    expected = vel + 0.7 * np.array(
        [sum(a[k, l] * ((est[l] - est[k]) - (eta[l] - eta[k])) for l in range(4)) for k in range(4)]
    )
    np.testing.assert_allclose(estimator_rate(vel, est, eta, lap, l0=0.7), expected)


@settings(max_examples=12, deadline=None)
@given(seed=st.integers(0, 10_000), k=st.integers(2, 6), d=st.sampled_from([2, 3]))
def test_simulated_error_follows_eq_15_and_reaches_the_offset(seed: int, k: int, d: int) -> None:
    rng = np.random.default_rng(seed)
    names = tuple(f"v{i}" for i in range(k))
    a = _spanning_digraph(k, rng)
    lap = np.diag(a.sum(1)) - a
    e0 = rng.uniform(-3, 3, (k, d))
    pos = rng.uniform(-20, 20, (k, d))
    ref = PiecewiseLinearReference.waypoints([np.zeros(d)], speed=1.0)
    cfg = ControlConfig(
        names=names,
        position=pos,
        estimate=pos + e0,
        velocity=rng.normal(size=(k, d)),
        desired=Desired(ref, rng.uniform(-5, 5, (k, d))),
        topology=Topology(names, a),
        l0=2.0,
        avoidance=False,
        duration=40.0,
        step=0.02,
        record_every=250,
    )
    run = simulate(cfg)
    err = run.estimation_error()
    # the error does not depend on the motion: closed form at every recorded time
    for i, t in enumerate(run.t):
        np.testing.assert_allclose(err[i], estimation_error(lap, e0, t, l0=2.0), atol=1e-7)
    offset = estimation_offset(lap, e0)
    # Lemma 4: every agent's error tends to w^T eta_tilde(0)
    np.testing.assert_allclose(
        estimation_error(lap, e0, 1e4, l0=2.0), np.broadcast_to(offset, (k, d)), atol=1e-9
    )
    slowest = np.sort(np.linalg.eigvals(lap).real)[1]
    if 2.0 * slowest * 40.0 > 25:  # converged to ~1e-11 relative
        np.testing.assert_allclose(err[-1], np.broadcast_to(offset, (k, d)), atol=1e-6)
    assert run_metrics(run)["estimation_offset_predicted"] == pytest.approx(offset.tolist())


def test_switching_schedule_composes_two_exponentials() -> None:
    names = ("a", "b", "c")
    first = Topology(names, [[0, 0, 0], [1, 0, 0], [0, 1, 0]])
    second = Topology(names, [[0, 1, 0], [0, 0, 1], [1, 0, 0]])
    sched = SwitchingTopology(names, ((0.0, 4.99, first), (5.0, 20.0, second)))
    rng = np.random.default_rng(1)
    pos = rng.uniform(-5, 5, (3, 2))
    e0 = rng.uniform(-2, 2, (3, 2))
    ref = PiecewiseLinearReference.waypoints([(0.0, 0.0)], speed=1.0)
    cfg = ControlConfig(
        names=names,
        position=pos,
        estimate=pos + e0,
        desired=Desired(ref, np.zeros((3, 2))),
        topology=sched,
        pinning=np.zeros(3),
        avoidance=False,
        duration=8.0,
        step=0.01,
    )
    run = simulate(cfg)
    assert run.switches == 1
    mid = estimation_error(first.laplacian(), e0, 5.0, l0=1.0)
    expected = estimation_error(second.laplacian(), mid, 3.0, l0=1.0)
    np.testing.assert_allclose(run.estimation_error()[-1], expected, atol=1e-8)
