"""Stability thresholds: closed forms against eigenvalue bisection, known cases, beta > 0."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.optimize import linear_sum_assignment

from dpcopt.errors import InputError
from dpcopt.formation.spectrum import (
    closed_loop_matrix,
    exact_threshold,
    hurwitz_stable,
    laplacian_spectrum,
    numeric_threshold,
    paper_threshold,
    sigma_pairs,
)
from dpcopt.formation.stability import analyze, default_gain
from dpcopt.formation.switching import SWITCHING_NOTE, analyze_switching
from dpcopt.formation.topology import SwitchingTopology, Topology


def _names(k: int) -> tuple[str, ...]:
    return tuple(f"v{i}" for i in range(k))


def random_digraph(k: int, seed: int, *, extra: float = 1.0, tree: bool = True) -> Topology:
    """A random weighted digraph; with ``tree``, a random spanning tree is planted first."""
    rng = np.random.default_rng(seed)
    a = np.zeros((k, k))
    order = rng.permutation(k)
    if tree:
        for i in range(1, k):
            a[order[i], order[rng.integers(0, i)]] = rng.uniform(0.2, 3.0)
    m = int(extra * k)
    ks, ls = rng.integers(0, k, m), rng.integers(0, k, m)
    keep = ks != ls
    a[ks[keep], ls[keep]] = rng.uniform(0.2, 3.0, keep.sum())
    return Topology(_names(k), a)


def directed_cycle(k: int, weight: float = 1.0) -> Topology:
    return Topology(_names(k), weight * np.roll(np.eye(k), 1, axis=1))


def max_mismatch(a: np.ndarray, b: np.ndarray) -> float:
    """Largest distance in the best one-to-one matching of two multisets of complex numbers."""
    assert a.shape == b.shape
    cost = np.abs(a[:, None] - b[None, :])
    rows, cols = linear_sum_assignment(cost)
    return float(cost[rows, cols].max()) if a.size else 0.0


graphs = st.builds(
    random_digraph,
    st.integers(2, 12),
    st.integers(0, 2**31),
    extra=st.sampled_from([0.0, 0.5, 1.0, 2.0]),
)


# -- known cases ---------------------------------------------------------------


def test_directed_four_cycle_thresholds():
    r = analyze(directed_cycle(4), gamma=1.0)
    assert r.gamma_exact == pytest.approx(math.sqrt(2) / 2, rel=1e-12)
    assert r.gamma_paper == pytest.approx(math.sqrt(2), rel=1e-12)
    assert r.gamma_numeric == pytest.approx(math.sqrt(2) / 2, rel=1e-8)
    assert numeric_threshold(directed_cycle(4), method="sigma-formula")[0] == pytest.approx(
        math.sqrt(2) / 2, rel=1e-8
    )
    assert r.spanning_tree and r.stable
    assert analyze(directed_cycle(4), gamma=0.7072).stable
    assert not analyze(directed_cycle(4), gamma=0.7070).stable


def test_paper_conservatism_factor_is_sqrt2_over_sin_theta():
    # a 4-cycle has mu = -1 +/- i: theta = 45 degrees, factor sqrt(2) / sin(45) = 2
    r = analyze(directed_cycle(4))
    assert r.gamma_paper / r.gamma_exact == pytest.approx(2.0, rel=1e-12)


def test_far_complex_eigenvalue_example_of_the_notes():
    mu = np.array([-1 + 10j, -1 - 10j])
    exact = exact_threshold(mu)
    assert exact == pytest.approx(10 / math.sqrt(101), rel=1e-12)
    assert round(exact, 3) == 0.995
    assert paper_threshold(mu) == pytest.approx(math.sqrt(2))
    # the other reading of zeta, sqrt(2 cos(theta) / |mu|), is not sufficient
    theta = math.atan(10.0)
    other = math.sqrt(2 * math.cos(theta) / abs(mu[0]))
    assert round(other, 2) == 0.14
    assert sigma_pairs(mu, other).real.max() > 0
    assert sigma_pairs(mu, 0.994).real.max() > 0 > sigma_pairs(mu, 0.996).real.max()
    assert hurwitz_stable(mu, 0.996) and not hurwitz_stable(mu, 0.994)


@pytest.mark.parametrize("seed", range(4))
def test_undirected_graphs_need_only_a_positive_gain(seed):
    rng = np.random.default_rng(seed)
    k = 8
    pairs = [(i, int(rng.integers(0, i)), float(rng.uniform(0.5, 2))) for i in range(1, k)]
    pairs += [(0, k - 1, 1.0)]
    t = Topology.undirected(_names(k), pairs)
    r = analyze(t, gamma=0.01)
    assert r.gamma_exact == 0.0 and r.gamma_paper == 0.0 and r.gamma_numeric == 0.0
    assert r.stable
    assert not analyze(t, gamma=0.0).stable  # oscillates forever without damping


def test_directed_chain_is_exact_despite_its_defective_laplacian():
    # a directed path has mu = -1 with one Jordan block; LAPACK on the whole matrix
    # would scatter it into a ring of complex values, blocks keep it exact
    k = 25
    a = np.eye(k, k, -1)
    t = Topology(_names(k), a)
    s = laplacian_spectrum(t)
    assert s.num_zero == 1 and np.all(s.nonzero == -1)
    r = analyze(t, gamma=0.01)
    assert r.gamma_exact == 0.0 and r.gamma_paper == 0.0 and r.gamma_numeric == 0.0
    assert r.stable and r.roots == ("v0",)


def test_chain_between_two_components_keeps_its_real_spectrum():
    # source pair -> 12-agent chain -> sink pair: the chain's mu = -1 is one Jordan block
    # that LAPACK cannot peel off the whole matrix; all eigenvalues are real, so 0
    c, names = 12, _names(16)
    a = np.zeros((16, 16))
    a[0, 1] = a[1, 0] = 1.0
    for i in range(2, 2 + c):
        a[i, i - 1] = 1.0
    a[14, 13] = a[14, 15] = a[15, 14] = 1.0
    t = Topology(names, a)
    # np.linalg.eigvals(-t.laplacian()) has imaginary parts ~0.04 here (docs/stability.md)
    r = analyze(t, gamma=0.01)
    assert r.gamma_exact == 0.0 and r.gamma_paper == 0.0 and r.gamma_numeric == 0.0
    assert r.stable and np.all(r.mu.imag == 0)


def test_no_spanning_tree_is_never_stable():
    two_pairs = Topology.undirected(_names(4), [(0, 1), (2, 3)])
    for beta in (0.0, 1.0):
        for gamma in (0.0, 0.5, 1.0, 10.0, 1e3):
            r = analyze(two_pairs, gamma=gamma, beta=beta)
            assert not r.spanning_tree and not r.stable
            assert r.gamma_exact is None and r.gamma_paper is None and r.gamma_numeric is None
    # Gamma has more than two zero eigenvalues: consensus is impossible
    eig = np.linalg.eigvals(closed_loop_matrix(two_pairs, 1.0))
    assert np.sum(np.abs(eig) < 1e-9) == 4
    assert laplacian_spectrum(two_pairs).num_zero == 2


def test_single_agent():
    r = analyze(Topology(("solo",), [[0.0]]), gamma=0.0)
    assert r.stable and r.gamma_exact == 0.0 and r.max_real_nonzero is None
    assert r.eigenvalues.tolist() == [0j, 0j]
    r = analyze(Topology(("solo",), [[0.0]]), gamma=0.0, beta=2.0)
    assert r.stable and r.max_real_nonzero == -2.0


def test_default_gain_is_twice_exact_or_one():
    r = analyze(directed_cycle(4))
    assert not r.gamma_given and r.gamma == pytest.approx(math.sqrt(2)) and r.stable
    assert default_gain(0.0) == 1.0 and default_gain(None) == 1.0
    assert analyze(Topology.complete(_names(3))).gamma == 1.0


# -- beta > 0 -----------------------------------------------------------------------


def test_beta_lowers_the_threshold_and_leaves_one_zero_eigenvalue():
    cycle = directed_cycle(4)
    thresholds = [analyze(cycle, beta=b).gamma_exact for b in (0.0, 0.2, 0.5, 1.0)]
    assert all(x > y for x, y in zip(thresholds, thresholds[1:], strict=False))
    # for mu = -1 + i: C = beta^2 - 1 >= 0 from beta = 1 on, so every gain works
    r = analyze(cycle, gamma=0.0, beta=1.5)
    assert r.gamma_exact == 0.0 and r.gamma_numeric == 0.0 and r.stable
    eig = np.linalg.eigvals(closed_loop_matrix(cycle, 1.0, beta=0.5))
    assert np.sum(np.abs(eig) < 1e-9) == 1
    assert np.sort_complex(r.eigenvalues)[np.abs(r.eigenvalues) < 1e-12].size == 1


@settings(max_examples=40, deadline=None)
@given(graphs, st.floats(0.01, 3.0))
def test_beta_exact_threshold_agrees_with_bisection(topology, beta):
    r = analyze(topology, beta=beta)
    assert r.gamma_numeric == pytest.approx(r.gamma_exact, rel=1e-6, abs=1e-8)
    assert r.gamma_paper >= r.gamma_exact  # damping only helps: the paper's value stays sufficient
    if r.gamma_exact > 0:
        assert analyze(topology, gamma=r.gamma_exact * 1.001, beta=beta).stable
        assert not analyze(topology, gamma=r.gamma_exact * 0.999, beta=beta).stable
    else:
        assert analyze(topology, gamma=0.0, beta=beta).stable


# -- property tests ------------------------------------------------------------------


@settings(max_examples=60, deadline=None)
@given(graphs)
def test_exact_threshold_agrees_with_eigenvalue_bisection(topology):
    r = analyze(topology, numeric="gamma-matrix")
    assert r.spanning_tree
    assert r.numeric_method == "gamma-matrix"
    assert r.gamma_numeric == pytest.approx(r.gamma_exact, rel=1e-6, abs=1e-8)
    sigma, method = numeric_threshold(topology, method="sigma-formula")
    assert method == "sigma-formula"
    assert sigma == pytest.approx(r.gamma_exact, rel=1e-6, abs=1e-8)
    assert r.gamma_paper >= r.gamma_exact - 1e-12
    if r.gamma_exact > 0:
        above = analyze(topology, gamma=r.gamma_exact * 1.001)
        below = analyze(topology, gamma=r.gamma_exact * 0.999)
        assert above.stable and above.max_real_nonzero < 0
        assert not below.stable and below.max_real_nonzero > 0


@settings(max_examples=60, deadline=None)
@given(graphs, st.booleans())
def test_spectrum_matches_numpy_on_the_whole_laplacian(topology, drop_tree):
    if drop_tree:
        a = topology.adjacency.copy()
        a[0, :] = 0.0
        a[1, :] = 0.0  # two agents that use no one: never a spanning tree
        topology = Topology(topology.agents, a)
    s = laplacian_spectrum(topology)
    assert s.has_spanning_tree == topology.has_spanning_tree()
    mu = np.concatenate([np.zeros(s.num_zero), s.nonzero])
    reference = np.linalg.eigvals(-topology.laplacian())
    assert max_mismatch(mu, reference) < 1e-6 * s.scale
    assert np.all(s.nonzero.real < 0)


@settings(max_examples=40, deadline=None)
@given(graphs, st.floats(0.0, 4.0), st.floats(0.0, 2.0))
def test_reported_eigenvalues_are_those_of_the_closed_loop_matrix(topology, gamma, beta):
    r = analyze(topology, gamma=gamma, beta=beta)
    reference = np.linalg.eigvals(closed_loop_matrix(topology, gamma, beta=beta))
    scale = 1.0 + np.abs(reference).max()
    assert max_mismatch(r.eigenvalues, reference) < 1e-5 * scale


@settings(max_examples=200, deadline=None)
@given(
    st.floats(-5.0, -0.01),
    st.floats(-5.0, 5.0),
    st.floats(0.0, 5.0),
    st.floats(0.0, 3.0),
)
def test_hurwitz_test_matches_the_sign_of_the_sigmas(a, b, gamma, beta):
    mu = np.array([complex(a, b)])
    largest = sigma_pairs(mu, gamma, beta=beta).real.max()
    if abs(largest) > 1e-9:
        assert hurwitz_stable(mu, gamma, beta=beta) == (largest < 0)


# -- switching -----------------------------------------------------------------------


def test_switching_reports_each_mode_and_the_union():
    names = _names(3)
    m1 = Topology(names, [[0, 0, 0], [1, 0, 0], [0, 0, 0]])  # v1 follows v0, v2 alone
    m2 = Topology(names, [[0, 0, 0], [0, 0, 0], [0, 1, 0]])  # v2 follows v1
    r = analyze_switching(SwitchingTopology(names, ((0, 9, m1), (10, 19, m2))), gamma=1.0)
    assert [m.spanning_tree for m in r.modes] == [False, False]
    assert not r.stable and r.gamma_exact is None
    assert r.union.spanning_tree and r.union.stable
    assert "necessary, not sufficient" in r.note == SWITCHING_NOTE
    d = json.loads(json.dumps(r.to_dict()))
    assert d["switching"] is True and d["stable"] is False and len(d["modes"]) == 2
    assert d["modes"][1]["from"] == 10 and d["union"]["spanning_tree"] is True


def test_switching_default_gain_is_shared_by_the_modes():
    cycle, complete = directed_cycle(4), Topology.complete(_names(4))
    s = SwitchingTopology(cycle.agents, ((0, 5, complete), (6, math.inf, cycle)))
    r = analyze_switching(s)
    assert {m.gamma for m in r.modes} == {r.union.gamma}
    assert r.union.gamma == pytest.approx(math.sqrt(2), rel=1e-12)
    assert r.stable and not r.modes[0].gamma_given
    assert r.to_dict()["modes"][1]["to"] is None  # until the end


# -- output and validation -------------------------------------------------------------


def test_to_dict_has_the_issue_keys_and_is_json():
    r = analyze(directed_cycle(4), gamma=1.0)
    d = json.loads(json.dumps(r.to_dict()))
    for key in (
        "gamma",
        "gamma_paper",
        "gamma_exact",
        "gamma_numeric",
        "spanning_tree",
        "stable",
        "max_real_nonzero",
        "eigenvalues",
    ):
        assert key in d
    assert len(d["eigenvalues"]) == 8 and all(len(p) == 2 for p in d["eigenvalues"])
    assert d["max_real_nonzero"] == pytest.approx(max(p[0] for p in d["eigenvalues"][2:]))
    assert d["gamma_exact"] == pytest.approx(math.sqrt(2) / 2)


@pytest.mark.parametrize(
    "kwargs, key",
    [
        ({"gamma": -1.0}, "gamma"),
        ({"gamma": math.nan}, "gamma"),
        ({"gamma": "1"}, "gamma"),
        ({"beta": -0.5}, "beta"),
        ({"beta": math.inf}, "beta"),
        ({"numeric": "guess"}, "method"),
    ],
)
def test_bad_options_are_rejected(kwargs, key):
    with pytest.raises(InputError) as info:
        analyze(directed_cycle(3), **kwargs)
    assert info.value.key == key


def test_analyze_wants_a_topology():
    with pytest.raises(TypeError):
        analyze(np.eye(3))
    with pytest.raises(TypeError):
        analyze_switching(directed_cycle(3))
