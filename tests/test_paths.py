"""The DP kernel against networkx shortest paths on an unpruned time-expanded graph."""

from __future__ import annotations

import networkx as nx
import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from dpcopt.graph import grid_graph, time_expanded_graph
from dpcopt.paths import cheapest_path
from dpcopt.scenario import GridMap


def _reference_cost(g, start, goal, horizon, rule, node_pen, edge_pen):
    """Shortest path on a networkx DiGraph of (node, t) with an explicit 'done' chain."""
    d = nx.DiGraph()
    n, m_count = g.neighbors.shape
    s, gl = g.node(start), g.node(goal)
    step = g.step_length if rule == "distance" else np.ones(m_count)
    for t in range(horizon):
        for u in range(n):
            for m in range(m_count):
                v = g.neighbors[u, m]
                if v < 0:
                    continue
                w = step[m] + node_pen[t + 1, v] + edge_pen[t, v, m]
                d.add_edge((u, t), (v, t + 1), weight=w)
                if rule == "time" and v == gl:
                    d.add_edge((u, t), ("done", t + 1), weight=w)
        if rule == "time":
            d.add_edge(
                ("done", t), ("done", t + 1), weight=node_pen[t + 1, gl] + edge_pen[t, gl, 0]
            )
    if rule == "time" and s == gl:
        d.add_edge((s, 0), ("done", 0), weight=0.0)
    src = (s, 0)
    dst = ("done", horizon) if rule == "time" else (gl, horizon)
    if horizon == 0:
        return 0.0 + node_pen[0, s] if s == gl else np.inf
    try:
        return nx.shortest_path_length(d, src, dst, weight="weight") + node_pen[0, s]
    except (nx.NetworkXNoPath, nx.NodeNotFound):
        return np.inf


def _price(g, nodes, rule, goal, node_pen, edge_pen):
    cells = g.cells[nodes]
    total = node_pen[0, nodes[0]]
    for t in range(len(nodes) - 1):
        u, v = nodes[t], nodes[t + 1]
        m = int(np.nonzero((g.offsets == cells[t + 1] - cells[t]).all(axis=1))[0][0])
        assert g.neighbors[u, m] == v  # a legal move
        total += node_pen[t + 1, v] + edge_pen[t, v, m]
    if rule == "distance":
        total += float(np.hypot(*np.diff(cells, axis=0).T).sum())
    else:
        away = np.flatnonzero(nodes != goal)
        total += away[-1] + 1 if len(away) else 0
    return total


@settings(max_examples=40, deadline=None)
@given(
    st.integers(2, 4),
    st.integers(2, 4),
    st.sampled_from([4, 8]),
    st.sampled_from(["distance", "time"]),
    st.integers(0, 6),
    st.integers(0, 10_000),
)
def test_kernel_matches_networkx(w, h, moves, rule, horizon, seed):
    rng = np.random.default_rng(seed)
    free = rng.random((h, w)) < 0.8
    free[0, 0] = free[-1, -1] = True
    g = grid_graph(GridMap(free), moves)
    start, goal = (0, 0), (w - 1, h - 1)
    if rng.random() < 0.2:
        goal = start
    node_pen = rng.choice([0.0, 0.5, 3.0], size=(horizon + 1, g.num_nodes), p=[0.7, 0.2, 0.1])
    edge_pen = rng.choice(
        [0.0, 1.0, 5.0], size=(horizon, g.num_nodes, g.num_moves), p=[0.7, 0.2, 0.1]
    )
    teg = time_expanded_graph(g, start, goal, horizon)
    got = cheapest_path(teg, rule, node_penalty=node_pen, edge_penalty=edge_pen)
    ref = _reference_cost(g, start, goal, horizon, rule, node_pen, edge_pen)
    if not np.isfinite(ref):
        assert not got.found
        return
    assert got.found
    assert abs(got.cost - ref) < 1e-9
    assert got.nodes[0] == g.node(start) and got.nodes[-1] == g.node(goal)
    assert abs(_price(g, got.nodes, rule, g.node(goal), node_pen, edge_pen) - got.cost) < 1e-9


def test_time_rule_charges_waits_before_a_later_departure():
    # Corridor: the goal cell is occupied (penalised) at t = 4 and 5, so the cheapest
    # path reaches it at t = 3, steps aside, and returns at t = 6: cost 6, not 3.
    g = grid_graph(GridMap.from_rows(["....", "...."]), 4)
    teg = time_expanded_graph(g, (0, 0), (3, 0), horizon=8)
    pen = np.zeros((9, g.num_nodes))
    pen[4:6, g.node((3, 0))] = 100.0
    pen[4:6, g.node((2, 0))] = 100.0
    got = cheapest_path(teg, "time", node_penalty=pen)
    cells = [tuple(c) for c in g.cells[got.nodes].tolist()]
    assert cells[-1] == (3, 0) and got.cost == 6.0
