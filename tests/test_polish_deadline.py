"""``--time-limit`` is kept by the default horizon's searches on a large map (no full search first).

A map of more than ``SCIPY_NODES`` free cells is searched level by level with
the deadline checked between levels; a limit of a microsecond runs out at the
first check, so the stage named in the message shows where the limit was kept.
"""

from __future__ import annotations

import pytest

from dpcopt.compare import compare_methods
from dpcopt.graph import SCIPY_NODES
from dpcopt.scenario import Agent, GridMap, Scenario

TINY = 1e-6  # seconds: expired at the first check


def _big() -> Scenario:
    # A new map object each time: the searches are cached per map.
    grid = GridMap.empty(300, 300)
    assert grid.width * grid.height > SCIPY_NODES
    agents = (Agent("a", (0, 0), (299, 0)), Agent("b", (0, 299), (299, 299)))
    return Scenario(grid=grid, agents=agents, moves=4)


def test_compare_does_not_search_past_the_limit():
    c = compare_methods(_big(), ["independent"], time_limit=TINY)
    assert c.horizon is None and c.best_bound is None
    assert [r.status for r in c.rows] == ["unknown"]
    assert any("graph building" in n and "no bound is compared" in n for n in c.notes)
    assert "at an unknown horizon" in repr(c)


def test_lp_stops_in_the_graph_searches():
    from formulations.lp import solve_lp

    out = solve_lp(_big(), time_limit=TINY)
    assert out.status == "unknown"
    assert "graph building" in out.message


@pytest.mark.parametrize("horizon", [None, 500])
def test_energy_bound_keeps_its_time_limit(horizon):
    from formulations.qp_bound import energy_bound

    b = energy_bound(_big(), horizon=horizon, time_limit=TINY)
    assert b.status == "unknown" and b.bound is None
    assert "graph building" in b.message
    assert b.horizon == horizon


@pytest.mark.parametrize("method", ["dpc", "milp"])
def test_dpc_and_milp_stop_in_the_graph_searches(method):
    if method == "dpc":
        from dpcopt.dpc import solve_dpc as solve
    else:
        from formulations.milp import solve_milp as solve

    out = solve(_big(), time_limit=TINY)
    assert out.status == "unknown"
    assert "graph building" in out.message
