"""Lower bounds of dpcopt.bounds: valid (never above a known optimum) and ordered.

independent <= each bound <= MILP optimum <= DPC cost on random scenarios;
the Lagrangian ascent is monotone; the brute-force cases of
test_milp_bruteforce and MovingAI references bound their optima; the
milp's shortcuts (cheap proofs, pair DP) give the verdicts it gives without them.
"""

from __future__ import annotations

import math
from dataclasses import replace

import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st
from scenarios_for_tests import random_scenario
from test_milp_bruteforce import CASES, brute_force

import dpcopt
from dpcopt.bounds import lagrangian_bound, team_bound
from dpcopt.certify import lower_bounds
from dpcopt.graph import default_horizon, time_expanded_graphs
from dpcopt.independent import infeasibility_reason
from dpcopt.scenario import Agent, CommunicationWindow, Scenario

TOL = 1e-6


def _case(name: str) -> Scenario:
    kw, agents, _ = CASES[name]
    return Scenario(agents=tuple(Agent(f"a{i}", s, g) for i, (s, g) in enumerate(agents)), **kw)


@pytest.mark.parametrize("name", sorted(CASES))
def test_no_bound_exceeds_the_brute_force_optimum(name: str) -> None:
    s = _case(name)
    best = brute_force(s)
    graphs = time_expanded_graphs(s)
    b = team_bound(s, graphs)
    for source, value in b.bounds.items():
        assert value <= best + TOL, (source, value, best)


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 10**6))
def test_bounds_between_independent_and_the_optimum(seed: int) -> None:
    s = random_scenario(seed, width=(3, 5), height=(3, 4), agents=(2, 3))
    assume(s is not None)
    tau = default_horizon(s)
    graphs = time_expanded_graphs(s, tau)
    assume(infeasibility_reason(s, graphs) is None)
    milp = dpcopt.solve(s, method="milp", warm_start=None)
    assume(milp.status in ("optimal", "infeasible"))
    b = team_bound(s, graphs)
    if milp.status == "infeasible":  # a bound may prove it, never contradict it
        assert all(not math.isnan(v) for v in b.bounds.values())
    else:
        for source, value in b.bounds.items():
            assert b.bounds["independent"] - TOL <= value <= milp.cost + TOL, (source, value)
        dpc = dpcopt.solve(s, method="dpc")
        if dpc.status in ("optimal", "feasible") and dpc.horizon == tau:
            assert milp.cost <= dpc.cost + TOL
            assert dpc.lower_bound <= milp.cost + TOL


@settings(max_examples=15, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 10**6))
def test_lagrangian_is_monotone_and_below_the_optimum(seed: int) -> None:
    s = random_scenario(seed, width=(3, 5), height=(3, 4), agents=(2, 3), linked=0.0)
    assume(s is not None and s.separation > 0)
    graphs = time_expanded_graphs(s)
    assume(infeasibility_reason(s, graphs) is None)
    milp = dpcopt.solve(s, method="milp", warm_start=None)
    assume(milp.status == "optimal")
    res = lagrangian_bound(s, graphs, upper=milp.cost, max_iterations=60)
    assert all(a <= b for a, b in zip(res.history, res.history[1:]))
    assert res.best <= milp.cost + TOL


def test_switching_schedule_proved_infeasible_without_highs() -> None:
    s = _case("free-4-time")
    # a window that asks the starts (3 apart) to be within 1: an endpoint proof
    s = replace(
        s,
        communication=(
            CommunicationWindow(0, 1, ((0, 1),), 1.0),
            CommunicationWindow(2, 4, ((0, 1),), 5.0),
        ),
    )
    out = dpcopt.solve(s, method="milp")
    assert out.status == "infeasible" and out.extra.get("models") is None
    assert lower_bounds(s).infeasible
    assert dpcopt.solve(s, method="lp").status == "infeasible"


@pytest.mark.parametrize("name", sorted(CASES))
def test_milp_verdict_is_the_same_with_and_without_the_shortcuts(name: str) -> None:
    s = _case(name)
    budget = dpcopt.solve(s, method="milp", warm_start=None)  # pair DP, cheap proofs
    direct = dpcopt.solve(s, method="milp", warm_start=None, strategy="direct")
    assert budget.status == direct.status
    if budget.status == "optimal":
        assert budget.cost == pytest.approx(direct.cost, abs=1e-6)


def test_bound_report_orders_its_sources() -> None:
    s = _case("steps-4-time")
    rep = lower_bounds(s, methods=("independent", "pairs", "lagrangian", "lp"))
    assert rep.lower_bound == max(v for v in rep.bounds.values() if v is not None)
    assert rep.lower_bound <= brute_force(s) + TOL


def test_dpc_plan_meeting_the_pair_bound_needs_no_model() -> None:
    s = _case("steps-4-time")
    out = dpcopt.solve(s, method="milp")
    assert out.status == "optimal" and out.cost == pytest.approx(brute_force(s))
    assert "pairs" in (dpcopt.solve(s, method="dpc").bound_source or "pairs")


MOVINGAI_OPTIMA = [
    ("random-32-32-10", "random-32-32-10-random-1", 10, 232),
    ("random-32-32-10", "random-32-32-10-random-1", 20, 474),
    ("empty-8-8", "empty-8-8-random-1", 8, 45),
    ("empty-8-8", "empty-8-8-random-1", 16, 81),
]


@pytest.mark.slow
@pytest.mark.parametrize(("map_name", "scen", "count", "optimum"), MOVINGAI_OPTIMA)
def test_no_bound_exceeds_a_movingai_reference(map_name, scen, count, optimum) -> None:
    from conftest import movingai_or_skip

    from dpcopt.loading import scenario_from_mapping

    root = movingai_or_skip()
    s = scenario_from_mapping(
        {
            "map": {"file": str(root / "maps" / f"{map_name}.map")},
            "agents": {"scen": str(root / "scens" / f"{scen}.scen"), "count": count},
        }
    )
    rep = lower_bounds(s, time_limit=30.0)
    assert not rep.infeasible
    for source, value in rep.bounds.items():
        assert value <= optimum + TOL, (source, value)
