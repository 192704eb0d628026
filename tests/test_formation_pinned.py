"""The pinned loop on L + B (what dpcopt.control runs) against the consensus loop on L.

Each threshold is checked by an independent bisection on the largest real part
of the eigenvalues of the closed-loop matrix, formed here from scratch.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from dpcopt.control.law import gamma_threshold
from dpcopt.errors import InputError
from dpcopt.formation.stability import analyze
from dpcopt.formation.topology import Topology

CYCLE = Topology(tuple("abcd"), np.roll(np.eye(4), 1, axis=1))


def _max_real(m: np.ndarray, gamma: float, beta: float = 0.0) -> float:
    k = m.shape[0]
    big = np.zeros((2 * k, 2 * k))
    big[:k, k:] = np.eye(k)
    big[k:, :k] = -m
    big[k:, k:] = -gamma * m - beta * np.eye(k)
    return float(np.linalg.eigvals(big).real.max())


def _bisect(m: np.ndarray, *, beta: float = 0.0) -> float:
    """Smallest gain with every eigenvalue of [[0, I], [-M, -g M - beta I]] in Re < 0."""
    lo, hi = 0.0, 1.0
    while _max_real(m, hi, beta) >= 0:
        lo, hi = hi, 2 * hi
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if _max_real(m, mid, beta) < 0 else (mid, hi)
    return hi


def test_directed_cycle_with_one_pinned_agent_has_two_different_thresholds():
    r = analyze(CYCLE, gamma=0.6, pinning=[1, 0, 0, 0])
    m = CYCLE.laplacian() + np.diag([1.0, 0, 0, 0])
    assert r.gamma_exact == pytest.approx(math.sqrt(2) / 2, rel=1e-9)
    assert r.pinned.gamma_exact == pytest.approx(_bisect(m), abs=1e-7)
    assert r.pinned.gamma_numeric == pytest.approx(r.pinned.gamma_exact, rel=1e-7)
    assert round(r.pinned.gamma_exact, 3) == 0.543  # the number, by another route
    # between the two thresholds: the controller's loop is stable, consensus is not
    assert r.pinned.stable and not r.stable
    assert r.pinned.max_real == pytest.approx(_max_real(m, 0.6), abs=1e-9)
    assert r.pinned.reached and r.pinned.pinned_agents == ("a",)


def test_pinned_threshold_agrees_with_the_controllers_own():
    pin = np.array([2.0, 0, 0, 0])
    r = analyze(CYCLE, pinning=pin)
    assert r.pinned.gamma_exact == pytest.approx(
        gamma_threshold(CYCLE.laplacian() + np.diag(pin)), rel=1e-9
    )


def test_unreached_agent_leaves_the_pinned_loop_without_threshold():
    # b and c use only each other: a's pinning never reaches them
    t = Topology(("a", "b", "c"), [[0, 0, 0], [0, 0, 1], [0, 1, 0]])
    p = analyze(t, gamma=1.0, pinning=[1, 0, 0]).pinned
    assert not p.reached and not p.stable
    assert p.gamma_exact is None and p.gamma_numeric is None
    assert np.count_nonzero(p.mu == 0) == 1


def test_pinning_of_the_wrong_shape_is_bad_input():
    with pytest.raises(InputError, match="pinning"):
        analyze(CYCLE, pinning=[1, 0])
    with pytest.raises(InputError, match="pinning"):
        analyze(CYCLE, pinning=[1, 0, -1, 0])


def test_no_pinning_no_pinned_report_and_json_says_so():
    assert analyze(CYCLE).pinned is None
    d = analyze(CYCLE, gamma=1.0, pinning=[1, 0, 0, 0]).to_dict()
    assert d["pinned"]["loop"] == "L + B" and d["pinned"]["stable"] is True
    assert len(d["pinned"]["eigenvalues"]) == 8


@settings(max_examples=40, deadline=None)
@given(
    st.integers(2, 6).flatmap(
        lambda k: st.tuples(
            st.lists(st.sampled_from([0.0, 0.0, 0.5, 1.0, 2.0]), min_size=k * k, max_size=k * k),
            st.lists(st.sampled_from([0.0, 0.0, 1.0, 3.0]), min_size=k, max_size=k),
            st.sampled_from([0.0, 0.0, 0.7]),
        )
    )
)
def test_pinned_threshold_matches_an_eigenvalue_bisection(data):
    weights, pin, beta = data
    k = len(pin)
    a = np.array(weights).reshape(k, k)
    np.fill_diagonal(a, 0.0)
    t = Topology(tuple(f"v{i}" for i in range(k)), a)
    r = analyze(t, gamma=1.0, beta=beta, pinning=pin)
    m = t.laplacian() + np.diag(pin)
    reached = bool(np.all(np.abs(np.linalg.eigvals(m)) > 1e-9))
    assert r.pinned.reached == reached
    assume(reached)
    expected = _bisect(m, beta=beta)
    assert r.pinned.gamma_exact == pytest.approx(expected, abs=1e-6 * max(1.0, expected))
    assert r.pinned.gamma_numeric == pytest.approx(expected, abs=1e-6 * max(1.0, expected))
