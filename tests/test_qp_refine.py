"""Trajectory refinement (``method="qp"``, default ``mode="refine"``): every result passes
the continuous validator and never raises the objective of the grid plan it started from."""

from __future__ import annotations

import numpy as np
import osqp
import pytest
from conftest import EXAMPLES
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from scenarios_for_tests import random_scenario

from dpcopt.continuous import trajectory_length, validate_trajectory
from dpcopt.errors import OptionError
from dpcopt.loading import load_scenario
from dpcopt.scenario import Agent, CommunicationWindow, GridMap, Scenario
from dpcopt.solve import solve
from formulations.qp_problem import objective_value
from formulations.qp_refine import RefineSettings, refine_trajectory


def check_refinement(s: Scenario, grid_paths: np.ndarray, result) -> None:
    """What every refinement must satisfy, checked with the validators and direct evaluation."""
    # A refined plan whose grid cost meets a proved bound is reported optimal by the front door.
    assert result.status in ("feasible", "optimal"), result.message
    if result.status == "optimal":
        assert result.lower_bound == result.cost
    np.testing.assert_array_equal(result.path_array(), grid_paths)
    traj = np.array(result.trajectory)
    assert traj.shape == grid_paths.shape
    # the contract's fields: the trajectory's length, and a bound that does not exceed it
    assert result.trajectory_cost == pytest.approx(trajectory_length(traj))
    assert result.trajectory_lower_bound <= result.trajectory_cost
    d = result.to_dict()
    assert set(d["trajectory"]) == set(s.agent_names)
    # zero only when no agent has anywhere to go (every start is its goal)
    assert (d["trajectory_cost"] > 1e-9) == (trajectory_length(grid_paths) > 0)
    check = validate_trajectory(s, traj, horizon=grid_paths.shape[1] - 1)
    assert check.valid, check.violations
    w = result.extra["weights"]
    f_grid = objective_value(grid_paths, w["length"], w["smooth"])
    f_ref = objective_value(traj, w["length"], w["smooth"])
    assert f_ref <= f_grid + 1e-9 * (1 + f_grid)
    assert result.extra["grid_objective"] == pytest.approx(f_grid)
    assert result.extra["refined_length"] == pytest.approx(trajectory_length(traj))
    assert result.extra["grid_length"] == pytest.approx(trajectory_length(grid_paths))


@pytest.mark.parametrize("method", ["independent", "dpc", "milp"])
@settings(max_examples=15, deadline=None)
@given(seed=st.integers(0, 10**6))
def test_refined_random_plans_are_valid_and_no_worse(method, seed):
    s = random_scenario(
        seed,
        width=(4, 7),
        height=(3, 6),
        blocked=0.2,
        agents=(1, 3),
        linked=0.5,
        ranges=(2.0, 3.0, 5.0),
        all_pairs=False,
        costs=None,
    )
    assume(s is not None)
    options = {"warm_start": None} if method == "milp" else {}
    plan = solve(s, method=method, time_limit=10, **options)
    assume(plan.success)
    grid_paths = plan.path_array()
    result = solve(s, method="qp", start=grid_paths)
    check_refinement(s, grid_paths, result)


@pytest.mark.parametrize(
    "name",
    [
        "crossing-8x8",
        "leader-three-followers",
        "leader-three-followers-obstacles",
        "switching-topology",
    ],
)
def test_refined_examples_from_dpc(name):
    s = load_scenario(EXAMPLES / f"{name}.yaml")
    result = solve(s, method="qp", start="dpc")
    check_refinement(s, result.path_array(), result)
    assert result.extra["refined_length"] < result.extra["grid_length"]


def test_crossing_numbers_describe_what_they_name():
    # SCENARIO.md: cost/lower_bound/gap are the grid plan's; the trajectory has its own.
    s = load_scenario(EXAMPLES / "crossing-8x8.yaml")
    r = solve(s, method="qp", start="dpc")
    grid = validate_trajectory(s, r.path_array())
    assert r.cost == pytest.approx(grid.length)  # distance rule: the grid plan's length
    assert r.lower_bound is not None and r.lower_bound <= r.cost
    assert r.trajectory_cost == pytest.approx(validate_trajectory(s, r.trajectory).length)
    assert r.trajectory_cost <= r.cost  # here the refinement is shorter than the grid plan
    assert r.trajectory_lower_bound <= r.trajectory_cost
    d = r.to_dict()
    assert d["cost"] == r.cost and d["trajectory_cost"] == r.trajectory_cost
    assert d["trajectory_lower_bound"] == r.trajectory_lower_bound


def test_a_staircase_is_straightened():
    # Grid path (0,0) -> (1,0) -> (2,0) -> (3,1): 2 + sqrt 2; the line is sqrt 10.
    s = Scenario(grid=GridMap.empty(4, 2), agents=(Agent("a", (0, 0), (3, 1)),), horizon=3)
    grid_paths = np.array([[[0, 0], [1, 0], [2, 0], [3, 1]]])
    r = solve(s, method="qp", start=grid_paths, smooth_weight=0.0, tolerance=1e-7)
    check_refinement(s, grid_paths, r)
    # Squared steps alone: the straight line at constant speed.
    traj = np.array(r.trajectory)
    np.testing.assert_allclose(traj[0], [[0, 0], [1, 1 / 3], [2, 2 / 3], [3, 1]], atol=1e-4)
    assert r.extra["refined_length"] == pytest.approx(np.sqrt(10), abs=1e-4)


def test_waypoints_keep_clear_of_a_wall_corner():
    # Around the block: the straight line would cut through it.
    s = Scenario(
        grid=GridMap.from_rows(["....", ".@@.", "...."]),
        agents=(Agent("a", (0, 1), (3, 1)),),
        horizon=5,
    )
    grid_paths = np.array([[[0, 1], [0, 0], [1, 0], [2, 0], [3, 0], [3, 1]]])
    r = solve(s, method="qp", start=grid_paths)
    check_refinement(s, grid_paths, r)
    traj = np.array(r.trajectory)
    # Above the block's top edge y = 0.5 by the clearance, wherever x spans the block.
    over = (traj[0, :, 0] > 0.5) & (traj[0, :, 0] < 2.5)
    assert np.all(traj[0, over, 1] <= 0.5 - 0.05 + 1e-9)


def test_following_at_exactly_the_separation_stays_valid():
    # MAPF convention: b follows a one cell behind through a bend.
    s = Scenario(
        grid=GridMap.empty(4, 4),
        agents=(Agent("a", (1, 0), (3, 2)), Agent("b", (0, 0), (3, 1))),
        moves=4,
        separation=1.0,
        separation_check="steps",
        horizon=5,
    )
    a = [[1, 0], [2, 0], [3, 0], [3, 1], [3, 2], [3, 2]]
    b = [[0, 0], [1, 0], [2, 0], [3, 0], [3, 1], [3, 1]]
    grid_paths = np.array([a, b])
    check_refinement(s, grid_paths, solve(s, method="qp", start=grid_paths))


def test_communication_is_kept_inside_pi():
    s = Scenario(
        grid=GridMap.empty(8, 4),
        agents=(Agent("a", (0, 0), (7, 0)), Agent("b", (0, 2), (7, 2))),
        communication=(CommunicationWindow(0, None, ((0, 1),), 2.0),),
        separation=1.0,
        horizon=8,
    )
    r = solve(s, method="qp", start="dpc")
    check_refinement(s, r.path_array(), r)
    traj = np.array(r.trajectory)
    assert np.linalg.norm(traj[0] - traj[1], axis=1).max() <= 2.0 + 1e-9


def test_osqp_is_set_up_once_and_updated_between_iterations(monkeypatch):
    calls = {"setup": 0, "update_Ax": 0}
    real_setup, real_update = osqp.OSQP.setup, osqp.OSQP.update

    def setup(self, *args, **kwargs):
        calls["setup"] += 1
        return real_setup(self, *args, **kwargs)

    def update(self, **kwargs):
        calls["update_Ax"] += "Ax" in kwargs
        return real_update(self, **kwargs)

    monkeypatch.setattr(osqp.OSQP, "setup", setup)
    monkeypatch.setattr(osqp.OSQP, "update", update)
    s = Scenario(
        grid=GridMap.empty(5, 5),
        agents=(Agent("a", (0, 0), (4, 4)), Agent("b", (4, 0), (0, 4))),
        separation=1.0,
        horizon=8,
    )
    grid_paths = np.array(
        [
            [[0, 0], [1, 1], [2, 2], [3, 3], [4, 4], [4, 4], [4, 4], [4, 4], [4, 4]],
            [[4, 0], [4, 0], [4, 0], [4, 0], [3, 1], [2, 2], [1, 3], [0, 4], [0, 4]],
        ]
    )
    ref = refine_trajectory(s, grid_paths)
    assert ref.iterations >= 3
    assert calls["setup"] == 1
    assert calls["update_Ax"] == ref.iterations - 1


def test_invalid_starting_plan_is_not_refined():
    s = Scenario(
        grid=GridMap.empty(3, 1),
        agents=(Agent("a", (0, 0), (2, 0)), Agent("b", (2, 0), (0, 0))),
        separation=1.0,
        horizon=2,
    )
    head_on = np.array([[[0, 0], [1, 0], [2, 0]], [[2, 0], [1, 0], [0, 0]]])
    r = solve(s, method="qp", start=head_on)
    assert r.status == "unknown" and "not valid" in r.message and r.violations
    with pytest.raises(ValueError, match="valid starting plan"):
        refine_trajectory(s, head_on)


def test_infeasible_start_method_is_reported_as_infeasible():
    s = Scenario(grid=GridMap.from_rows([".@."]), agents=(Agent("a", (0, 0), (2, 0)),), horizon=3)
    r = solve(s, method="qp", start="independent", precheck=False)  # not the front door's proof
    assert r.status == "infeasible" and "independent" in r.message


def test_refine_options_are_checked():
    s = Scenario(grid=GridMap.empty(3, 1), agents=(Agent("a", (0, 0), (2, 0)),), horizon=2)
    good = np.array([[[0, 0], [1, 0], [2, 0]]])
    with pytest.raises(OptionError, match="start"):
        solve(s, method="qp", start="qp")
    with pytest.raises(OptionError, match="smooth_weight"):
        solve(s, method="qp", start=good, smooth_weight=-1.0)
    with pytest.raises(OptionError, match="clearance"):
        solve(s, method="qp", start=good, clearance=0.5)
    with pytest.raises(OptionError, match="start"):
        solve(s, method="qp", start=[[0, 0], [1, 0]])
    with pytest.raises(OptionError, match="start"):
        solve(s, method="qp", start=np.array([[[0, 0], [1, 0], [2, 0], [2, 0]]]))
    with pytest.raises(OptionError, match="integer"):
        solve(s, method="qp", start=good + 0.5)


def test_zero_iterations_return_the_grid_plan():
    s = Scenario(grid=GridMap.empty(3, 2), agents=(Agent("a", (0, 0), (2, 1)),), horizon=2)
    grid_paths = np.array([[[0, 0], [1, 0], [2, 1]]])
    ref = refine_trajectory(s, grid_paths, settings=RefineSettings(max_iterations=0))
    np.testing.assert_array_equal(ref.trajectory, grid_paths)
    assert ref.objective == ref.grid_objective
