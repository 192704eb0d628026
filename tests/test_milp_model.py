"""The exact model's parts: pricing, conflict cliques, status table, levels, options."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
import scipy.sparse as sp

import dpcopt
from dpcopt.errors import OptionError
from dpcopt.graph import grid_graph
from dpcopt.scenario import Agent, GridMap, Scenario
from dpcopt.validate import plan_cost
from formulations.conflicts import cell_clique_rows, move_clique_rows
from formulations.highs import run_highs
from formulations.levels import Levels, agent_extras
from formulations.linear import LinearModel
from formulations.model import build_model
from formulations.status import kind_of

# A corridor with a pocket above x = 3.
CORRIDOR = GridMap.from_rows(["@@@.@@@", "......."])


def _feasible(model: LinearModel, x: np.ndarray) -> bool:
    return bool(
        np.allclose(model.a_eq @ x, model.b_eq) and np.all(model.a_ub @ x <= model.b_ub + 1e-9)
    )


def _min_cost_of_cells(model: LinearModel, paths: np.ndarray) -> float:
    """The cheapest way the model can represent exactly these cells (occupancies fixed)."""
    k, tau1, _ = paths.shape
    n_cells = len(model.cells)
    index = {tuple(c): i for i, c in enumerate(model.cells.tolist())}
    rows = [
        (a * tau1 + t) * n_cells + index[tuple(paths[a, t])] for a in range(k) for t in range(tau1)
    ]
    fix = model.occupancy[rows]
    fixed = LinearModel(
        **{
            **{f: getattr(model, f) for f in model.__dataclass_fields__},
            "a_eq": sp.vstack([model.a_eq, fix], format="csr"),
            "b_eq": np.concatenate([model.b_eq, np.ones(fix.shape[0])]),
        }
    )
    run = run_highs(fixed, integral=True, mip_gap=0.0, interface="highspy")
    assert run.kind == "optimal"
    return run.objective


def test_a_wait_at_the_goal_before_a_later_departure_is_charged():
    """At the goal at t = 3, waits, leaves at t = 5, back at t = 6: cost 6 (not 4, not 3)."""
    s = Scenario(
        grid=CORRIDOR, agents=(Agent("a", (0, 1), (3, 1)),), moves=4, cost="time", horizon=7
    )
    path = np.array([[[0, 1], [1, 1], [2, 1], [3, 1], [3, 1], [3, 0], [3, 1], [3, 1]]])
    model = build_model(s)
    x = model.start_vector(path)
    assert _feasible(model, x)
    assert float(model.c @ x) == 6.0
    assert plan_cost(s, {"a": path[0].tolist()}) == 6.0  # the validator agrees
    assert _min_cost_of_cells(model, path) == 6.0  # no cheaper encoding of the same cells
    np.testing.assert_array_equal(model.invert(x), path)


def test_distance_rule_prices_moves_and_waits_are_free():
    s = Scenario(
        grid=CORRIDOR, agents=(Agent("a", (0, 1), (3, 1)),), moves=8, cost="distance", horizon=6
    )
    path = np.array([[[0, 1], [1, 1], [1, 1], [2, 1], [3, 1], [3, 0], [3, 1]]])
    model = build_model(s)
    x = model.start_vector(path)
    assert _feasible(model, x)
    assert float(model.c @ x) == pytest.approx(5.0)  # five unit moves and a free wait
    with pytest.raises(ValueError):  # (2, 1) -> (3, 0) would cut the corner of (2, 0)
        model.start_vector(np.array([[[0, 1], [1, 1], [1, 1], [2, 1], [3, 0], [3, 1], [3, 1]]]))


def _segment_min(p, q):
    qq = q @ q
    s = 0.0 if qq == 0 else min(1.0, max(0.0, -(p @ q) / qq))
    return float(np.linalg.norm(p + s * q))


@pytest.mark.parametrize(
    "moves,r,check",
    [
        (4, 1.0, "steps"),
        (8, 1.0, "steps"),
        (4, 1.0, "motion"),
        (8, 1.0, "motion"),
        (8, 1.5, "motion"),
        (8, 2.0, "steps"),
    ],
)
def test_clique_rows_are_cliques_and_cover_every_conflict(moves, r, check):
    """Checked pair by pair against the contract's geometry on a small map with an obstacle."""
    g = grid_graph(GridMap.from_rows(["....", ".@..", "...."]), moves)
    cells = g.cells.astype(float)
    legal = [
        (u, m) for u in range(g.num_nodes) for m in range(g.num_moves) if g.neighbors[u, m] >= 0
    ]

    def ends(u, m):
        return cells[u], cells[g.neighbors[u, m]]

    def cell_conflict(a, b):
        return np.linalg.norm(cells[a] - cells[b]) < r - 1e-9

    def move_conflict(e, f):
        (a0, a1), (b0, b1) = ends(*e), ends(*f)
        if check == "motion":
            return _segment_min(a0 - b0, (a1 - a0) - (b1 - b0)) < r - 1e-9
        at_ends = min(np.linalg.norm(a0 - b0), np.linalg.norm(a1 - b1)) < r - 1e-9
        return at_ends or (np.array_equal(a0, b1) and np.array_equal(a1, b0))

    cell_rows = [set(row.tolist()) for row in cell_clique_rows(g, r)]
    for row in cell_rows:
        assert all(cell_conflict(a, b) for a, b in itertools.combinations(row, 2))
    for a in range(g.num_nodes):
        for b in range(a, g.num_nodes):
            if cell_conflict(a, b):
                assert any(a in row and b in row for row in cell_rows), (a, b)
    move_rows = [
        {(int(c) // g.num_moves, int(c) % g.num_moves) for c in row}
        for row in move_clique_rows(g, r, check)
    ]
    for row in move_rows:
        assert all(move_conflict(e, f) for e, f in itertools.combinations(row, 2))
    for e, f in itertools.combinations_with_replacement(legal, 2):
        if not move_conflict(e, f):
            continue
        # e = (u, m) starts at node u and ends at neighbors[u, m]
        if cell_conflict(e[0], f[0]) or cell_conflict(g.neighbors[e], g.neighbors[f]):
            continue  # excluded by the cell rows at one end of the step
        assert any(e in row and f in row for row in move_rows), (e, f)


def test_status_table():
    assert kind_of("kOptimal") == "optimal" and kind_of("user_limit") == "limit"
    assert kind_of("kUnboundedOrInfeasible") == "infeasible" and kind_of("weird") == "error"


def test_extras_contain_every_achievable_cost():
    """Every path cost of an agent alone lies in its extras set (paths enumerated)."""
    grid = GridMap.empty(4, 3)
    start, goal, tau = (0, 0), (3, 2), 5
    paths = [[start]]
    g = grid_graph(grid, 8)
    for _ in range(tau):
        paths = [
            p + [tuple(g.cells[v])] for p in paths for v in g.neighbors[g.node(p[-1])] if v >= 0
        ]
    costs = {
        round(sum(math.dist(a, b) for a, b in zip(p, p[1:])), 7) for p in paths if p[-1] == goal
    }
    bound = min(costs)
    extras = agent_extras("distance", 8, (3, 2), bound=bound, horizon=tau, limit=10.0)
    for c in costs:
        assert np.isclose(extras, c - bound, atol=1e-6).any(), c


def test_levels_enumerate_sums_in_order():
    levels = Levels([np.array([0.0, 0.5, 2.0]), np.array([0.0, 1.0])])
    seen, level = [], levels.after(-1.0)
    while level is not None:
        seen.append(level)
        assert levels.count(level) == len(levels.allocations(level))
        level = levels.after(level)
    assert seen == [0.0, 0.5, 1.0, 1.5, 2.0, 3.0]


def test_bad_options_are_option_errors():
    s = Scenario(grid=GridMap.empty(3, 1), agents=(Agent("a", (0, 0), (2, 0)),), horizon=2)
    for kwargs in (
        {"mip_gap": -1},
        {"strategy": "magic"},
        {"horizon": -2},
        {"warm_start": "cbs"},
        {"interface": "x"},
    ):
        with pytest.raises(OptionError):
            dpcopt.solve(s, method="milp", **kwargs)
    with pytest.raises(OptionError):
        dpcopt.solve(s, method="milp", warm_start=[[[0, 0]]] * 2)  # two agents' paths for one
    with pytest.raises(OptionError):
        dpcopt.solve(s, method="lp", mip_gap=0.1)  # not an LP option
