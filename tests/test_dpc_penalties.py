"""DPC's hinges and best-response prices, checked against the independent validator."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from dpcopt.dpc.penalties import (
    pair_violations,
    path_moves,
    penalty_arrays,
    penalty_model,
    segment_min_distance,
)
from dpcopt.graph import grid_graph
from dpcopt.scenario import Agent, CommunicationWindow, GridMap, Scenario
from dpcopt.validate import validate_plan

PAIR_KINDS = {"separation", "swap", "communication"}


@pytest.mark.parametrize(
    ("d0", "d1", "expected"),
    [
        ((-1, 0), (1, 0), 0.0),  # head-on swap: they meet half-way
        ((1, 0), (1, 0), 1.0),  # following in a straight line
        ((-1, 0), (1, 0), 0.0),
        ((-1, 0), (0, -1), np.sqrt(0.5)),  # turning a corner right behind the other
        ((2, 0), (0, 2), np.sqrt(2.0)),  # closest half-way, at (1, 1)
        ((0, 3), (0, 5), 3.0),  # moving apart: the start is closest
    ],
)
def test_segment_min_distance_closed_forms(d0, d1, expected):
    got = segment_min_distance(np.array(d0, float), np.array(d1, float))
    assert float(got) == pytest.approx(expected, abs=1e-12)


def _scenario(rows, agents, *, moves=8, separation=1.0, check="motion", pi=None, cost="distance"):
    comm = ()
    if pi is not None:
        pairs = tuple((k, l) for k in range(len(agents)) for l in range(k + 1, len(agents)))
        comm = (CommunicationWindow(0, None, pairs, float(pi)),)
    return Scenario(
        grid=GridMap.from_rows(rows),
        agents=tuple(Agent(f"a{i}", s, g) for i, (s, g) in enumerate(agents)),
        moves=moves,
        cost=cost,
        separation=separation,
        separation_check=check,
        communication=comm,
    )


def _random_walks(graph, starts, horizon, rng):
    """Legal paths (random moves, waits included) from each start, as node arrays."""
    nodes = np.empty((len(starts), horizon + 1), dtype=np.int64)
    nodes[:, 0] = starts
    for t in range(horizon):
        for k in range(len(starts)):
            options = graph.neighbors[nodes[k, t]]
            options = options[options >= 0]
            nodes[k, t + 1] = rng.choice(options)
    return nodes


scenario_params = st.fixed_dictionaries(
    {
        "moves": st.sampled_from([4, 8]),
        "separation": st.sampled_from([0.0, 1.0, 1.5]),
        "check": st.sampled_from(["motion", "steps"]),
        "pi": st.sampled_from([None, 2.0, 3.0]),
        "seed": st.integers(0, 10_000),
    }
)
ROWS = [".....", ".@...", "...@.", "....."]


def _random_plan(p):
    rng = np.random.default_rng(p["seed"])
    free = [(x, y) for y, row in enumerate(ROWS) for x, c in enumerate(row) if c == "."]
    picks = rng.choice(len(free), size=3, replace=False)
    agents = [(free[i], free[i]) for i in picks]  # goals are irrelevant to the hinges
    s = _scenario(
        ROWS, agents, moves=p["moves"], separation=p["separation"], check=p["check"], pi=p["pi"]
    )
    graph = grid_graph(s.grid, s.moves)
    horizon = 5
    nodes = _random_walks(graph, graph.nodes(s.starts), horizon, rng)
    return s, graph, horizon, nodes, rng


@settings(max_examples=60, deadline=None)
@given(scenario_params)
def test_violations_vanish_exactly_where_the_validator_finds_no_pairwise_fault(p):
    s, graph, horizon, nodes, _ = _random_plan(p)
    cells = graph.cells[nodes]
    v = pair_violations(penalty_model(s, horizon), cells)
    assert np.allclose(v, v.transpose(1, 0, 2)), "V must be symmetric"
    assert (v >= 0).all()
    names = s.agent_names
    # Goals are the starts here, so the validator also reports goal faults: only pairwise ones count.
    check = validate_plan(s, cells, horizon=horizon)
    faulty = {tuple(sorted(viol.agents)) for viol in check.violations if viol.kind in PAIR_KINDS}
    mine = {
        (names[k], names[l])
        for k in range(len(names))
        for l in range(k + 1, len(names))
        if v[k, l].any()
    }
    assert mine == faulty


@settings(max_examples=60, deadline=None)
@given(scenario_params)
def test_priced_path_equals_twice_the_weighted_violations(p):
    s, graph, horizon, nodes, rng = _random_plan(p)
    model = penalty_model(s, horizon)
    cells = graph.cells[nodes]
    moves = path_moves(model, cells)
    k = 0
    weights = rng.uniform(0.0, 3.0, size=(s.num_agents, horizon + 1))
    weights[:, rng.random(horizon + 1) < 0.3] = 0.0  # some steps unpriced
    node, edge = penalty_arrays(model, cells, moves, k, weights)
    # Price a few other candidate paths for agent k through the arrays...
    for trial in _random_walks(graph, np.repeat(nodes[k, 0], 4), horizon, rng):
        price = node[np.arange(horizon + 1), trial].sum()
        trial_cells = graph.cells[trial]
        trial_moves = path_moves(model, trial_cells[None])[0]
        if edge is not None:
            price += edge[np.arange(horizon), trial[1:], trial_moves].sum()
        # ... and directly from the hinges of the plan in which k takes that path.
        plan = cells.copy()
        plan[k] = trial_cells
        v = pair_violations(model, plan, rows=np.array([k]))[0]
        assert price == pytest.approx(2.0 * (weights * v).sum(), rel=1e-9, abs=1e-9)


def test_swap_and_shared_cell_hinges_under_the_steps_rule():
    s = _scenario(["...."], [((0, 0), (3, 0)), ((1, 0), (0, 0))], moves=4, check="steps")
    model = penalty_model(s, 2)
    cells = np.array([[[0, 0], [1, 0], [2, 0]], [[1, 0], [0, 0], [0, 0]]])
    v = pair_violations(model, cells)
    assert v[0, 1].tolist() == [1.0, 0.0, 0.0]  # the swap 0 -> 1, charged r
    same = np.array([[[0, 0], [1, 0], [1, 0]], [[2, 0], [2, 0], [1, 0]]])
    assert pair_violations(model, same)[0, 1].tolist() == [0.0, 0.0, 1.0]  # shared cell, r - 0


def test_communication_hinge_is_the_excess_distance():
    s = _scenario(["......"], [((0, 0), (0, 0)), ((5, 0), (5, 0))], separation=0.0, pi=2.0)
    cells = np.array([[[0, 0], [0, 0]], [[5, 0], [2, 0]]])
    v = pair_violations(penalty_model(s, 1), cells)
    assert v[0, 1].tolist() == [3.0, 0.0]
