"""Properties of DPC on random small scenarios: honest statuses, costs above the bound."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

import dpcopt
from dpcopt.dpc import solve_dpc
from dpcopt.graph import minimum_horizon
from dpcopt.scenario import Agent, CommunicationWindow, GridMap, Scenario
from dpcopt.validate import validate_plan


@st.composite
def small_scenarios(draw):
    width, height = draw(st.integers(3, 7)), draw(st.integers(2, 6))
    seed = draw(st.integers(0, 2**31 - 1))
    rng = np.random.default_rng(seed)
    free = rng.random((height, width)) > draw(st.sampled_from([0.0, 0.15, 0.3]))
    cells = [(x, y) for y in range(height) for x in range(width) if free[y, x]]
    k = draw(st.sampled_from([1, 2, 2, 3, 3, 4]))
    if len(cells) < k + 1:
        free[:] = True
        cells = [(x, y) for y in range(height) for x in range(width)]
    starts = np.array([cells[i] for i in rng.choice(len(cells), size=k, replace=False)])
    goals = np.array([cells[i] for i in rng.choice(len(cells), size=k, replace=False)])
    agents = tuple(
        Agent(f"a{i}", tuple(s), tuple(g)) for i, (s, g) in enumerate(zip(starts, goals))
    )
    separation = draw(st.sampled_from([0.0, 1.0, 1.0, 1.5]))
    comm = ()
    pi = draw(st.sampled_from([None, 2.0, 3.0, 4.0]))
    # A chain a0 - a1 - ...; only pairs whose starts and goals are in range, since fixed
    # endpoints out of range are proved infeasible up front (tested on their own).
    pairs = tuple(
        (i, i + 1)
        for i in range(k - 1)
        if pi is not None
        and np.hypot(*(starts[i] - starts[i + 1])) <= pi
        and np.hypot(*(goals[i] - goals[i + 1])) <= pi
    )
    if pairs and pi >= separation:
        comm = (CommunicationWindow(0, None, pairs, pi),)
    return Scenario(
        grid=GridMap(free),
        agents=agents,
        moves=draw(st.sampled_from([4, 8])),
        cost=draw(st.sampled_from(["distance", "time"])),
        separation=separation,
        separation_check=draw(st.sampled_from(["motion", "steps"])),
        communication=comm,
        horizon=draw(st.sampled_from([None, None, 4, 6])),
    )


OPTIONS = st.fixed_dictionaries(
    {
        "update": st.sampled_from(["sequential", "synchronous"]),
        "seed": st.integers(0, 100),
        "scope": st.sampled_from(["both", "pair", "step"]),
        "increment": st.sampled_from(["constant", "proportional", "multiplicative"]),
        "start": st.sampled_from(["both", "prioritized", "independent"]),
    }
)


@settings(max_examples=80, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(small_scenarios(), OPTIONS)
def test_claims_are_honest_and_costs_never_beat_the_bound(scenario, options):
    out = solve_dpc(scenario, max_iterations=40, patience=15, max_extensions=1, **options)
    if out.status == "infeasible":
        assert out.paths is None
        return
    assert out.paths is not None
    check = validate_plan(scenario, out.paths, horizon=out.horizon)
    if out.status in ("feasible", "optimal"):
        assert check.valid, [str(v) for v in check.violations]
        assert check.cost >= out.lower_bound - 1e-9
        if out.status == "optimal":
            assert check.cost == pytest.approx(out.lower_bound)
    else:
        assert out.status == "unknown"
        assert not check.valid
    if scenario.horizon is not None:
        assert out.horizon == scenario.horizon


@settings(max_examples=30, deadline=None)
@given(small_scenarios())
def test_the_front_door_never_has_to_downgrade_dpc(scenario):
    r = dpcopt.solve(scenario, method="dpc", max_iterations=30, patience=10, max_extensions=1)
    assert "validator rejected" not in (r.message or "")
    if r.success:
        assert not r.violations


@settings(max_examples=30, deadline=None)
@given(small_scenarios())
def test_below_the_lone_minimum_horizon_it_is_infeasible(scenario):
    need = minimum_horizon(scenario)
    assume(np.isfinite(need) and need >= 1)
    short = Scenario(
        grid=scenario.grid,
        agents=scenario.agents,
        moves=scenario.moves,
        cost=scenario.cost,
        separation=scenario.separation,
        separation_check=scenario.separation_check,
        communication=scenario.communication,
        horizon=int(need) - 1,
    )
    assert solve_dpc(short).status == "infeasible"
