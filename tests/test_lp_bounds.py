"""The LP relaxation: a lower bound, a plan when integral, and the chain of bounds.

independent bound <= LP bound <= MILP optimum <= DPC cost, on random small
scenarios (the last link only where DPC plans at the same horizon).
"""

from __future__ import annotations

import math

import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

import dpcopt
from dpcopt.scenario import Agent, CommunicationWindow, GridMap, Scenario

TOL = 1e-6


def test_an_integral_relaxation_is_an_optimal_plan():
    s = Scenario(
        grid=GridMap.from_rows(["....", ".@@.", "...."]),
        agents=(Agent("a", (0, 0), (3, 2)), Agent("b", (3, 0), (0, 2))),
        horizon=6,
    )
    r = dpcopt.solve(s, method="lp")
    alone = dpcopt.solve(s, method="independent")
    assert r.status == "optimal" and not r.violations and r.extra["integral"]
    assert r.cost == pytest.approx(alone.lower_bound)


def test_an_infeasible_relaxation_proves_infeasibility():
    s = Scenario(
        grid=GridMap.empty(6, 1),
        agents=(Agent("a", (0, 0), (1, 0)), Agent("b", (5, 0), (4, 0))),
        horizon=3,
        communication=(CommunicationWindow(0, None, ((0, 1),), 2.0),),
    )
    r = dpcopt.solve(
        s, method="lp", precheck=False
    )  # the method's own checks, not the front door's
    # its cheap endpoint check proves it before any LP is built
    assert r.status == "infeasible" and "beyond the communication distance" in r.message
    assert dpcopt.solve(s, method="milp", precheck=False).status == "infeasible"


def test_the_time_rule_bound_is_rounded_up_and_fractional_is_unknown():
    s = Scenario(
        grid=GridMap.empty(3, 1),
        agents=(Agent("a", (0, 0), (2, 0)), Agent("b", (2, 0), (0, 0))),
        moves=4,
        cost="time",
        horizon=5,
        separation=1.0,
        separation_check="steps",
    )
    r = dpcopt.solve(s, method="lp")
    # No plan exists (a corridor swap), but the relaxation time-shares the corridor.
    assert r.status in ("unknown", "infeasible")
    if r.status == "unknown":
        assert r.paths is None and r.lower_bound == math.ceil(r.lower_bound)
        assert r.lower_bound >= r.extra["lp_value"] - TOL


@st.composite
def small_scenarios(draw):
    width, height = draw(st.sampled_from([(4, 3), (5, 3), (4, 4)]))
    cells = [(x, y) for x in range(width) for y in range(height)]
    k = draw(st.integers(2, 3))
    starts = draw(st.permutations(cells))[:k]
    goals = starts[::-1] if draw(st.booleans()) else draw(st.permutations(cells))[:k]
    sep = draw(st.sampled_from([0.0, 1.0, 1.0]))
    comm = ()
    if draw(st.booleans()):
        ends = max(
            max(math.dist(a, b) for a in starts for b in starts),
            max(math.dist(a, b) for a in goals for b in goals),
        )
        pairs = tuple((i, j) for i in range(k) for j in range(i + 1, k))
        comm = (
            CommunicationWindow(
                0, None, pairs, max(ends, 1.0, sep) + draw(st.sampled_from([0.0, 1.0]))
            ),
        )
    return Scenario(
        grid=GridMap.empty(width, height),
        agents=tuple(Agent(f"a{i}", s, g) for i, (s, g) in enumerate(zip(starts, goals))),
        moves=draw(st.sampled_from([4, 8])),
        cost=draw(st.sampled_from(["distance", "time"])),
        separation=sep,
        separation_check=draw(st.sampled_from(["motion", "steps"])),
        communication=comm,
    )


@settings(max_examples=15, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(small_scenarios())
def test_bounds_are_ordered(s):
    alone = dpcopt.solve(s, method="independent")
    lp = dpcopt.solve(s, method="lp")
    milp = dpcopt.solve(s, method="milp", time_limit=60)
    if milp.status == "infeasible":
        assert lp.status != "optimal"
        return
    assert milp.status == "optimal", milp.message
    assert lp.status in ("optimal", "unknown")
    assert alone.lower_bound <= lp.lower_bound + TOL
    assert lp.lower_bound <= milp.cost + TOL
    assert milp.lower_bound == pytest.approx(milp.cost)
    dpc = dpcopt.solve(s, method="dpc")
    if dpc.success and dpc.horizon == milp.horizon:
        assert milp.cost <= dpc.cost + TOL


def test_dpc_cost_is_above_the_optimum_on_the_crossing():
    from test_milp_search import crossing

    s = crossing()
    dpc = dpcopt.solve(s, method="dpc")
    milp = dpcopt.solve(s, method="milp", warm_start="dpc", time_limit=120)
    assert milp.status == "optimal"
    if dpc.success and dpc.horizon == milp.horizon:
        assert milp.cost <= dpc.cost + TOL


@settings(max_examples=15, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    seed=st.integers(0, 10_000),
    cost=st.sampled_from(["time", "distance"]),
    check=st.sampled_from(["steps", "motion"]),
)
def test_both_lp_engines_give_the_same_value(seed, cost, check):
    import numpy as np

    rng = np.random.default_rng(seed)
    free = [(x, y) for x in range(4) for y in range(4) if rng.random() > 0.15]
    assume(len(free) >= 6)
    picks = rng.choice(len(free), size=6, replace=False)
    agents = tuple(Agent(f"a{i}", free[picks[i]], free[picks[i + 3]]) for i in range(3))
    rows = ["".join("." if (x, y) in free else "@" for x in range(4)) for y in range(4)]
    s = Scenario(
        grid=GridMap.from_rows(rows),
        agents=agents,
        moves=4,
        cost=cost,
        horizon=8,
        separation=1.0,
        separation_check=check,
    )
    arcs = dpcopt.solve(s, method="lp", engine="arcs", precheck=False)
    paths = dpcopt.solve(s, method="lp", engine="paths", precheck=False)
    assume(arcs.status != "infeasible" and arcs.lower_bound is not None)
    assert paths.extra["converged"]
    assert paths.lower_bound == pytest.approx(arcs.lower_bound, abs=1e-6)


def test_an_unknown_lp_engine_is_an_option_error():
    s = Scenario(grid=GridMap.empty(2, 1), agents=(Agent("a", (0, 0), (1, 0)),))
    with pytest.raises(dpcopt.errors.OptionError, match="engine"):
        dpcopt.solve(s, method="lp", engine="simplex")
