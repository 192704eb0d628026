"""The QP relaxation (:func:`formulations.qp_bound.energy_bound`): closed forms, soundness
against the plans of other methods, and infeasibility."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from scenarios_for_tests import random_scenario

from dpcopt.errors import OptionError
from dpcopt.scenario import Agent, CommunicationWindow, GridMap, Scenario
from dpcopt.solve import solve
from formulations.qp import plan_energy
from formulations.qp_bound import cost_bound_from_energy, displacement_bound, energy_bound

# -- closed forms ----------------------------------------------------------


@pytest.mark.parametrize("tighten", [True, False])
def test_single_agent_bound_is_the_uniform_straight_line(tighten):
    # 8 moves on an empty map: the straight line at constant speed is feasible
    # and optimal, energy |g - s|^2 / tau.
    s = Scenario(grid=GridMap.empty(7, 5), agents=(Agent("a", (0, 0), (6, 2)),), horizon=8)
    out = energy_bound(s, tighten=tighten)
    assert out.status == "bound" and out.horizon == 8
    assert out.bound == pytest.approx(40 / 8, rel=1e-6)
    assert out.primal == pytest.approx(40 / 8, rel=1e-6)
    assert displacement_bound(s) == 8.0


def test_two_agents_apart_are_pulled_together_by_communication():
    # Parallel motion 2 apart; with pi = 1.5 at steps 1..5 each must hold 0.25
    # towards the other (profile 0, c, c, c, c, c, 0 costs 2 c^2 per agent):
    # the bound is the free optimum 12 plus 4 * 0.25^2 = 0.25.
    base = dict(
        grid=GridMap.empty(7, 4),
        agents=(Agent("a", (0, 0), (6, 0)), Agent("b", (0, 2), (6, 2))),
        horizon=6,
    )
    free = energy_bound(Scenario(**base)).bound
    assert free == pytest.approx(2 * 36 / 6, rel=1e-6)
    sched = (
        CommunicationWindow(0, 0, (), 1.5),
        CommunicationWindow(1, 5, ((0, 1),), 1.5),
        CommunicationWindow(6, 6, (), 1.5),
    )
    tied = energy_bound(Scenario(**base, communication=sched)).bound
    assert tied == pytest.approx(12.25, rel=1e-5)


def test_bound_at_horizon_one_is_the_only_move():
    s = Scenario(grid=GridMap.empty(2, 2), agents=(Agent("a", (0, 0), (1, 1)),), horizon=1)
    assert energy_bound(s).bound == 2.0


def test_cost_bound_from_energy_rules():
    s8 = Scenario(grid=GridMap.empty(2, 2), agents=(Agent("a", (0, 0), (1, 1)),))
    assert cost_bound_from_energy(s8, 2.0) == pytest.approx(np.sqrt(2))  # one diagonal
    s8t = Scenario(grid=s8.grid, agents=s8.agents, cost="time")
    assert cost_bound_from_energy(s8t, 2.0) == 1.0
    s4 = Scenario(grid=s8.grid, agents=s8.agents, moves=4)
    assert cost_bound_from_energy(s4, 2.0) == 2.0


# -- soundness against plans -----------------------------------------------


@pytest.mark.parametrize("method", ["independent", "dpc", "milp"])
@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 10**6))
def test_bound_never_exceeds_the_energy_of_a_valid_plan(method, seed):
    s = random_scenario(seed)
    assume(s is not None)
    options = {"warm_start": None} if method == "milp" else {}
    plan = solve(s, method=method, time_limit=10, **options)
    assume(plan.success)
    out = energy_bound(s, horizon=plan.horizon)
    assert out.status == "bound", out.message  # a valid plan exists: never "infeasible"
    energy = plan_energy(s, plan.paths)
    assert out.bound <= energy + 1e-6
    assert displacement_bound(s) <= energy + 1e-9
    best = max(out.bound, displacement_bound(s))
    assert cost_bound_from_energy(s, best) <= plan.cost + 1e-6


def test_dual_bound_matches_the_relaxed_optimum():
    s = Scenario(
        grid=GridMap.empty(8, 8),
        agents=(Agent("a", (0, 0), (7, 7)), Agent("b", (2, 0), (5, 7)), Agent("c", (0, 2), (7, 5))),
        horizon=10,
        communication=(CommunicationWindow(0, None, ((0, 1), (1, 2)), 3.0),),
    )
    b = energy_bound(s, horizon=10)
    assert b.status == "bound"
    assert b.bound <= b.primal + 1e-9
    assert b.bound == pytest.approx(b.primal, rel=1e-4)


# -- infeasibility ---------------------------------------------------------


def test_starts_beyond_communication_range_are_infeasible():
    s = Scenario(
        grid=GridMap.empty(8, 1),
        agents=(Agent("a", (0, 0), (1, 0)), Agent("b", (5, 0), (4, 0))),
        communication=(CommunicationWindow(0, None, ((0, 1),), 3.0),),
        horizon=4,
    )
    r = energy_bound(s)
    assert r.status == "infeasible" and "start" in r.message and r.bound is None


def test_relaxation_infeasible_between_fixed_ends_is_infeasible():
    # Both must march right at full speed, 7 apart, while pi = 3 binds at the
    # free steps: infeasible only through the relaxation (OSQP's certificate).
    s = Scenario(
        grid=GridMap.empty(13, 1),
        agents=(Agent("a", (0, 0), (5, 0)), Agent("b", (7, 0), (12, 0))),
        horizon=5,
        communication=(
            CommunicationWindow(0, 0, (), 3.0),
            CommunicationWindow(1, 4, ((0, 1),), 3.0),
            CommunicationWindow(5, 5, (), 3.0),
        ),
    )
    r = energy_bound(s)
    assert r.status == "infeasible" and "certificate" in r.message
    # Without the reach boxes and step limits the relaxation lets them jump together.
    loose = energy_bound(s, tighten=False)
    assert loose.status == "bound" and loose.bound > 0


def test_unreachable_goal_is_infeasible():
    s = Scenario(grid=GridMap.from_rows([".@."]), agents=(Agent("a", (0, 0), (2, 0)),), horizon=4)
    r = energy_bound(s)
    assert r.status == "infeasible" and "unreachable" in r.message


def test_bound_options_are_checked():
    s = Scenario(grid=GridMap.empty(2, 1), agents=(Agent("a", (0, 0), (1, 0)),))
    with pytest.raises(OptionError, match="mode"):
        solve(s, method="qp", mode="bound")  # the bound is a function, not a mode
    with pytest.raises(OptionError, match="sides"):
        energy_bound(s, sides=2)
    with pytest.raises(OptionError, match="tighten"):
        energy_bound(s, tighten="yes")
    with pytest.raises(OptionError, match="horizon"):
        energy_bound(s, horizon=-1)


def test_plan_energy_of_mapping_and_array():
    s = Scenario(
        grid=GridMap.empty(3, 3), agents=(Agent("a", (0, 0), (2, 2)), Agent("b", (2, 0), (0, 0)))
    )
    paths = {"a": [[0, 0], [1, 1], [2, 2]], "b": [[2, 0], [1, 0], [0, 0]]}
    assert plan_energy(s, paths) == 6.0
    assert plan_energy(s, np.array([paths["a"], paths["b"]])) == 6.0
    assert displacement_bound(s) == 6.0
