"""The column-generation LP bound (dpcopt.bounds.colgen): the LP's value, and a valid bound.

- converged with the arc LP's cliques, its value is ``formulations.lp``'s LP value;
- independent <= colgen <= the MILP optimum, with its own (model-layer) cliques too;
- stopped early, its Lagrangian bound stays below the converged value and the optimum;
- never above a MovingAI reference optimum, nor a brute-force optimum.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st
from scenarios_for_tests import random_scenario
from test_bounds import MOVINGAI_OPTIMA, _case
from test_milp_bruteforce import CASES, brute_force

import dpcopt
from dpcopt.bounds import colgen_bound, team_bound
from dpcopt.bounds.colgen_rows import builtin_cliques
from dpcopt.certify import lower_bounds
from dpcopt.feasibility import endpoint_infeasibility
from dpcopt.graph import default_horizon, time_expanded_graphs
from dpcopt.independent import infeasibility_reason
from dpcopt.scenario import Agent, GridMap, Scenario
from formulations.conflicts import cell_clique_rows, move_clique_rows
from formulations.lp import solve_lp

TOL = 1e-6


def _lp_cliques(s: Scenario, graphs) -> tuple[list, list]:
    if s.separation <= 0:
        return [], []
    g = graphs[0].graph
    return cell_clique_rows(g, s.separation), move_clique_rows(g, s.separation, s.separation_check)


def _feasible_graphs(s: Scenario | None):
    assume(s is not None)
    tau = default_horizon(s)
    graphs = time_expanded_graphs(s, tau)
    assume(infeasibility_reason(s, graphs) is None and endpoint_infeasibility(s, tau) is None)
    return graphs


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 10**6))
def test_converged_colgen_is_the_lp_relaxation(seed: int) -> None:
    s = random_scenario(seed, width=(3, 6), height=(3, 5), agents=(2, 4))
    graphs = _feasible_graphs(s)
    lp = solve_lp(s)
    assume("lp_value" in lp.extra)  # the LP solved (fractional or integral)
    res = colgen_bound(s, graphs, cliques=_lp_cliques(s, graphs))
    assert res.converged
    assert res.value == pytest.approx(lp.extra["lp_value"], abs=TOL)
    assert res.bound == pytest.approx(lp.lower_bound, abs=TOL)  # both rounded up under time


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 10**6), own=st.booleans())
def test_colgen_between_independent_and_the_milp_optimum(seed: int, own: bool) -> None:
    s = random_scenario(seed, width=(3, 5), height=(3, 4), agents=(2, 3))
    graphs = _feasible_graphs(s)
    milp = dpcopt.solve(s, method="milp", warm_start=None)
    assume(milp.status == "optimal")
    cliques = None if own else _lp_cliques(s, graphs)
    res = colgen_bound(s, graphs, cliques=cliques)
    b = team_bound(s, graphs, methods=("independent",))
    assert b.bounds["independent"] - TOL <= res.bound <= milp.cost + TOL
    assert all(a <= c for a, c in zip(res.history, res.history[1:]))
    # the optimal plan as the first columns: the same LP, reached from a feasible master
    assume(milp.horizon == graphs[0].horizon)
    cells = np.stack([np.asarray(milp.paths[a.name]) for a in s.agents])
    seeded = colgen_bound(s, graphs, cliques=cliques, paths=graphs[0].graph.nodes(cells))
    assert res.converged and seeded.converged
    assert seeded.value == pytest.approx(res.value, abs=TOL)


@settings(
    max_examples=15,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much],
)
@given(seed=st.integers(0, 10**6), rounds=st.integers(1, 3))
def test_an_early_stop_keeps_a_valid_lagrangian_bound(seed: int, rounds: int) -> None:
    s = random_scenario(seed, width=(4, 5), height=(3, 4), agents=(3, 4), blocked=0.1, linked=0.0)
    assume(s is not None)
    s = replace(s, separation=1.0)  # crowded and separated: several rounds to converge
    graphs = _feasible_graphs(s)
    full = colgen_bound(s, graphs)
    assume(full.converged and full.iterations > rounds)
    early = colgen_bound(s, graphs, max_iterations=rounds)
    assert not early.converged and early.iterations == rounds
    assert early.bound <= full.bound + TOL  # full.bound is ceil(value) under time
    assert all(a <= c for a, c in zip(early.history, early.history[1:]))


@pytest.mark.parametrize("name", sorted(CASES))
def test_colgen_never_exceeds_the_brute_force_optimum(name: str) -> None:
    s = _case(name)
    graphs = time_expanded_graphs(s)
    best = brute_force(s)
    for cliques in (None, _lp_cliques(s, graphs)):
        assert colgen_bound(s, graphs, cliques=cliques).bound <= best + TOL


def test_the_builtin_rows_hold_the_lp_rows_under_steps() -> None:
    """For r <= 1 and ``steps``, the model layer's cliques include the arc LP's (>= its value)."""
    s = _case("steps-4-time")
    g = time_expanded_graphs(s)[0].graph
    cells, moves = builtin_cliques(s, g)
    lp_cells, lp_moves = _lp_cliques(s, (time_expanded_graphs(s)[0],))
    mine = {tuple(sorted(m.tolist())) for m in moves}
    assert {tuple(sorted(m.tolist())) for m in lp_moves} <= mine
    assert {tuple(c.tolist()) for c in lp_cells} <= {tuple(c.tolist()) for c in cells}


def test_communication_rows_bind_and_can_be_skipped() -> None:
    """A drawn scenario whose links bind: the rows raise the bound, to the LP's value."""
    s = random_scenario(50, width=(3, 5), height=(3, 4), agents=(2, 3), linked=1.0)
    assert s is not None and s.communication
    graphs = time_expanded_graphs(s)
    full = colgen_bound(s, graphs, cliques=_lp_cliques(s, graphs))
    none = colgen_bound(s, graphs, cliques=_lp_cliques(s, graphs), communication=False)
    assert none.skipped == ("communication",) and full.skipped == ()
    assert none.bound < full.bound
    lp = solve_lp(s)
    assert full.converged and full.value == pytest.approx(lp.extra["lp_value"], abs=TOL)
    milp = dpcopt.solve(s, method="milp")
    assert milp.status == "optimal" and full.bound <= milp.cost + TOL


def test_an_agent_without_a_path_gives_an_infinite_bound() -> None:
    s = Scenario(
        grid=GridMap.from_rows([".@.", "@@."]),
        agents=(Agent("a", (0, 0), (2, 0)), Agent("b", (2, 0), (2, 1))),
        horizon=3,
    )
    res = colgen_bound(s, time_expanded_graphs(s, 3))
    assert math.isinf(res.bound) and res.columns == 0


def test_certify_reports_colgen() -> None:
    s = _case("steps-4-time")
    rep = lower_bounds(s, methods=("independent", "colgen"))
    assert set(rep.bounds) == {"independent", "colgen"}
    assert rep.bounds["independent"] <= rep.bounds["colgen"] <= brute_force(s) + TOL


@pytest.mark.slow
@pytest.mark.parametrize(("map_name", "scen", "count", "optimum"), MOVINGAI_OPTIMA)
def test_colgen_never_exceeds_a_movingai_reference(map_name, scen, count, optimum) -> None:
    from conftest import movingai_or_skip

    from dpcopt.loading import scenario_from_mapping

    root = movingai_or_skip()
    s = scenario_from_mapping(
        {
            "map": {"file": str(root / "maps" / f"{map_name}.map")},
            "agents": {"scen": str(root / "scens" / f"{scen}.scen"), "count": count},
        }
    )
    graphs = time_expanded_graphs(s)
    res = colgen_bound(s, graphs, cliques=_lp_cliques(s, graphs))
    assert res.converged
    assert res.bound <= optimum + TOL
    assert all(h <= optimum + TOL for h in res.history)
