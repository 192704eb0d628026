"""The joint searches of the ``milp`` method (formulations/joint.py, joint_dp.py) are exact.

- the joint DP's optimum equals brute force, and a budget below it gives ``inf``;
- the joint feasibility search gives the same verdict as the capped MILP on
  every allocation, and its plans pass the validator within their caps;
- the search with and without them proves the same optimum.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st
from test_milp_bruteforce import brute_force, tiny_scenarios

import dpcopt
from dpcopt.deadline import Deadline
from dpcopt.graph import time_expanded_graphs
from dpcopt.scenario import Agent, CommunicationWindow, GridMap, Scenario
from dpcopt.single import independent_paths
from dpcopt.validate import validate_plan
from formulations.highs import run_highs
from formulations.joint import joint_feasible
from formulations.joint_dp import joint_optimum
from formulations.model import build_model

FAST = settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])


def _graphs(s: Scenario):
    tegs = time_expanded_graphs(s, s.horizon)
    assume(not any(g.is_empty for g in tegs))
    return tegs, independent_paths(s, tegs)[1]


@FAST
@given(tiny_scenarios())
def test_the_joint_dp_finds_the_brute_force_optimum(s):
    tegs, alone = _graphs(s)
    want = brute_force(s)
    top = s.horizon * math.sqrt(2.0) * s.num_agents  # every plan costs less
    out = joint_optimum(s, tegs, alone, top)
    if math.isinf(want):
        assert out.cost == math.inf
        return
    assert out.cost == pytest.approx(want, abs=1e-6)
    check = validate_plan(s, out.paths)
    assert check.valid and check.cost == pytest.approx(want, abs=1e-6)
    assert joint_optimum(s, tegs, alone, want - 1e-3).cost == math.inf


@st.composite
def allocations(draw):
    s = draw(tiny_scenarios())
    extras = [draw(st.sampled_from([0.0, 2.0 - math.sqrt(2.0), 1.0, 2.0])) for _ in s.agents]
    return s, np.array(extras)


@FAST
@given(allocations())
def test_the_joint_feasibility_search_agrees_with_the_capped_milp(case):
    s, extras = case
    tegs, alone = _graphs(s)
    caps = alone + extras
    out = joint_feasible(s, tegs, caps)
    assert out.verdict is not None
    model = build_model(s, s.horizon, caps=caps)
    run = run_highs(model, integral=True, deadline=Deadline(30.0), interface="highspy")
    assert run.kind in ("optimal", "infeasible")
    assert out.verdict == (run.kind == "optimal")
    if out.verdict:
        check = validate_plan(s, out.paths)
        assert check.valid
        per_agent = [
            validate_plan(_alone(s, k), out.paths[k : k + 1]).cost for k in range(len(caps))
        ]
        assert all(c <= cap + 1e-6 for c, cap in zip(per_agent, caps))


def _alone(s: Scenario, k: int) -> Scenario:
    return Scenario(
        grid=s.grid, agents=(s.agents[k],), moves=s.moves, cost=s.cost, horizon=s.horizon
    )


def _formation() -> Scenario:
    """Three agents in an L that must stay within 2 of each other while turning a corner."""
    grid = GridMap.from_rows(["......", "......", "..@@..", "..@@..", "......", "......"])
    agents = (Agent("a", (0, 0), (5, 5)), Agent("b", (1, 0), (5, 4)), Agent("c", (0, 1), (4, 5)))
    pairs = ((0, 1), (0, 2), (1, 2))
    return Scenario(
        grid=grid, agents=agents, moves=8, cost="distance", horizon=10, separation=1.0,
        communication=(CommunicationWindow(0, None, pairs, 2.0),),
    )  # fmt: skip


@pytest.mark.parametrize("cost", ["distance", "time"])
def test_the_search_proves_the_same_optimum_with_and_without_the_joint_searches(cost):
    s = _formation()
    s = Scenario(**{**s.__dict__, "cost": cost}) if cost != s.cost else s
    on = dpcopt.solve(s, method="milp", warm_start=None)
    off = dpcopt.solve(s, method="milp", warm_start=None, joint=False)
    assert on.status == off.status == "optimal"
    assert on.cost == pytest.approx(off.cost, abs=1e-6)
    assert not on.violations and on.extra["joint"]["dp"]  # the DP settled it
    assert on.cost > on.extra["independent_bound"] + 1e-6  # the constraints cost something
