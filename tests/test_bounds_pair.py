"""The pair kernel of dpcopt.bounds against brute force on tiny grids."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st
from scenarios_for_tests import random_scenario

from dpcopt.bounds.pair import pair_optimum
from dpcopt.graph import time_expanded_graphs
from dpcopt.scenario import Scenario
from dpcopt.validate import validate_plan


def all_paths(teg) -> list[list[int]]:
    """Every start-to-goal node sequence of a time-expanded graph."""
    out: list[list[int]] = []

    def walk(prefix: list[int]) -> None:
        t = len(prefix) - 1
        if t == teg.horizon:
            if prefix[-1] == teg.goal:
                out.append(list(prefix))
            return
        for v in teg.graph.neighbors[prefix[-1]]:
            if v >= 0 and teg.reach[t + 1, v]:
                walk(prefix + [int(v)])

    walk([teg.start])
    return out


def brute_pair(scenario: Scenario, k: int, l: int, horizon: int) -> float:
    from dataclasses import replace

    from dpcopt.scenario import CommunicationWindow

    windows = tuple(
        CommunicationWindow(
            w.first, w.last, tuple((0, 1) for a, b in w.pairs if {a, b} == {k, l}), w.distance
        )
        for w in scenario.communication
    )
    pair = replace(
        scenario,
        agents=(scenario.agents[k], scenario.agents[l]),
        communication=windows,
        horizon=horizon,
    )
    graphs = time_expanded_graphs(pair, horizon)
    cells = graphs[0].graph.cells
    best = math.inf
    for p in all_paths(graphs[0]):
        for q in all_paths(graphs[1]):
            check = validate_plan(pair, np.stack([cells[p], cells[q]]), horizon=horizon)
            if check.valid:
                best = min(best, float(check.cost))
    return best


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 10**6), extra=st.integers(0, 2))
def test_pair_kernel_equals_brute_force(seed: int, extra: int) -> None:
    s = random_scenario(seed, width=(2, 4), height=(2, 3), agents=(2, 3), ranges=(1.0, 1.5, 2.0))
    assume(s is not None)
    from dpcopt.graph import minimum_horizon

    h0 = minimum_horizon(s)
    assume(math.isfinite(h0))
    tau = int(h0) + extra
    assume(tau <= 5)
    s = s.with_horizon(tau)
    graphs = time_expanded_graphs(s, tau)
    got = pair_optimum(s, graphs, 0, 1).cost
    want = brute_pair(s, 0, 1, tau)
    assert got is not None
    if math.isinf(want):
        assert math.isinf(got)
    else:
        assert abs(got - want) <= 1e-9, (got, want)


def test_skipped_pair_has_no_cost() -> None:
    s = random_scenario(3, width=(6, 6), height=(5, 5), agents=(2, 2))
    graphs = time_expanded_graphs(s)
    out = pair_optimum(s, graphs, 0, 1, max_states=1)
    assert out.cost is None and out.states > 1


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 10**6), slack=st.sampled_from([0.0, 0.5, 1.0, 2.0]))
def test_capped_pair_is_exact_below_its_slack_and_a_bound_above(seed: int, slack: float) -> None:
    s = random_scenario(seed, width=(3, 5), height=(2, 4), agents=(2, 2), ranges=(1.0, 1.5, 2.0))
    assume(s is not None)
    graphs = time_expanded_graphs(s)
    assume(not any(g.is_empty for g in graphs))
    from dpcopt.paths import cheapest_path

    alone = tuple(cheapest_path(g, s.cost).cost for g in graphs)
    full = pair_optimum(s, graphs, 0, 1).cost
    capped = pair_optimum(s, graphs, 0, 1, slack=slack, alone=alone)
    assert capped.cost <= full + 1e-9
    if capped.exact:
        assert capped.cost == pytest.approx(full, abs=1e-9)
    else:
        assert full > sum(alone) + slack - 1e-9
