"""The gain threshold of eq. (20) (exact form, PAPER_NOTES section 3) and saturation."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from dpcopt.control.law import gamma_threshold, saturate


def _closed_loop_eigs(m: np.ndarray, gamma: float) -> np.ndarray:
    k = len(m)
    gam = np.block([[np.zeros((k, k)), np.eye(k)], [-m, -gamma * m]])
    return np.linalg.eigvals(gam)


def test_directed_four_cycle() -> None:
    lap = np.array([[1, -1, 0, 0], [0, 1, -1, 0], [0, 0, 1, -1], [-1, 0, 0, 1]], float)
    assert gamma_threshold(lap) == pytest.approx(np.sqrt(0.5), rel=1e-9)


def test_undirected_graph_has_threshold_zero() -> None:
    a = np.array([[0, 1, 1], [1, 0, 0], [1, 0, 0]], float)
    assert gamma_threshold(np.diag(a.sum(1)) - a) == 0.0


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 10_000), k=st.integers(3, 6))
def test_threshold_separates_stable_from_unstable(seed: int, k: int) -> None:
    rng = np.random.default_rng(seed)
    a = rng.uniform(0.1, 2.0, (k, k)) * (rng.random((k, k)) < 0.5)
    np.fill_diagonal(a, 0.0)
    for i in range(k):  # a directed cycle keeps a spanning tree
        a[(i + 1) % k, i] = max(a[(i + 1) % k, i], 0.5)
    lap = np.diag(a.sum(1)) - a
    g = gamma_threshold(lap)

    def worst(gamma: float) -> float:
        eig = _closed_loop_eigs(lap, gamma)
        eig = eig[np.argsort(np.abs(eig))][2:]  # drop the double zero of consensus
        return float(eig.real.max())

    assert worst(g * 1.02 + 1e-6) < 0
    if g > 1e-3:
        assert worst(g * 0.98) > -1e-9


def test_saturation_keeps_direction_and_caps_norm() -> None:
    u = np.array([[6.0, 8.0], [0.1, 0.0], [0.0, 0.0]])
    s = saturate(u, 2.0)
    np.testing.assert_allclose(s, [[1.2, 1.6], [0.1, 0.0], [0.0, 0.0]])
    assert saturate(u, None) is u


@settings(max_examples=15, deadline=None)
@given(seed=st.integers(0, 10_000), k=st.integers(2, 6))
def test_agrees_with_the_stability_module_on_laplacians(seed: int, k: int) -> None:
    from dpcopt.formation.stability import analyze
    from dpcopt.formation.topology import Topology

    rng = np.random.default_rng(seed)
    a = rng.uniform(0.1, 2.0, (k, k)) * (rng.random((k, k)) < 0.5)
    np.fill_diagonal(a, 0.0)
    for i in range(1, k):
        a[i, i - 1] = max(a[i, i - 1], 0.3)  # a directed path: a spanning tree
    topo = Topology(tuple(f"v{i}" for i in range(k)), a)
    assert gamma_threshold(topo.laplacian()) == pytest.approx(
        analyze(topo, gamma=1.0).gamma_exact, rel=1e-6, abs=1e-9
    )
