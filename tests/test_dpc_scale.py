"""DPC's scale machinery against brute force and the dense reference prices.

- the team's separation table with lazily scaled edges prices exactly what
  :func:`dpcopt.dpc.penalties.penalty_arrays` prices densely;
- the prioritized start and the repair's hard re-insertion are exact: each
  agent gets the cheapest path that violates nothing against the agents
  placed before it, found here by enumerating every path of tiny instances;
- the anytime history never lets the best valid cost rise, and every plan
  returned validates.
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st
from test_dpc_properties import small_scenarios

from dpcopt.deadline import Deadline
from dpcopt.dpc import solve_dpc
from dpcopt.dpc.loop import Context, TeamPaths, path_costs
from dpcopt.dpc.options import Settings
from dpcopt.dpc.penalties import add_communication, pair_violations, penalty_arrays, penalty_model
from dpcopt.dpc.repair import replan_group
from dpcopt.dpc.start import prioritized_paths, priority_order
from dpcopt.graph import default_horizon, time_expanded_graphs
from dpcopt.independent import independent_paths, infeasibility_reason
from dpcopt.paths import cheapest_path
from dpcopt.scenario import Agent, CommunicationWindow, GridMap, Scenario
from dpcopt.validate import validate_plan

SETTINGS = Settings(
    max_iterations=10,
    update="sequential",
    increment="constant",
    step=0.25,
    scope="both",
    avoid=1e-3,
    jitter=0.0,
    inertia=0.5,
    improve=True,
    max_improve_sweeps=5,
    seed=0,
    patience=10,
    start="both",
    repair_avoid=10.0,
)


def _setup(scenario: Scenario, horizon: int):
    tegs = time_expanded_graphs(scenario, horizon)
    alone, lower = independent_paths(scenario, tegs)
    model = penalty_model(scenario, horizon)
    goals = model.graph.nodes(scenario.goals)
    plan = TeamPaths(model, model.graph.nodes(alone), goals, scenario.cost)
    ctx = Context(
        model, tegs, scenario.cost, lower, SETTINGS, Deadline(None), np.random.default_rng(0)
    )
    return ctx, plan


def _all_paths(teg):
    """Every node path of a time-expanded graph (tiny graphs only)."""
    paths = [[teg.start]]
    for t in range(teg.horizon):
        nxt = []
        for p in paths:
            for v in teg.graph.neighbors[p[-1]]:
                if v >= 0 and teg.reach[t + 1, v]:
                    nxt.append([*p, int(v)])
        paths = nxt
    return [np.array(p) for p in paths if p[-1] == teg.goal]


def _cheapest_valid(ctx: Context, plan: TeamPaths, k: int, placed: list[int]) -> float:
    """Brute force: the cheapest path of ``k`` violating nothing against ``placed``."""
    best = np.inf
    rows = [*placed, k]
    for p in _all_paths(ctx.tegs[k]):
        cells = plan.cells[rows].copy()
        cells[-1] = ctx.model.graph.cells[p]
        sub = penalty_model_for(ctx, rows)
        if not pair_violations(sub, cells, rows=np.array([len(rows) - 1])).any():
            best = min(best, path_costs(ctx.model, p[None], plan.goals[k : k + 1], ctx.rule)[0])
    return best


def penalty_model_for(ctx: Context, rows: list[int]):
    """The penalty model of the sub-team ``rows`` (their own communication limits)."""
    m = ctx.model
    idx = np.array(rows)
    sub_limits = np.stack([np.stack([m.limit(k, l) for l in idx]) for k in idx])
    constrained = np.isfinite(sub_limits).any(axis=2)
    ck, cl = np.nonzero(constrained)
    return type(m)(
        graph=m.graph,
        horizon=m.horizon,
        separation=m.separation,
        check=m.check,
        num_agents=len(rows),
        partners=tuple(np.flatnonzero(constrained[i]) for i in range(len(rows))),
        comm_agents=ck,
        comm_partners=cl,
        comm_limits=sub_limits[ck, cl],
        node_offsets=m.node_offsets,
        node_hinge=m.node_hinge,
        edge_offsets=m.edge_offsets,
        edge_moves=m.edge_moves,
        edge_hinge=m.edge_hinge,
        move_index=m.move_index,
    )


@st.composite
def tiny_scenarios(draw):
    """2-3 agents on at most 3x3 cells, horizons up to 5: every path can be enumerated."""
    s = draw(small_scenarios())
    w, h = min(s.grid.width, 3), min(s.grid.height, 3)
    free = s.grid.free[:h, :w].copy()
    cells = [(x, y) for y in range(h) for x in range(w) if free[y, x]]
    k = draw(st.integers(2, 3))
    assume(len(cells) >= k)
    rng = np.random.default_rng(draw(st.integers(0, 2**31 - 1)))
    starts = [cells[i] for i in rng.choice(len(cells), size=k, replace=False)]
    goals = [cells[i] for i in rng.choice(len(cells), size=k, replace=False)]
    agents = tuple(Agent(f"a{i}", starts[i], goals[i]) for i in range(k))
    pi = draw(st.sampled_from([None, 2.0]))
    comm = (CommunicationWindow(0, None, ((0, 1),), pi),) if pi is not None else ()
    return Scenario(
        grid=GridMap(free),
        agents=agents,
        moves=s.moves,
        cost=s.cost,
        separation=s.separation,
        separation_check=s.separation_check,
        communication=comm,
        horizon=draw(st.integers(2, 5)),
    )


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(small_scenarios(), st.sampled_from([0.0, 1e-3, 10.0]), st.integers(0, 2**31 - 1))
def test_table_prices_equal_the_dense_penalties(scenario, avoid, seed):
    tau = default_horizon(scenario)
    tegs = time_expanded_graphs(scenario, tau)
    assume(infeasibility_reason(scenario, tegs) is None)
    ctx, plan = _setup(scenario, tau)
    rng = np.random.default_rng(seed)
    k_all = scenario.num_agents
    # Random walks (legal moves, waits included) and sparse random weights.
    nb = ctx.model.graph.neighbors
    nodes = np.empty((k_all, tau + 1), dtype=np.int64)
    nodes[:, 0] = rng.integers(0, ctx.model.graph.num_nodes, size=k_all)
    for t in range(tau):
        for a in range(k_all):
            legal = nb[nodes[a, t]][nb[nodes[a, t]] >= 0]
            nodes[a, t + 1] = rng.choice(legal)
    plan = TeamPaths(ctx.model, nodes, plan.goals, scenario.cost)
    weights = rng.random((k_all, tau + 1)) * (rng.random((k_all, tau + 1)) < 0.3)
    k = int(rng.integers(k_all))
    dense_node, dense_edge = penalty_arrays(ctx.model, plan.cells, plan.moves, k, weights + avoid)
    table = plan.separation_table()
    node, _, extra = table.priced(2.0 * avoid, without=plan.cells[k])
    w = weights.copy()
    w[k] = 0.0
    ls, ts = np.nonzero(w > 0)
    table.add_weighted(node, extra, plan.cells, plan.moves, ls, ts, 2.0 * w[ls, ts])
    node = node.reshape(table.shape_node)
    add_communication(node, ctx.model, plan.cells, k, w + avoid if avoid else w)
    np.testing.assert_allclose(node, dense_node, atol=1e-9)
    edges = table.edges(2.0 * avoid, extra)
    if edges is None:
        assert dense_edge is None or not dense_edge.any()
    else:
        lazy = np.stack([edges.layer(t).copy() for t in range(tau)])
        expected = np.zeros_like(lazy) if dense_edge is None else dense_edge.transpose(0, 2, 1)
        np.testing.assert_allclose(lazy, expected, atol=1e-9)


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(tiny_scenarios())
def test_prioritized_start_is_each_agents_cheapest_valid_path(scenario):
    tegs = time_expanded_graphs(scenario, scenario.horizon)
    assume(infeasibility_reason(scenario, tegs) is None)
    ctx, plan = _setup(scenario, scenario.horizon)
    order = priority_order(ctx.lower, np.random.default_rng(1), ctx.model.partners)
    reference = TeamPaths(ctx.model, plan.nodes, plan.goals, plan.rule)
    prioritized_paths(ctx, plan, order)
    for i, k in enumerate(order):
        reference.set_agent(int(k), plan.nodes[k])
        best = _cheapest_valid(ctx, reference, int(k), [int(j) for j in order[:i]])
        if np.isfinite(best):
            # An exact hard best response: valid against the placed agents, and the cheapest.
            rows = np.array([*order[: i + 1]])
            sub = penalty_model_for(ctx, [int(j) for j in rows])
            assert not pair_violations(sub, plan.cells[rows], rows=np.array([i])).any()
            assert plan.costs[k] == pytest.approx(best)


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(tiny_scenarios(), st.integers(0, 2))
def test_repair_reinserts_an_agent_on_its_cheapest_valid_path(scenario, k):
    assume(k < scenario.num_agents)
    tegs = time_expanded_graphs(scenario, scenario.horizon)
    assume(infeasibility_reason(scenario, tegs) is None)
    ctx, plan = _setup(scenario, scenario.horizon)
    others = [j for j in range(scenario.num_agents) if j != k]
    best = _cheapest_valid(ctx, plan, k, others)
    assume(np.isfinite(best))
    trial = replan_group(ctx, plan, np.array([k]))
    assert trial.costs[k] == pytest.approx(best)
    assert not pair_violations(ctx.model, trial.cells, rows=np.array([k])).any()
    assert np.array_equal(trial.nodes[others], plan.nodes[others])


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    small_scenarios(), st.sampled_from(["both", "prioritized", "independent"]), st.integers(0, 50)
)
def test_anytime_cost_never_rises_and_plans_validate(scenario, start, seed):
    out = solve_dpc(
        scenario, start=start, seed=seed, max_iterations=40, patience=10, max_extensions=1
    )
    assume(out.status != "infeasible")
    history = out.extra["history"]
    best = [h["best_cost"] for h in history if h["best_cost"] is not None]
    assert all(b <= a + 1e-9 for a, b in itertools.pairwise(best))
    improving = [h["cost"] for h in history if h["phase"] == "improve"]
    check = validate_plan(scenario, out.paths, horizon=out.horizon)
    if out.status in ("feasible", "optimal"):
        assert check.valid, [str(v) for v in check.violations]
        assert best and best[-1] == pytest.approx(check.cost)
        assert all(h["valid"] for h in history if h["phase"] == "improve")
        assert improving == [] or min(improving) >= check.cost - 1e-9
    else:
        assert not check.valid and not best


def test_a_larger_team_gets_a_valid_plan_from_the_prioritized_start():
    # 12 agents swapping the two long sides of a 12x3 room: the prioritized start alone.
    grid = GridMap.empty(12, 3)
    agents = tuple(Agent(f"a{i}", (i, 0), (11 - i, 2)) for i in range(12))
    s = Scenario(
        grid=grid, agents=agents, moves=4, cost="time", separation=1.0, separation_check="steps"
    )
    out = solve_dpc(s, start="prioritized")
    check = validate_plan(s, out.paths, horizon=out.horizon)
    assert out.status in ("feasible", "optimal") and check.valid
    assert out.extra["first_valid_time"] is not None


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(small_scenarios(), st.integers(0, 2**31 - 1), st.sampled_from(["distance", "time"]))
def test_own_horizon_equals_forcing_the_goal_by_penalties(scenario, seed, rule):
    tau = default_horizon(scenario)
    tegs = time_expanded_graphs(scenario, tau)
    assume(infeasibility_reason(scenario, tegs) is None)
    rng = np.random.default_rng(seed)
    teg = tegs[0]
    g = teg.graph
    d = int(np.argmax(teg.reach[:, teg.goal]))
    arrive = int(rng.integers(d, tau + 1))
    node = rng.random((tau + 1, g.num_nodes)) * (rng.random((tau + 1, g.num_nodes)) < 0.3)
    edge = rng.random((tau, g.num_nodes, g.num_moves)) * (
        rng.random((tau, g.num_nodes, g.num_moves)) < 0.3
    )
    forced = node.copy()
    away = np.ones(g.num_nodes, dtype=bool)
    away[teg.goal] = False
    forced[arrive:, away] = np.inf
    reference = cheapest_path(teg, rule, node_penalty=forced, edge_penalty=edge)
    own = cheapest_path(teg, rule, node_penalty=node, edge_penalty=edge, arrive_by=arrive)
    assert own.cost == pytest.approx(reference.cost)
    assert (own.nodes[arrive:] == teg.goal).all()
