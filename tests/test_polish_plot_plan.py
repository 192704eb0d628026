"""The plan figures read plans through ``Plan.from_any``: a Result, a Plan and a mapping draw alike."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np
import pytest

import dpcopt
from dpcopt.errors import PlanError
from dpcopt.plan import Plan
from dpcopt.plotting import plot_plan
from dpcopt.plotting.plan import plan_cells
from dpcopt.scenario import Agent, GridMap, Scenario
from dpcopt.validate import validate_plan

S = Scenario(
    grid=GridMap.from_rows(["....", ".@..", "...."]),
    agents=(Agent("a", (0, 0), (3, 2)), Agent("b", (3, 0), (0, 2))),
    moves=4,
    horizon=6,
)


def _lines(plan) -> list[np.ndarray]:
    ax = plot_plan(S, plan)
    try:
        return [np.column_stack([ln.get_xdata(), ln.get_ydata()]) for ln in ax.lines]
    finally:
        plt.close(ax.figure)


def test_a_result_a_plan_and_a_mapping_draw_the_same_paths():
    r = dpcopt.solve(S, method="independent")
    assert r.paths is not None and validate_plan(S, r.path_array(), horizon=r.horizon).valid
    plan = Plan.from_any(S, r)
    mapping = {name: [list(c) for c in cells] for name, cells in reversed(r.paths.items())}
    drawn = [_lines(x) for x in (r, plan, mapping, plan.array)]
    for other in drawn[1:]:
        assert len(other) == len(drawn[0]) == S.num_agents
        for a, b in zip(drawn[0], other):
            np.testing.assert_array_equal(a, b)
    # each line is its agent's path in scenario order, within the fixed jitter of the figure
    for k, line in enumerate(drawn[0]):
        assert np.abs(line - plan.array[k]).max() <= 0.12


def test_the_reader_is_plan_from_any():
    r = dpcopt.solve(S, method="independent")
    np.testing.assert_array_equal(plan_cells(S, r), Plan.from_any(S, r).array)
    assert plan_cells(S, r).dtype == float
    with pytest.raises(PlanError, match=r"plan\.c: agent not in the scenario"):
        plan_cells(S, {**r.paths, "c": [(0, 0)] * 7})  # the old reader ignored extra agents
    with pytest.raises(PlanError, match="integer cells"):
        plan_cells(S, plan_cells(S, r) + 0.5)  # the old reader drew off-cell points


def test_a_result_without_a_plan_says_how_to_draw_the_map():
    r = dpcopt.solve(S, method="dpc", horizon=1)
    assert r.status == "infeasible" and r.paths is None
    with pytest.raises(PlanError, match="no plan to draw.*plot_scenario"):
        plot_plan(S, r)
