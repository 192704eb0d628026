"""QA regressions in the Python API, seen from a notebook.

Each test is a real bug that was found by using the toolkit, and stays as a regression test.
"""

from __future__ import annotations

import pytest

import dpcopt
from dpcopt.loading import load_scenario

SCENARIO = (
    "map: {size: [5, 5]}\n"
    "horizon: 6\n"
    "agents:\n"
    "  - {name: a, start: [0, 0], goal: [4, 4]}\n"
    "  - {name: b, start: [4, 0], goal: [0, 4]}\n"
)


def test_qp_horizon_option_on_a_scenario_with_a_horizon(write):
    s = load_scenario(write("s.yaml", SCENARIO))
    r = dpcopt.solve(s, method="qp", start="independent", horizon=9)
    assert r.status in ("feasible", "optimal"), r.message
    assert r.horizon == 9


def test_plot_plan_missing_agent_is_a_value_error(write):
    from dpcopt.plotting import plot_plan

    s = load_scenario(write("s.yaml", SCENARIO))
    with pytest.raises(ValueError, match="b"):
        plot_plan(s, {"a": [[0, 0]] * 7})


def test_plot_plan_without_paths_says_so(write):
    from dpcopt.plotting import plot_plan

    s = load_scenario(write("s.yaml", SCENARIO))
    with pytest.raises((ValueError, TypeError), match="(?i)plan|paths"):
        plot_plan(s, None)


def test_reprs_are_short(write):
    from dpcopt.graph import time_expanded_graphs

    s = load_scenario(write("s.yaml", SCENARIO))
    assert len(repr(time_expanded_graphs(s)[0])) < 400
    assert len(repr(s)) < 600
