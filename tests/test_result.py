"""A Result that reads well in a notebook: repr, HTML table, plot, optional JSON fields."""

from __future__ import annotations

import matplotlib.pyplot as plt

import dpcopt
from dpcopt.scenario import Agent, GridMap, Scenario

S = Scenario(grid=GridMap.empty(4, 2), agents=(Agent("a", (0, 0), (3, 1)),), horizon=3)


def test_repr_leads_with_status_message_cost_bound_and_gap():
    r = dpcopt.solve(S, method="independent")
    text = repr(r)
    assert text.startswith("Result(status='optimal', method='independent'")
    assert text.index("cost=") < text.index("lower_bound=") < text.index("gap=")
    assert "(independent)" in text and "gap=0.00%" in text
    html = r._repr_html_()
    assert html.startswith("<table>") and html.index("status") < html.index("gap")


def test_grid_results_carry_no_trajectory_fields():
    d = dpcopt.solve(S, method="independent").to_dict()
    assert not {"trajectory", "trajectory_cost", "trajectory_lower_bound"} & set(d)


def test_qp_results_carry_them_and_the_html_shows_them():
    r = dpcopt.solve(S, method="qp", start="independent")
    d = r.to_dict()
    assert list(d["trajectory"]) == ["a"] and len(d["trajectory"]["a"]) == S.horizon + 1
    assert d["trajectory_cost"] <= d["cost"] + 1e-9  # a lone agent: refinement only shortens
    assert d["trajectory_lower_bound"] <= d["trajectory_cost"]
    assert "trajectory cost" in r._repr_html_() and "trajectory_cost=" in repr(r)
    assert not r.trajectory.flags.writeable


def test_result_plot_returns_axes_with_the_plan():
    r = dpcopt.solve(S, method="independent")
    ax = r.plot(S)
    try:
        assert ax.figure is not None and len(ax.lines) >= 1
    finally:
        plt.close(ax.figure)
