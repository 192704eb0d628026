"""Plan costs under both rules of SCENARIO.md, from the paths alone."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from dpcopt.scenario import Agent, GridMap, Scenario
from dpcopt.validate import plan_cost, validate_plan


def one(goal=(2, 0), start=(0, 0), **kw) -> Scenario:
    return Scenario(grid=GridMap.empty(5, 5), agents=(Agent("a", start, goal),), **kw)


def test_time_cost_counts_waits_at_the_goal_before_a_later_departure():
    # reach the goal at t=3, leave at 4, return at 6: pays 6
    path = [[0, 0], [1, 0], [2, 1], [2, 0], [2, 1], [2, 1], [2, 0], [2, 0], [2, 0]]
    s = one(cost="time")
    assert plan_cost(s, {"a": path}) == 6.0
    check = validate_plan(s, {"a": path})
    assert check.valid and check.cost == check.cost_time == 6.0


def test_time_cost_is_zero_for_an_agent_that_starts_at_its_goal():
    s = Scenario(
        grid=GridMap.empty(3, 1), agents=(Agent("a", (0, 0), (0, 0)), Agent("b", (1, 0), (2, 0)))
    )
    assert plan_cost(s, {"a": [[0, 0]] * 3, "b": [[1, 0], [2, 0], [2, 0]]}, "time") == 1.0


def test_distance_cost_diagonals_cost_sqrt2_and_waiting_is_free():
    s = one(goal=(3, 2))
    path = [[0, 0], [1, 1], [1, 1], [2, 2], [3, 2], [3, 2]]
    assert plan_cost(s, {"a": path}) == pytest.approx(2 * math.sqrt(2) + 1, abs=1e-12)
    assert plan_cost(s, {"a": path}, "time") == 4.0


def test_both_costs_reported_whatever_the_scenario_rule():
    path = {"a": [[0, 0], [1, 1], [2, 0]]}
    d = validate_plan(one(cost="distance"), path)
    t = validate_plan(one(cost="time"), path)
    assert (d.cost_distance, d.cost_time) == (t.cost_distance, t.cost_time)
    assert d.cost == d.cost_distance == pytest.approx(2 * math.sqrt(2), abs=1e-12)
    assert t.cost == t.cost_time == 2.0


def test_time_cost_undefined_when_an_agent_misses_its_goal():
    check = validate_plan(one(cost="time"), {"a": [[0, 0], [1, 0]]})
    assert check.cost is None and check.cost_time is None and check.cost_distance == 1.0
    with pytest.raises(ValueError, match="does not end at its goal"):
        plan_cost(one(), {"a": [[0, 0], [1, 0]]}, "time")


def test_plan_cost_rejects_unknown_rules_and_unusable_paths():
    with pytest.raises(ValueError, match="distance, time"):
        plan_cost(one(), {"a": [[0, 0]]}, "fuel")
    with pytest.raises(ValueError, match="missing_agent"):
        plan_cost(one(), {})
    with pytest.raises(ValueError, match="malformed"):
        plan_cost(one(), {"a": [[0, 0], [0.5, 0]]})


@settings(max_examples=50, deadline=None)
@given(
    st.lists(
        st.sampled_from([(0, 0), (1, 0), (-1, 0), (0, 1), (0, -1), (1, 1), (-1, 1)]), max_size=12
    )
)
def test_costs_match_a_step_by_step_recount(steps):
    cells = [(20, 20)]
    for dx, dy in steps:
        cells.append((cells[-1][0] + dx, cells[-1][1] + dy))
    goal = cells[-1]
    s = Scenario(grid=GridMap.empty(40, 40), agents=(Agent("a", (20, 20), goal),))
    expected_distance = sum(math.hypot(dx, dy) for dx, dy in steps)
    expected_time = max([t + 1 for t, c in enumerate(cells) if c != goal], default=0)
    path = {"a": [list(c) for c in cells]}
    assert abs(plan_cost(s, path, "distance") - expected_distance) <= 1e-9
    assert plan_cost(s, path, "time") == expected_time
    arr = np.array([cells])
    assert plan_cost(s, arr, "time") == expected_time


def test_costs_of_paths_of_different_lengths_are_summed_per_agent():
    s = Scenario(
        grid=GridMap.empty(4, 4), agents=(Agent("a", (0, 0), (1, 0)), Agent("b", (3, 3), (1, 1)))
    )
    paths = {"a": [[0, 0], [1, 0], [1, 0]], "b": [[3, 3], [2, 2], [2, 1], [1, 1], [1, 1]]}
    assert plan_cost(s, paths, "time") == 1 + 3
    assert plan_cost(s, paths, "distance") == pytest.approx(1 + math.sqrt(2) + 1 + 1, abs=1e-12)
