"""Grid graphs and time-expanded graphs, re-checked with networkx."""

from __future__ import annotations

import networkx as nx
import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from dpcopt.graph import default_horizon, grid_graph, time_expanded_graph, time_expanded_graphs
from dpcopt.scenario import Agent, GridMap, Scenario


@st.composite
def grids(draw, max_side=6):
    w = draw(st.integers(2, max_side))
    h = draw(st.integers(2, max_side))
    cells = draw(st.lists(st.booleans(), min_size=w * h, max_size=w * h))
    free = np.array(cells, dtype=bool).reshape(h, w) | (
        np.random.default_rng(w * h).random((h, w)) < 0.6
    )
    return GridMap(free)


def _reference_graph(grid: GridMap, moves: int) -> nx.Graph:
    g = nx.Graph()
    ys, xs = np.nonzero(grid.free)
    for x, y in zip(xs.tolist(), ys.tolist()):
        g.add_node((x, y))
    steps = [(1, 0), (0, 1), (-1, 0), (0, -1)]
    if moves == 8:
        steps += [(1, 1), (-1, 1), (-1, -1), (1, -1)]
    for x, y in list(g.nodes):
        for dx, dy in steps:
            nxt = (x + dx, y + dy)
            if nxt not in g:
                continue
            if dx and dy and not ((x + dx, y) in g and (x, y + dy) in g):
                continue  # no corner cutting
            g.add_edge((x, y), nxt, length=float(np.hypot(dx, dy)))
    return g


@settings(max_examples=40, deadline=None)
@given(grids(), st.sampled_from([4, 8]))
def test_grid_graph_matches_reference(grid, moves):
    ours = grid_graph(grid, moves).to_networkx()
    ref = _reference_graph(grid, moves)
    assert set(ours.nodes) == set(ref.nodes)
    assert {frozenset(e) for e in ours.edges} == {frozenset(e) for e in ref.edges}


@settings(max_examples=40, deadline=None)
@given(grids(), st.sampled_from([4, 8]), st.integers(0, 12), st.data())
def test_pruning_keeps_exactly_the_usable_nodes(grid, moves, horizon, data):
    free = [tuple(c) for c in np.argwhere(grid.free)[:, ::-1].tolist()]
    start = data.draw(st.sampled_from(free))
    goal = data.draw(st.sampled_from(free))
    g = grid_graph(grid, moves)
    teg = time_expanded_graph(g, start, goal, horizon)
    ref = _reference_graph(grid, moves)
    d_start = nx.single_source_shortest_path_length(ref, start)
    d_goal = nx.single_source_shortest_path_length(ref, goal)
    for t in range(horizon + 1):
        expected = {
            c for c in free if d_start.get(c, 1e9) <= t and d_goal.get(c, 1e9) <= horizon - t
        }
        got = {tuple(g.cells[v]) for v in teg.layer(t)}
        assert got == expected
    assert teg.is_empty == (d_start.get(goal, 1e9) > horizon)


def test_edges_join_consecutive_layers():
    g = grid_graph(GridMap.from_rows(["....", ".@..", "...."]), 8)
    teg = time_expanded_graph(g, (0, 0), (3, 2), horizon=5)
    nxg = teg.to_networkx()
    assert nxg.number_of_nodes() == teg.num_nodes
    assert nxg.number_of_edges() == teg.num_edges
    assert nx.has_path(nxg, ((0, 0), 0), ((3, 2), 5))
    for (a, t), (b, u) in nxg.edges:
        assert u == t + 1 and max(abs(a[0] - b[0]), abs(a[1] - b[1])) <= 1


def test_default_horizon_rule():
    s = Scenario(
        grid=GridMap.empty(20, 3),
        agents=(Agent("a", (0, 0), (19, 0)), Agent("b", (0, 2), (3, 2))),
        moves=4,
    )
    assert default_horizon(s) == 19 + 5  # H0 + max(2, ceil(H0 / 4))
    assert default_horizon(s.with_horizon(30)) == 30
    tegs = time_expanded_graphs(s)
    assert all(t.horizon == 24 and not t.is_empty for t in tegs)
