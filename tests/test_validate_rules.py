"""The validator on hand-made plans: one test per rule of SCENARIO.md, exact violations expected."""

from __future__ import annotations

import math

import numpy as np
import pytest

from dpcopt.scenario import Agent, CommunicationWindow, GridMap, Scenario
from dpcopt.validate import PlanCheck, Violation, validate_plan

SQRT2 = math.sqrt(2.0)


def scenario(agents, *, rows=None, size=(6, 6), **options) -> Scenario:
    grid = GridMap.from_rows(rows) if rows is not None else GridMap.empty(*size)
    return Scenario(grid=grid, agents=tuple(Agent(n, s, g) for n, s, g in agents), **options)


def only(check: PlanCheck, kind: str) -> list[Violation]:
    return [v for v in check.violations if v.kind == kind]


# -- a valid plan ---------------------------------------------------------------
def test_valid_plan_has_no_violations_and_both_costs():
    s = scenario([("a", (0, 0), (2, 2)), ("b", (5, 0), (5, 2))], separation=1.0, horizon=3)
    check = validate_plan(
        s, {"a": [[0, 0], [1, 1], [2, 2], [2, 2]], "b": [[5, 0], [5, 1], [5, 1], [5, 2]]}
    )
    assert check.valid and check.violations == ()
    assert check.horizon == 3
    assert check.cost_distance == pytest.approx(2 * SQRT2 + 2.0, abs=1e-12)
    assert check.cost_time == 2 + 3
    assert check.cost == check.cost_distance  # listed agents default to cost: distance


# -- rule 1: start, goal, free cells --------------------------------------------
def test_wrong_start_and_goal_measure_the_distance_to_the_required_cell():
    s = scenario([("a", (0, 0), (3, 0))], horizon=2)
    check = validate_plan(s, {"a": [[1, 0], [2, 0], [2, 1]]})
    assert check.violations == (
        Violation("start", ("a",), 0, 1.0, 0.0),
        Violation("goal", ("a",), 2, SQRT2, 0.0),
    )
    assert "expected its start (0, 0)" in str(check.violations[0])


def test_off_map_cells_are_reported_per_step():
    s = scenario([("a", (0, 0), (0, 0))], size=(3, 2), horizon=4)
    check = validate_plan(s, {"a": [[0, 0], [-1, 0], [-1, -1], [0, 0], [0, 0]]})
    assert only(check, "off_map") == [
        Violation("off_map", ("a",), 1, None, None),
        Violation("off_map", ("a",), 2, None, None),
    ]
    assert check.kinds() == {"off_map"}  # (-1,-1)->(0,0) is a diagonal: legal under 8 moves


def test_blocked_cells():
    s = scenario([("a", (0, 0), (2, 0))], rows=["...", ".@."], horizon=4)
    check = validate_plan(s, {"a": [[0, 0], [0, 1], [1, 1], [2, 1], [2, 0]]})
    assert check.violations == (Violation("blocked", ("a",), 2, None, None),)
    assert "(1, 1) is blocked" in str(check.violations[0])


# -- rule 2: moves and corner cutting ---------------------------------------------
def test_four_moves_forbid_diagonals_eight_moves_allow_them():
    plan = {"a": [[0, 0], [1, 1], [1, 1]]}
    four = scenario([("a", (0, 0), (1, 1))], moves=4, horizon=2)
    eight = scenario([("a", (0, 0), (1, 1))], moves=8, horizon=2)
    assert validate_plan(four, plan).violations == (Violation("move", ("a",), 0, SQRT2, 1.0),)
    assert validate_plan(eight, plan).valid


def test_jumps_are_illegal_under_both_neighbourhoods():
    plan = {"a": [[0, 0], [2, 0], [2, 1]]}
    for moves, bound in ((4, 1.0), (8, SQRT2)):
        s = scenario([("a", (0, 0), (2, 1))], moves=moves, horizon=2)
        assert validate_plan(s, plan).violations == (Violation("move", ("a",), 0, 2.0, bound),)


def test_waiting_is_always_legal():
    s = scenario([("a", (0, 0), (1, 0))], moves=4, horizon=4)
    assert validate_plan(s, {"a": [[0, 0], [0, 0], [0, 0], [1, 0], [1, 0]]}).valid


def test_diagonal_cutting_a_blocked_corner():
    # (1, 0) is blocked: (0, 0) -> (1, 1) cuts it, (0, 1) -> (1, 1) -> ... does not
    s = scenario([("a", (0, 0), (1, 1))], rows=[".@", ".."], moves=8, horizon=2)
    check = validate_plan(s, {"a": [[0, 0], [1, 1], [1, 1]]})
    assert check.violations == (Violation("corner", ("a",), 0, None, None),)
    assert "corner (1, 0)" in str(check.violations[0])
    assert validate_plan(s, {"a": [[0, 0], [0, 1], [1, 1]]}).valid


def test_corner_cutting_is_checked_in_both_orientations_and_directions():
    rows = ["...", ".@.", "..."]
    # around the centre block by diagonals only: every one of them cuts (1, 1)
    path = [[1, 0], [2, 1], [1, 2], [0, 1], [1, 0]]
    s = scenario([("a", (1, 0), (1, 0))], rows=rows, moves=8, horizon=4)
    check = validate_plan(s, {"a": path})
    assert check.violations == tuple(Violation("corner", ("a",), t, None, None) for t in range(4))


# -- rule 3: separation along motion ----------------------------------------------
def test_motion_head_on_swap_is_a_separation_violation():
    s = scenario([("a", (0, 0), (1, 0)), ("b", (1, 0), (0, 0))], separation=1.0, horizon=1)
    check = validate_plan(s, {"a": [[0, 0], [1, 0]], "b": [[1, 0], [0, 0]]})
    assert check.violations == (Violation("separation", ("a", "b"), 0, 0.0, 1.0),)
    assert str(check.violations[0]) == "separation: a, b between t=0 and t=1: closest 0 < 1"


def test_motion_crossing_diagonals_meet_in_the_middle():
    s = scenario([("a", (0, 0), (1, 1)), ("b", (1, 0), (0, 1))], separation=1.0, horizon=1)
    plan = {"a": [[0, 0], [1, 1]], "b": [[1, 0], [0, 1]]}
    assert validate_plan(s, plan).violations == (Violation("separation", ("a", "b"), 0, 0.0, 1.0),)


def test_motion_turning_a_corner_right_behind_another_agent():
    # b follows a into (1, 0) while a turns down to (1, 1): they come within sqrt(1/2)
    s = scenario([("a", (1, 0), (1, 1)), ("b", (0, 0), (1, 0))], separation=1.0, horizon=1)
    plan = {"a": [[1, 0], [1, 1]], "b": [[0, 0], [1, 0]]}
    assert validate_plan(s, plan).violations == (
        Violation("separation", ("a", "b"), 0, math.sqrt(0.5), 1.0),
    )


def test_motion_following_in_a_straight_line_is_allowed():
    s = scenario([("a", (1, 0), (3, 0)), ("b", (0, 0), (2, 0))], separation=1.0, horizon=2)
    assert validate_plan(s, {"a": [[1, 0], [2, 0], [3, 0]], "b": [[0, 0], [1, 0], [2, 0]]}).valid


def test_motion_reports_every_pair_and_step():
    # three agents sharing a cell for two motion steps: 3 pairs x 2 steps
    s = scenario(
        [("a", (0, 0), (3, 0)), ("b", (0, 1), (3, 1)), ("c", (0, 2), (3, 2))],
        separation=0.5,
        horizon=3,
    )
    plan = {"a": [[0, 0], [1, 1], [1, 1], [3, 0]], "b": [[0, 1], [1, 1], [2, 1], [3, 1]]}
    plan["c"] = [[0, 2], [1, 1], [1, 1], [3, 2]]
    seps = only(validate_plan(s, plan), "separation")
    at = {(v.agents, v.step) for v in seps}
    assert {(("a", "c"), 0), (("a", "c"), 1), (("a", "b"), 0), (("b", "c"), 0)} <= at
    assert all(v.value < 0.5 and v.bound == 0.5 for v in seps)
    assert [v.step for v in seps] == sorted(v.step for v in seps)


def test_separation_larger_than_one_cell():
    s = scenario([("a", (0, 0), (0, 0)), ("b", (2, 2), (1, 1))], separation=2.0, horizon=1)
    check = validate_plan(s, {"a": [[0, 0], [0, 0]], "b": [[2, 2], [1, 1]]})
    assert check.violations == (Violation("separation", ("a", "b"), 0, SQRT2, 2.0),)


def test_horizon_zero_checks_the_single_step():
    s = scenario([("a", (0, 0), (0, 0)), ("b", (1, 0), (1, 0))], separation=1.5, horizon=0)
    check = validate_plan(s, {"a": [[0, 0]], "b": [[1, 0]]})
    assert check.violations == (Violation("separation", ("a", "b"), 0, 1.0, 1.5),)


# -- rule 3: separation at the steps (MAPF) ---------------------------------------
def steps_scenario(agents, **kw):
    return scenario(agents, separation=1.0, separation_check="steps", **kw)


def test_steps_swap_is_a_swap_violation_not_a_separation():
    s = steps_scenario([("a", (0, 0), (1, 0)), ("b", (1, 0), (0, 0))], horizon=1)
    check = validate_plan(s, {"a": [[0, 0], [1, 0]], "b": [[1, 0], [0, 0]]})
    assert check.violations == (Violation("swap", ("a", "b"), 0, None, None),)


def test_steps_shared_cell_is_a_separation_at_that_step():
    s = steps_scenario([("a", (0, 0), (2, 0)), ("b", (1, 1), (1, 2))], horizon=2)
    check = validate_plan(s, {"a": [[0, 0], [1, 0], [2, 0]], "b": [[1, 1], [1, 0], [1, 2]]})
    # b's jump back is a move violation; the shared cell at t=1 is the separation one
    assert only(check, "separation") == [Violation("separation", ("a", "b"), 1, 0.0, 1.0)]
    assert str(only(check, "separation")[0]) == "separation: a, b at t=1: distance 0 < 1"
    assert only(check, "swap") == []


def test_steps_allows_crossing_diagonals_and_following_around_a_corner():
    s = steps_scenario([("a", (0, 0), (1, 1)), ("b", (1, 0), (0, 1))], horizon=1)
    assert validate_plan(s, {"a": [[0, 0], [1, 1]], "b": [[1, 0], [0, 1]]}).valid
    s = steps_scenario([("a", (1, 0), (1, 1)), ("b", (0, 0), (1, 0))], horizon=1)
    assert validate_plan(s, {"a": [[1, 0], [1, 1]], "b": [[0, 0], [1, 0]]}).valid


def test_no_separation_rule_when_r_is_zero():
    for check_rule in ("motion", "steps"):
        s = scenario(
            [("a", (0, 0), (1, 0)), ("b", (1, 0), (0, 0))],
            separation=0.0,
            separation_check=check_rule,
            horizon=1,
        )
        assert validate_plan(s, {"a": [[0, 0], [1, 0]], "b": [[1, 0], [0, 0]]}).valid


# -- rule 4: communication ----------------------------------------------------------
def test_communication_all_pairs_every_step():
    s = scenario(
        [("a", (0, 0), (3, 0)), ("b", (0, 1), (0, 1))],
        communication=(CommunicationWindow(0, None, ((0, 1),), 2.0),),
        horizon=3,
    )
    check = validate_plan(s, {"a": [[0, 0], [1, 0], [2, 0], [3, 0]], "b": [[0, 1]] * 4})
    assert check.violations == (
        Violation("communication", ("a", "b"), 2, math.sqrt(5.0), 2.0),
        Violation("communication", ("a", "b"), 3, math.sqrt(10.0), 2.0),
    )


def test_communication_per_window_with_an_overridden_distance():
    # window 0..1: a-b within 2; window 2..3: b-c within 3 (override)
    windows = (CommunicationWindow(0, 1, ((0, 1),), 2.0), CommunicationWindow(2, 3, ((1, 2),), 3.0))
    s = scenario(
        [("a", (0, 0), (0, 0)), ("b", (2, 0), (5, 0)), ("c", (5, 5), (5, 3))],
        communication=windows,
        horizon=3,
    )
    plan = {
        "a": [[0, 0]] * 4,
        "b": [[2, 0], [3, 0], [4, 0], [5, 0]],  # a-b: 2, 3 (t=1 broken), 4, 5 (inactive)
        "c": [
            [5, 5],
            [5, 4],
            [5, 4],
            [5, 3],
        ],  # b-c at t=2: sqrt(17) > 3; t=3: 3 (ok, on the bound)
    }
    assert validate_plan(s, plan).violations == (
        Violation("communication", ("a", "b"), 1, 3.0, 2.0),
        Violation("communication", ("b", "c"), 2, math.sqrt(17.0), 3.0),
    )


def test_last_window_stays_active_past_its_end():
    windows = (CommunicationWindow(0, 0, ((0, 1),), 5.0), CommunicationWindow(1, 1, ((0, 1),), 1.0))
    s = scenario(
        [("a", (0, 0), (0, 0)), ("b", (1, 0), (3, 0))], communication=windows
    )  # no horizon
    check = validate_plan(s, {"a": [[0, 0]] * 4, "b": [[1, 0], [1, 0], [2, 0], [3, 0]]})
    assert check.horizon == 3
    assert check.violations == (
        Violation("communication", ("a", "b"), 2, 2.0, 1.0),
        Violation("communication", ("a", "b"), 3, 3.0, 1.0),
    )


def test_window_beyond_a_shorter_plan_is_ignored():
    windows = (CommunicationWindow(0, 1, ((0, 1),), 5.0), CommunicationWindow(2, 9, ((0, 1),), 1.0))
    s = scenario([("a", (0, 0), (0, 0)), ("b", (1, 0), (3, 0))], communication=windows)
    assert validate_plan(s, {"a": [[0, 0]] * 2, "b": [[1, 0], [3, 0]]}, horizon=1).kinds() == {
        "move"
    }


# -- array input and ordering --------------------------------------------------------
def test_array_input_matches_mapping_input():
    s = scenario([("a", (0, 0), (1, 0)), ("b", (1, 0), (0, 0))], separation=1.0, horizon=1)
    arr = np.array([[[0, 0], [1, 0]], [[1, 0], [0, 0]]])
    assert validate_plan(s, arr) == validate_plan(s, {"a": arr[0].tolist(), "b": arr[1].tolist()})


def test_violations_come_in_the_order_of_kinds():
    s = scenario([("a", (0, 0), (2, 0)), ("b", (1, 0), (0, 0))], separation=1.0, moves=4, horizon=1)
    check = validate_plan(s, {"a": [[0, 0], [1, 1]], "b": [[1, 0], [0, 0]]})
    assert [v.kind for v in check.violations] == ["goal", "move", "separation"]
